#include <diffeocert/src/sphere_world.h>

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include <diffeocert/src/error.h>

namespace diffeocert {

namespace {

std::string Shortest(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, result.ptr);
}

Eigen::Vector2d ReadPoint(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2) ThrowDataError(where + ": expected [x, y]");
  Eigen::Vector2d p;
  for (int k = 0; k < 2; ++k) {
    if (!j[k].is_number() || !std::isfinite(j[k].get<double>())) ThrowDataError(where + ": expected finite numbers");
    p[k] = j[k].get<double>();
  }
  return p;
}

}  // namespace

SphereWorld ParseSphereWorldJson(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(source + ": sphere_world: not valid JSON (" + std::string(e.what()).substr(0, 80) + ")");
  }
  if (!j.is_object() || !j.contains("disks") || !j["disks"].is_array())
    ThrowDataError(source + ": sphere_world: expected an object with an array \"disks\"");
  SphereWorld world;
  for (size_t i = 0; i < j["disks"].size(); ++i) {
    const auto& d = j["disks"][i];
    const std::string where = source + ": sphere_world.disks[" + std::to_string(i) + "]";
    if (!d.is_object()) ThrowDataError(where + ": expected an object");
    for (const char* key : {"center", "radius", "hole_world"})
      if (!d.contains(key)) ThrowDataError(where + ": missing \"" + key + "\"");
    SphereWorldDisk disk;
    disk.center = ReadPoint(d["center"], where + ".center");
    disk.hole_world = ReadPoint(d["hole_world"], where + ".hole_world");
    if (!d["radius"].is_number() || !std::isfinite(d["radius"].get<double>()) || !(d["radius"].get<double>() > 0))
      ThrowDataError(where + ".radius: expected a finite number > 0");
    disk.radius = d["radius"].get<double>();
    world.disks.push_back(disk);
  }
  return world;
}

std::string SphereWorldToJson(const SphereWorld& world) {
  std::string out = "{\"disks\": [";
  for (size_t i = 0; i < world.disks.size(); ++i) {
    const auto& d = world.disks[i];
    if (i) out += ", ";
    out += "{\"center\": [" + Shortest(d.center.x()) + ", " + Shortest(d.center.y()) +
           "], \"radius\": " + Shortest(d.radius) + ", \"hole_world\": [" + Shortest(d.hole_world.x()) + ", " +
           Shortest(d.hole_world.y()) + "]}";
  }
  return out + "]}";
}

}  // namespace diffeocert
