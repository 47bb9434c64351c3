#include <diffeocert/reports/certificate_reader.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::reports {

namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& field, const std::string& what) {
  ThrowDataError(path + ": " + field + ": " + what);
}

const nlohmann::json& Field(const nlohmann::json& j, const std::string& path, const std::string& name,
                            const std::string& where) {
  if (!j.is_object() || !j.contains(name)) Fail(path, where.empty() ? name : where + "." + name, "missing");
  return j[name];
}

double Number(const nlohmann::json& j, const std::string& path, const std::string& field) {
  if (!j.is_number()) Fail(path, field, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(path, field, "not finite");
  return v;
}

std::string String(const nlohmann::json& j, const std::string& path, const std::string& field) {
  if (!j.is_string()) Fail(path, field, "expected a string");
  return j.get<std::string>();
}

Eigen::VectorXd Vector(const nlohmann::json& j, const std::string& path, const std::string& field, int n) {
  if (!j.is_array() || static_cast<int>(j.size()) != n)
    Fail(path, field, "expected an array of " + std::to_string(n) + " numbers");
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = Number(j[i], path, field + "[" + std::to_string(i) + "]");
  return v;
}

}  // namespace

PlanningCertificate ParsePlanningCertificate(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(path + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
  }
  if (!j.is_object()) ThrowDataError(path + ": not a certificate (expected a JSON object)");
  PlanningCertificate c;
  c.path = path;
  const std::string schema = String(Field(j, path, "schema", ""), path, "schema");
  if (schema != kCertificateSchema)
    Fail(path, "schema", "expected \"" + std::string(kCertificateSchema) + "\", got \"" + schema + "\"");
  c.verdict = String(Field(j, path, "verdict", ""), path, "verdict");
  if (c.verdict != "certified" && c.verdict != "violated" && c.verdict != "inconclusive")
    Fail(path, "verdict", "expected certified, violated or inconclusive, got \"" + c.verdict + "\"");
  const auto& model = Field(j, path, "model", "");
  c.model_path = String(Field(model, path, "path", "model"), path, "model.path");
  c.model_sha256 = String(Field(model, path, "sha256", "model"), path, "model.sha256");
  if (c.model_path != "shear" && c.model_sha256.size() != 64) Fail(path, "model.sha256", "expected 64 hex digits");
  const auto& norm = Field(j, path, "normalization", "");
  c.normalization.scale = Vector(Field(norm, path, "scale", "normalization"), path, "normalization.scale", 2);
  c.normalization.offset = Vector(Field(norm, path, "offset", "normalization"), path, "normalization.offset", 2);
  if ((c.normalization.scale.array() == 0).any()) Fail(path, "normalization.scale", "must be non-zero");
  c.center = Vector(Field(j, path, "center", ""), path, "center", 2);
  if (j.contains("center_point") && !j["center_point"].is_null())
    c.center_point_world = Vector(j["center_point"], path, "center_point", 2);
  c.radius = Number(Field(j, path, "radius", ""), path, "radius");
  if (!(c.radius >= 0)) Fail(path, "radius", "must be >= 0");
  const auto& set = Field(j, path, "safe_set", "");
  c.safe_set_wkt = String(Field(set, path, "wkt", "safe_set"), path, "safe_set.wkt");
  c.safe_set_sha256 = String(Field(set, path, "sha256", "safe_set"), path, "safe_set.sha256");
  c.safe_set_source = String(Field(set, path, "source", "safe_set"), path, "safe_set.source");
  if (j.contains("properties") && j["properties"].is_object()) {
    const auto& p = j["properties"];
    if (p.contains("stability") && p["stability"].is_object() && p["stability"].contains("kappa") &&
        p["stability"]["kappa"].is_object() && p["stability"]["kappa"].contains("upper_bound") &&
        !p["stability"]["kappa"]["upper_bound"].is_null())
      c.kappa_upper_bound =
          Number(p["stability"]["kappa"]["upper_bound"], path, "properties.stability.kappa.upper_bound");
    if (p.contains("velocity") && p["velocity"].is_object() && p["velocity"].value("status", "") == "certified" &&
        p["velocity"].contains("upper_bound_world") && p["velocity"].contains("lambda")) {
      const double bound = Number(p["velocity"]["upper_bound_world"], path, "properties.velocity.upper_bound_world");
      const double lambda = Number(p["velocity"]["lambda"], path, "properties.velocity.lambda");
      if (!(bound > 0 && std::isfinite(bound) && lambda > 0 && std::isfinite(lambda)))
        Fail(path, "properties.velocity", "upper_bound_world and lambda must be finite numbers > 0");
      c.speed_per_lambda = bound / lambda;
    }
    if (p.contains("sphere_world") && !p["sphere_world"].is_null())
      c.sphere_world = ParseSphereWorldJson(p["sphere_world"].dump(), path + ": properties");
  }
  if (j.contains("robot") && j["robot"].is_object()) {
    c.robot_radius = Number(Field(j["robot"], path, "radius", "robot"), path, "robot.radius");
    if (!(*c.robot_radius >= 0 && std::isfinite(*c.robot_radius)))
      Fail(path, "robot.radius", "must be a finite number >= 0");
  }
  if (j.contains("lambda") && !j["lambda"].is_null()) {
    c.lambda = Number(j["lambda"], path, "lambda");
    if (!(*c.lambda > 0 && std::isfinite(*c.lambda))) Fail(path, "lambda", "must be a finite number > 0");
  }
  if (j.contains("figures") && j["figures"].is_object() && j["figures"].contains("x_prime_boundary_world")) {
    // One curve [[x, y], ...], or a list of curves (the longest is drawn).
    const nlohmann::json* curve = &j["figures"]["x_prime_boundary_world"];
    if (curve->is_array() && !curve->empty() && (*curve)[0].is_array() && !(*curve)[0].empty() &&
        (*curve)[0][0].is_array()) {
      const nlohmann::json* longest = &(*curve)[0];
      for (const auto& c2 : *curve)
        if (c2.is_array() && c2.size() > longest->size()) longest = &c2;
      curve = longest;
    }
    if (curve->is_array())
      for (size_t i = 0; i < curve->size(); ++i)
        c.x_prime_boundary_world.push_back(
            Vector((*curve)[i], path, "figures.x_prime_boundary_world[" + std::to_string(i) + "]", 2));
  }
  return c;
}

PlanningCertificate ReadPlanningCertificate(const std::string& path) {
  return ParsePlanningCertificate(ReadFileToString(path), path);
}

}  // namespace diffeocert::reports
