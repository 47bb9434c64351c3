#include <diffeocert/reports/certificate_json.h>

#include <cmath>

#include <diffeocert/reports/dynamics_json.h>
#include <diffeocert/revision.h>
#include <diffeocert/version.h>

namespace diffeocert::reports {

namespace {

nlohmann::json Vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

// JSON has no infinity: an unbounded value is null.
namespace {

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Witness(const verify::ConstantWitness& w) {
  if (!w.found) return nullptr;
  return {{"x_world", Vec(w.x_world)}, {"x_model", Vec(w.x_model)}, {"value", w.value}};
}

nlohmann::json Constant(const verify::BoundedConstant& b, const char* statement, const char* method) {
  return {{"status", b.proved ? "certified" : "inconclusive"},
          {"statement", statement},
          {"lower_bound", Finite(b.lower_bound)},
          {"upper_bound", Finite(b.upper_bound)},
          {"witness", Witness(b.witness)},
          {"method", method}};
}

// properties.lipschitz, velocity, stability, barrier and figures.sigma_min_raster.
void WriteLocalConstants(const verify::LocalConstantsResult& l, double radius, nlohmann::json* j) {
  const char* method = verify::LocalConstantsMethodName(l.method);
  const char* status = l.proved ? "certified" : "inconclusive";
  nlohmann::json lip;
  lip["status"] = status;
  lip["statement"] =
      "over X' = g^{-1}(B(c, r)): m <= sigma(G(x)) <= M; over conv(X_safe): sigma_max(G) <= M_hull. Hence "
      "|g(x) - g(y)| <= M_hull |x - y|, and |x - y| <= |g(x) - g(y)| / m for x, y in X' (the ball is convex)";
  lip["method"] = method;
  lip["sigma_min"] = Constant(l.sigma_min, "m = min over X' of sigma_min(G(x)); proved: lower_bound", method);
  lip["sigma_max"] = Constant(l.sigma_max, "M = max over X' of sigma_max(G(x)); proved: upper_bound", method);
  lip["sigma_max_hull"] =
      Constant(l.sigma_max_hull, "M_hull = max over conv(X_safe) of sigma_max(G(x)); proved: upper_bound", method);
  lip["structural_mu"] = l.structural ? nlohmann::json(l.structural->mu) : nlohmann::json(nullptr);
  lip["structural_nu"] = l.structural ? nlohmann::json(l.structural->nu) : nlohmann::json(nullptr);
  lip["regions"] = l.regions;
  lip["regions_x_prime"] = l.regions_x_prime;
  if (l.enumeration) {
    const auto& e = *l.enumeration;
    lip["enumeration"] = {{"complete", e.complete},
                          {"ambiguous_units", e.ambiguous_units},
                          {"flip_sets", e.flip_sets},
                          {"flip_sets_precise", e.flip_sets_precise},
                          {"fallback_regions", e.fallback_regions},
                          {"max_jacobian_error", e.max_jacobian_error}};
    const auto& sa = e.sampled;
    lip["sampled"] = {
        {"statement",
         "what sampling alone says, for comparison (attained values on a 64 x 64 grid of the hull's "
         "bounding box, not bounds): sampling misses the thin regions where the extremes sit"},
        {"points", sa.points},
        {"points_x_prime", sa.points_x_prime},
        {"sigma_min", sa.points_x_prime > 0 ? nlohmann::json(sa.sigma_min) : nlohmann::json(nullptr)},
        {"sigma_max", sa.points_x_prime > 0 ? nlohmann::json(sa.sigma_max) : nlohmann::json(nullptr)},
        {"sigma_max_hull", sa.points > 0 ? nlohmann::json(sa.sigma_max_hull) : nlohmann::json(nullptr)},
        {"kappa", sa.points_x_prime > 0 && sa.sigma_min > 0 ? nlohmann::json(sa.sigma_max_hull / sa.sigma_min)
                                                            : nlohmann::json(nullptr)},
        {"velocity", sa.points_x_prime > 0 ? nlohmann::json(l.lambda * sa.velocity) : nlohmann::json(nullptr)},
        {"velocity_world",
         sa.points_x_prime > 0 ? nlohmann::json(l.lambda * sa.velocity_world) : nlohmann::json(nullptr)}};
  }
  lip["seconds"] = l.seconds;
  (*j)["properties"]["lipschitz"] = lip;

  const auto& v = l.velocity;
  nlohmann::json vel;
  vel["status"] = status;
  vel["statement"] =
      "sup over x, x* in X' of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as "
      "lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)";
  vel["method"] = method;
  vel["lambda"] = l.lambda;
  vel["upper_bound"] = Finite(v.upper_bound);
  vel["upper_bound_world"] = Finite(v.upper_bound_world);
  vel["attained"] = v.attained_found ? nlohmann::json{{"x_world", Vec(v.x_world)},
                                                      {"goal_world", Vec(v.goal_world)},
                                                      {"value", v.attained},
                                                      {"value_world", v.attained_world},
                                                      {"found_by", v.found_by}}
                                     : nlohmann::json(nullptr);
  vel["paper_bound"] = v.paper_bound > 0 ? nlohmann::json(v.paper_bound) : nlohmann::json(nullptr);
  vel["paper_bound_world"] = v.paper_bound > 0 ? nlohmann::json(v.paper_bound_world) : nlohmann::json(nullptr);
  vel["finite_time"] = {{"statement",
                         "finite-time flow f = lambda G^{-1} (z* - z) / |z* - z| (S8): "
                         "lambda / M <= |f| <= lambda / m"},
                        {"lower_bound", Finite(v.finite_time_lower)},
                        {"upper_bound", Finite(v.finite_time_upper)},
                        {"lower_bound_world", Finite(v.finite_time_lower_world)},
                        {"upper_bound_world", Finite(v.finite_time_upper_world)}};
  (*j)["properties"]["velocity"] = vel;

  (*j)["properties"]["stability"] = {
      {"status", status},
      {"statement", "|x(t) - x*| <= kappa e^{-lambda t} |x0 - x*| for x0, x* in X' (Thm 1(3)), kappa = M_hull / m"},
      {"method", method},
      {"kappa", {{"lower_bound", Finite(l.kappa_lower)}, {"upper_bound", Finite(l.kappa_upper)}}},
      {"kappa_structural", l.kappa_structural > 0 ? nlohmann::json(l.kappa_structural) : nlohmann::json(nullptr)},
      {"lambda", l.lambda}};
  (*j)["properties"]["barrier"] = {
      {"status", status},
      {"statement",
       "h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - <g(x) - c, g(x*) - c>) >= 0 for the exact "
       "flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| <= max_pushforward_residual "
       "lambda |z* - z| in every linear region, so dh/dt + 2 lambda h >= min_barrier_margin lambda r^2"},
      {"method", method},
      {"max_pushforward_residual", Finite(l.max_pushforward_residual)},
      {"min_barrier_margin", Finite(l.min_barrier_margin)},
      {"radius", radius}};
  if (l.enumeration && l.enumeration->raster.nx > 0) {
    const auto& r = l.enumeration->raster;
    nlohmann::json values = nlohmann::json::array();
    for (double x : r.sigma_min)
      values.push_back(std::isnan(x) || !(x > 0) ? nlohmann::json(nullptr) : nlohmann::json(std::log10(x)));
    (*j)["figures"]["sigma_min_raster"] = {{"x0", r.lo.x()},
                                           {"y0", r.lo.y()},
                                           {"dx", (r.hi.x() - r.lo.x()) / r.nx},
                                           {"dy", (r.hi.y() - r.lo.y()) / r.ny},
                                           {"nx", r.nx},
                                           {"ny", r.ny},
                                           {"log10_values", values}};
  }
}

}  // namespace

// docs/certificate-schema.md, "sphere_world".
nlohmann::json SphereWorldJson(const verify::SphereWorldResult& s) {
  nlohmann::json disks = nlohmann::json::array();
  for (const verify::SphereDiskResult& d : s.disks) {
    const verify::RingMaximum& m = d.ring;
    disks.push_back(
        {{"center", Vec(d.disk.center)},
         {"radius", d.disk.radius},
         {"hole_world", Vec(d.disk.hole_world)},
         {"hole", {{"polygon", d.hole.polygon}, {"hole", d.hole.hole}}},
         {"status", VerdictName(d.inside.status)},
         {"detail", d.inside.detail},
         {"ring_maximum",
          {{"lower_bound", m.lower},
           {"upper_bound", Finite(m.upper)},
           {"gap_closed", m.gap_closed},
           {"witness", {{"x_world", Vec(m.witness_world)}, {"value", m.witness_value}, {"edge", m.edge}, {"t", m.t}}},
           {"pieces", m.pieces},
           {"refinements", m.refinements},
           {"max_piece_rounding_bound", m.max_piece_error},
           {"seconds", m.seconds}}},
         {"ring_margin", Finite(d.ring_margin)},
         {"ball_margin", Finite(d.ball_margin)},
         {"center_margin", Finite(d.center_margin)}});
  }
  return {{"status", VerdictName(s.status)},
          {"statement",
           "Z = B(c, R) minus the open disks D_i = B(c_i, rho_i): every hole ring with a disk maps inside it "
           "(max over the ring of |g(x) - c_i| < rho_i); the closed disks are pairwise disjoint, inside the open "
           "ball, and c lies outside every one; with boundary_clearance (the other rings) and center_preimage, "
           "X' = g^{-1}(Z) lies in X_safe (docs/sphere-worlds.md)"},
          {"source", s.source},
          {"auto", s.auto_disks},
          {"radii", s.minimal_radii ? "smallest certified (the ring's proved maximum, strictly above)" : "given"},
          {"disks", disks},
          {"disjoint_inside",
           {{"status", VerdictName(s.disjoint.status)}, {"detail", s.disjoint.detail}, {"min_gap", Finite(s.min_gap)}}},
          {"explanation", s.explanation},
          {"not_measured",
           "the straight-line planner statements (S7, S9) concern g^{-1}(B); the local constants are "
           "proved over g^{-1}(B) within X_safe, a superset of X'"}};
}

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
  j["safe_set"] = {{"source", in.safe_set_source},
                   {"sha256", in.safe_set_sha256},
                   {"area", in.safe_set_area},
                   {"wkt", in.safe_set_wkt}};
  j["normalization"] = in.normalization;
  j["tool"] = {{"name", "diffeocert"}, {"version", DIFFEOCERT_VERSION}, {"revision", DIFFEOCERT_REVISION}};
  if (!in.options.is_null()) j["options"] = in.options;
  if (!in.data_file.is_null()) j["data"] = in.data_file;
  if (!in.created_utc.empty()) j["created_utc"] = in.created_utc;
  if (!in.warnings.empty()) j["warnings"] = in.warnings;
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
    bc["cut_pieces"] = x->cut_pieces;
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
  if (c.sphere_world) {
    bc["statement"] =
        "min over the rings of X_safe assigned to the exterior (outer rings, holes without a disk) of |g(x) - c|, "
        "bounds exact up to proved rounding";
    bc["edges_of"] = "the exterior rings (witness.edge indexes their edges)";
  }
  j["properties"]["boundary_clearance"] = bc;
  if (c.sphere_world) j["properties"]["sphere_world"] = SphereWorldJson(*c.sphere_world);
  const auto& cc = c.center_check;
  j["properties"]["center_preimage"] = {
      {"status", VerdictName(c.center_status)},    {"statement", "g^{-1}(c) lies in the interior of X_safe"},
      {"preimage_world", Vec(cc.preimage_world)},  {"preimage_model", Vec(cc.preimage_model)},
      {"enclosure_radius_world", cc.radius_world}, {"detail", cc.detail}};
  if (c.coverage) {
    const auto& cv = *c.coverage;
    // Proved when the local constants ran ("proved", and "value" the bracket's middle); else the polygon's.
    nlohmann::json cov = {
        {"status", cv.proved ? "certified" : "measured"},
        {"statement", c.sphere_world ? "area(X') / area(X_safe) in [proved.lower, proved.upper] (value: their "
                                       "middle), X' = g^{-1}(Z), Z = B(c, r) minus the sphere world's disks"
                      : !cv.proved   ? "area(X') / area(X_safe), X' = g^{-1}(B(c, r)) as a polygon through its "
                                       "boundary curve"
                      : cv.polygon   ? "area(X') / area(X_safe) in [proved.lower, proved.upper] (value: "
                                       "their middle); polygon_value: X' = g^{-1}(B(c, r)) as a polygon "
                                       "through its boundary curve"
                                     : "area(X') / area(X_safe) in [proved.lower, proved.upper] (value: "
                                       "their middle; no polygon without figures)"},
        {"value", cv.value},
        {"area_x_prime", cv.area},
        {"area_safe_set", cv.safe_area},
        {"seconds", cv.seconds}};
    if (cv.polygon) {
      cov["polygon_value"] = cv.polygon_value;
      cov["polygon_area_x_prime"] = cv.polygon_area;
      cov["polygon_points"] = cv.points;
      cov["max_chord"] = cv.max_chord;
      cov["refinement_converged"] = cv.converged;
      cov["polygon_is_simple"] = cv.simple;
      cov["max_inverse_residual"] = cv.max_inverse_residual;
    }
    if (cv.proved) {
      // The same ratio proved (rounding included) from the local constants'
      // linear regions (relu maps) or det G = 1 (the shear map).
      const verify::ProvedCoverage& p = *cv.proved;
      cov["proved"] = {
          {"statement", c.sphere_world
                            ? "lower <= area(X') / area(X_safe) <= upper, rounding included: area(g^{-1}(B(c, r))) "
                              "minus the sum over the disks D_i of area(g^{-1}(D_i)) (disjoint subsets of "
                              "g^{-1}(B), the disks being certified disjoint and inside B), each bracketed over "
                              "conv(X_safe) like a ball's: summed over the linear regions of g, or pi r^2 for a "
                              "map with det G = 1; lower = ball's lower - sum of the disks' upper, upper = ball's "
                              "upper - sum of the disks' lower"
                            : "lower <= area(X') / area(X_safe) <= upper, rounding included: summed over the "
                              "linear regions of g (each cell's share of the ball's preimage in closed form, with "
                              "its error bound), or pi r^2 for a map with det G = 1"},
          {"lower", p.lower},
          {"upper", p.upper},
          {"area_x_prime_lower", p.area_lower},
          {"area_x_prime_upper", p.area_upper}};
    }
    if (c.data) cov["data_safe_share"] = c.data->safe_share;
    j["properties"]["coverage"] = cov;
    // The boundary curve for figures, thinned to about 4096 points.
    if (cv.polygon) {
      nlohmann::json curve = nlohmann::json::array();
      const size_t stride = std::max<size_t>(1, cv.boundary_world.size() / 4096);
      for (size_t i = 0; i < cv.boundary_world.size(); i += stride) curve.push_back(Vec(cv.boundary_world[i]));
      j["figures"]["x_prime_boundary_world"] = curve;
    }
  }
  if (c.local_constants) WriteLocalConstants(*c.local_constants, c.radius, &j);
  // Each gate is a property of its own (a test case in JUnit): properties.gate_max_kappa, ...
  for (const auto& g : c.gates)
    j["properties"]["gate_" + g.name] = {{"status", verify::VerdictName(g.status)},
                                         {"statement", g.explanation},
                                         {"limit", g.limit},
                                         {"lower_bound", Finite(g.name == "min_sigma" ? g.proved : g.attained)},
                                         {"upper_bound", Finite(g.name == "min_sigma" ? g.attained : g.proved)},
                                         {"method", "gate"}};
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
  if (c.gradient_flow) j["properties"]["gradient_flow"] = GradientFlowJson(*c.gradient_flow);
  if (c.moving_goal) j["properties"]["moving_goal"] = MovingGoalJson(*c.moving_goal);
  return j;
}

void RemoveTimings(nlohmann::json* j) {
  if (j->is_object()) {
    j->erase("seconds");
    j->erase("created_utc");
    for (auto& [key, value] : j->items()) RemoveTimings(&value);
  } else if (j->is_array()) {
    for (auto& value : *j) RemoveTimings(&value);
  }
}

}  // namespace diffeocert::reports
