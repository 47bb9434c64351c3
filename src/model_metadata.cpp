#include <diffeocert/src/model_metadata.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include <diffeocert/src/error.h>

namespace diffeocert {

namespace {

class HintReader {
 public:
  HintReader(const std::string& source, int dim) : source_(source), dim_(dim) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    ThrowDataError(source_ + ": __metadata__ " + key + ": " + what);
  }

  nlohmann::json Parse(const std::string& key, const std::string& text) const {
    try {
      return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      Fail(key, "not valid JSON (" + std::string(e.what()).substr(0, 80) + ")");
    }
  }

  std::vector<double> Numbers(const std::string& key, const nlohmann::json& j, size_t size) const {
    if (!j.is_array() || j.size() != size) Fail(key, "expected an array of " + std::to_string(size) + " numbers");
    std::vector<double> out;
    for (const auto& v : j) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) Fail(key, "expected finite numbers");
      out.push_back(v.get<double>());
    }
    return out;
  }

  Normalization ReadNormalization(const std::string& key, const nlohmann::json& j) const {
    if (!j.is_object() || !j.contains("scale") || !j.contains("offset"))
      Fail(key, "expected {\"scale\": [...], \"offset\": [...]}");
    // One number for every axis, or one per axis.
    auto axis = [&](const char* name) {
      const nlohmann::json& v = j[name];
      const nlohmann::json list = v.is_number() ? nlohmann::json::array({v}) : v;
      const size_t size = list.is_array() && list.size() == 1 ? 1 : static_cast<size_t>(dim_);
      const std::vector<double> x = Numbers(key + "." + name, list, size);
      Eigen::VectorXd out(dim_);
      for (int d = 0; d < dim_; ++d) out(d) = x[size == 1 ? 0 : d];
      return out;
    };
    Normalization n{axis("scale"), axis("offset")};
    if ((n.scale.array() == 0).any()) Fail(key + ".scale", "scale must be non-zero");
    return n;
  }

  double ReadRadius(const std::string& key, const nlohmann::json& j) const {
    if (!j.is_number() || !std::isfinite(j.get<double>()) || j.get<double>() < 0)
      Fail(key, "expected a finite number >= 0");
    return j.get<double>();
  }

  Eigen::Vector2d ReadPoint(const std::string& key, const nlohmann::json& j) const {
    const std::vector<double> v = Numbers(key, j, 2);
    return Eigen::Vector2d(v[0], v[1]);
  }

 private:
  const std::string& source_;
  int dim_;
};

}  // namespace

ModelHints ReadModelHints(const std::map<std::string, std::string>& metadata, const std::string& source, int dim) {
  ModelHints hints;
  const HintReader r(source, dim);
  auto it = metadata.find("diffeocert_train_config");
  if (it != metadata.end()) {
    const std::string key = "diffeocert_train_config";
    const nlohmann::json c = r.Parse(key, it->second);
    if (!c.is_object()) r.Fail(key, "not a JSON object");
    if (c.contains("normalization"))
      hints.normalization = r.ReadNormalization(key + ".normalization", c["normalization"]);
    if (dim == 2 && c.contains("goal_world")) hints.goal_world = r.ReadPoint(key + ".goal_world", c["goal_world"]);
    if (c.contains("robot_radius")) hints.robot_radius = r.ReadRadius(key + ".robot_radius", c["robot_radius"]);
    if (c.contains("safe_set") && c["safe_set"].is_string()) hints.safe_set = c["safe_set"].get<std::string>();
    if (dim == 2 && c.contains("data") && c["data"].is_object() && c["data"].contains("box") &&
        !c["data"]["box"].is_null()) {
      const nlohmann::json& b = c["data"]["box"];
      if (!b.is_object() || !b.contains("lo") || !b.contains("hi"))
        r.Fail(key + ".data.box", "expected {\"lo\", \"hi\"}");
      hints.box_lo = r.ReadPoint(key + ".data.box.lo", b["lo"]);
      hints.box_hi = r.ReadPoint(key + ".data.box.hi", b["hi"]);
    } else if (dim == 2 && hints.safe_set == "corridor") {
      hints.box_lo = Eigen::Vector2d(-8, -8);  // the corridor's bounding box (geometry::CorridorScenario::WorldBox)
      hints.box_hi = Eigen::Vector2d(8, 8);
    }
  }
  it = metadata.find("normalization");
  if (it != metadata.end())
    hints.normalization = r.ReadNormalization("normalization", r.Parse("normalization", it->second));
  it = metadata.find("goal_world");
  if (it != metadata.end() && dim == 2) hints.goal_world = r.ReadPoint("goal_world", r.Parse("goal_world", it->second));
  it = metadata.find("sphere_world");
  if (it != metadata.end()) hints.sphere_world = ParseSphereWorldJson(it->second, source + ": __metadata__");
  it = metadata.find("robot_radius");
  if (it != metadata.end()) hints.robot_radius = r.ReadRadius("robot_radius", r.Parse("robot_radius", it->second));
  return hints;
}

}  // namespace diffeocert
