#include "reports/certificate_json.h"

#include "diffeocert/version.h"

namespace diffeocert::reports {

namespace {

nlohmann::json Vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

}  // namespace

nlohmann::json CertificateToJson(const verify::Certificate& c, const InputDescription& in) {
  using verify::VerdictName;
  nlohmann::json j;
  j["schema"] = kCertificateSchema;
  j["verdict"] = VerdictName(c.verdict);
  j["explanation"] = c.explanation;
  j["radius"] = c.radius;
  j["radius_mode"] = c.radius_is_max ? "max (open ball of radius lower_bound)" : "given";
  j["center"] = Vec(c.center);
  j["center_point"] = c.center_point_world ? Vec(*c.center_point_world) : nlohmann::json(nullptr);
  j["model"] = {{"path", in.model_path}, {"sha256", in.model_sha256}, {"architecture", in.architecture}};
  j["safe_set"] = {{"source", in.safe_set_source}, {"sha256", in.safe_set_sha256}, {"area", in.safe_set_area},
                   {"wkt", in.safe_set_wkt}};
  j["normalization"] = in.normalization;
  j["tool"] = {{"name", "diffeocert"}, {"version", DIFFEOCERT_VERSION}};
  const auto& b = c.clearance;
  nlohmann::json bc;
  bc["status"] = VerdictName(c.clearance_status);
  bc["statement"] = "min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding";
  bc["lower_bound"] = b.lower_bound;
  bc["upper_bound"] = b.upper_bound;
  bc["relative_gap"] = b.upper_bound > 0 ? (b.upper_bound - b.lower_bound) / b.upper_bound : 0.0;
  bc["proved"] = b.proved;
  bc["gap_closed"] = b.gap_closed;
  bc["witness"] = {{"x_world", Vec(b.witness.x_world)},
                   {"x_model", Vec(b.witness.x_model)},
                   {"value", b.witness.value},
                   {"edge", b.witness.edge},
                   {"t", b.witness.t}};
  bc["method"] = verify::MethodName(b.method);
  bc["worst_case_found_by"] = b.WorstCaseDescription();
  bc["edges"] = b.edges;
  if (const auto& x = b.exact_sweep) {
    bc["pieces"] = x->pieces;
    bc["splits"] = x->splits;
    bc["relaxed_units"] = x->relaxed_units;
    bc["refined_pieces"] = x->refined_pieces;
    bc["refined_piece_layers_stable"] = x->stable_layers;
    bc["refined_piece_layers_unstable"] = x->unstable_layers;
  }
  if (const auto& x = b.branch_and_bound) bc["boxes"] = x->boxes;
  bc["max_piece_rounding_bound"] = b.max_piece_error;
  bc["evaluations"] = b.evaluations;
  bc["seconds"] = b.seconds;
  if (b.search) {
    bc["search"] = {{"value", b.search->value},
                    {"x_world", Vec(b.search->x_world)},
                    {"found_by", verify::SourceName(b.search->found_by)},
                    {"role", verify::SearchRoleName(b.search->role)},
                    {"samples", b.search->samples},
                    {"evaluations", b.search->evaluations},
                    {"seconds", b.search->seconds}};
  }
  j["properties"]["boundary_clearance"] = bc;
  const auto& cc = c.center_check;
  j["properties"]["center_preimage"] = {{"status", VerdictName(c.center_status)},
                                        {"statement", "g^{-1}(c) lies in the interior of X_safe"},
                                        {"preimage_world", Vec(cc.preimage_world)},
                                        {"preimage_model", Vec(cc.preimage_model)},
                                        {"enclosure_radius_world", cc.radius_world},
                                        {"detail", cc.detail}};
  if (c.coverage) {
    const auto& cv = *c.coverage;
    nlohmann::json cov = {{"status", "measured"},
                          {"statement", "area(X') / area(X_safe), X' = g^{-1}(B(c, r)) as a polygon through its boundary curve"},
                          {"value", cv.value},
                          {"area_x_prime", cv.area},
                          {"area_safe_set", cv.safe_area},
                          {"polygon_points", cv.points},
                          {"max_chord", cv.max_chord},
                          {"refinement_converged", cv.converged},
                          {"polygon_is_simple", cv.simple},
                          {"max_inverse_residual", cv.max_inverse_residual},
                          {"seconds", cv.seconds}};
    if (c.data) cov["data_safe_share"] = c.data->safe_share;
    j["properties"]["coverage"] = cov;
    // The boundary curve for figures, thinned to at most 1024 points.
    nlohmann::json curve = nlohmann::json::array();
    const size_t stride = std::max<size_t>(1, cv.boundary_world.size() / 4096);
    for (size_t i = 0; i < cv.boundary_world.size(); i += stride) curve.push_back(Vec(cv.boundary_world[i]));
    j["figures"]["x_prime_boundary_world"] = curve;
  }
  if (c.local_bounds) {
    const auto& l = *c.local_bounds;
    auto opt = [](double v) { return v > 0 ? nlohmann::json(v) : nlohmann::json(nullptr); };
    j["properties"]["local_bounds"] = {
        {"status", "measured"},
        {"statement", "S3-S6 sampled on a grid of X' (not a proof): local sigma(G), velocity bound, kappa, "
                      "push-forward identity G f = lambda (z* - z), barrier dh/dt + 2 lambda h >= 0"},
        {"samples", l.samples},
        {"lambda", c.local_bounds_lambda},
        {"sigma_min", l.sigma_min},
        {"sigma_min_at_world", Vec(l.sigma_min_at)},
        {"sigma_max", l.sigma_max},
        {"sigma_max_at_world", Vec(l.sigma_max_at)},
        {"structural_mu", opt(l.structural_mu)},
        {"structural_nu", opt(l.structural_nu)},
        {"kappa_local", l.kappa_local},
        {"kappa_structural", opt(l.kappa_structural)},
        {"velocity_bound_paper_world", opt(l.velocity_bound_paper)},
        {"velocity_bound_local_world", l.velocity_bound_local},
        {"max_velocity_sampled_world", l.max_velocity_sampled},
        {"max_pushforward_residual", l.max_pushforward_residual},
        {"min_barrier_margin", l.min_barrier_margin},
        {"seconds", l.seconds}};
  }
  if (c.data) {
    const auto& d = *c.data;
    j["properties"]["data"] = {{"status", VerdictName(c.data_status)},
                               {"statement", "no unsafe data point lies in X' (S10); share of safe points in X'"},
                               {"safe_points", d.safe_total},
                               {"safe_inside", d.safe_inside},
                               {"safe_share", d.safe_share},
                               {"unsafe_points", d.unsafe_total},
                               {"unsafe_inside", d.unsafe_inside_proved},
                               {"unsafe_inside_indices", d.unsafe_inside_indices}};
  }
  return j;
}

}  // namespace diffeocert::reports
