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
  j["safe_set"] = {{"source", in.safe_set_source}, {"sha256", in.safe_set_sha256}, {"area", in.safe_set_area}};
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
  bc["witness"] = {{"x_world", Vec(b.witness.x_world)},
                   {"x_model", Vec(b.witness.x_model)},
                   {"value", b.witness.value},
                   {"edge", b.witness.edge},
                   {"t", b.witness.t}};
  bc["method"] = b.method;
  bc["worst_case_found_by"] = b.worst_case_by;
  bc["edges"] = b.edges;
  if (b.method == "exact-relu-sweep") {
    bc["pieces"] = b.pieces;
    bc["splits"] = b.splits;
    bc["relaxed_units"] = b.relaxed_units;
  } else {
    bc["boxes"] = b.boxes;
  }
  bc["max_piece_rounding_bound"] = b.max_piece_error;
  bc["evaluations"] = b.evaluations;
  bc["seconds"] = b.seconds;
  if (b.search) {
    bc["search"] = {{"value", b.search->value},
                    {"x_world", Vec(b.search->x_world)},
                    {"found_by", b.search->found_by},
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
  return j;
}

}  // namespace diffeocert::reports
