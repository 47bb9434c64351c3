// A property file: one YAML (or JSON) file that states what `certify` proves
// about a model: the safe set, the normalisation, the ball's centre and
// radius, the planner rate and the gates a CI job enforces. The model is not
// part of it, so one property gates every model trained for it.
//
//   safe_set: room.geojson          # a path (relative to the file), or inline:
//                                   #   {wkt: "POLYGON ((...))"}, {geojson: {...}}, {scenario: corridor}
//   normalization: {scale: 0.0625, offset: 0.5}   # x_model = scale * x_world + offset
//   center_point: [0, 6]            # or center: [z1, z2] (z-space)
//   radius: max                     # or a number
//   lambda: 1.0
//   max_speed: 1.0                  # instead of lambda: the largest lambda whose certified sup |f| <= 1
//   gates: {min_coverage: 0.95, max_velocity: 40, max_kappa: 1e4, min_sigma: 1e-3}
//   sphere_world: auto               # or none, a JSON file, or {disks: [{center, radius, hole_world}]}
//
// See examples/corridor.property.yaml for every key. Unknown keys, wrong types
// and bad values are Error(kDataError) "<file>:<line>: <key>: <what>".
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/src/sphere_world.h>

namespace diffeocert::api {

// Where the safe set comes from.
struct SafeSetSource {
  enum class Kind { kFile, kWkt, kGeoJson, kScenario };
  Kind kind = Kind::kFile;
  std::string text;  // the path, the WKT or GeoJSON text, or the scenario name ("corridor")

  // "corridor" / "scenario:corridor" -> scenario; text starting with '{' -> GeoJSON;
  // POLYGON / MULTIPOLYGON / SRID=... -> WKT; anything else is a path.
  static SafeSetSource Guess(const std::string& text);
  // What the certificate records as safe_set.source: the path, "scenario:corridor",
  // or "inline WKT" / "inline GeoJSON" (with the property file's name when given).
  std::string Describe(const std::string& property_file = "") const;
};

// Which sphere world certify proves (docs/sphere-worlds.md): none (today's
// single ball, also when the model's metadata has disks), auto (a disk per
// hole from the map), or the given disks.
struct SphereWorldSpec {
  enum class Kind { kNone, kAuto, kDisks };
  Kind kind = Kind::kNone;
  SphereWorld world;   // kDisks
  std::string source;  // who gave it: "--sphere-world disks.json", "room.yaml:12 (sphere_world)"
};
// "auto", "none", or a JSON file of disks (read here: Error(kNoInput) when
// missing, kDataError naming the file and field when malformed).
SphereWorldSpec SphereWorldSpecFromText(const std::string& text, const std::string& source);

// Requirements beyond the safety proof; each becomes a property "gate_<name>".
struct Gates {
  std::optional<double> min_coverage;  // area(X') / area(X_safe), in [0, 1]
  std::optional<double> max_velocity;  // certified velocity bound, world units per second at lambda
  std::optional<double> max_kappa;     // certified overshoot constant kappa
  std::optional<double> min_sigma;     // certified lower bound of sigma_min(G) on X'
  bool any() const { return min_coverage || max_velocity || max_kappa || min_sigma; }
};

// Everything optional: a field that is set wins when two specs are merged.
struct PropertySpec {
  std::string name;         // a short name for reports (JUnit suite, headings)
  std::string description;  // a sentence for reports
  std::optional<SafeSetSource> safe_set;
  std::optional<std::vector<double>> input_scale, input_offset;  // one number or one per axis
  std::optional<Eigen::Vector2d> center_point;                   // world
  std::optional<Eigen::Vector2d> center;                         // z-space
  bool radius_max = false;                                       // "max": the largest provable radius
  std::optional<double> radius;
  std::optional<double> lambda;
  // The robot's top speed V (world units/s): certify finds the largest lambda
  // whose certified sup |f| is <= V and certifies at it (excludes lambda).
  std::optional<double> max_speed;
  // A disk robot's radius rho (world units): the safe set is eroded by it
  // (geometry/erosion.h) before anything is proved.
  std::optional<double> robot_radius;
  std::optional<double> goal_speed_bound;  // S7: a moving goal's speed bound b (world units/s)
  std::optional<std::string> method;       // auto | exact | branch-and-bound | search
  std::optional<double> tolerance;
  std::optional<std::string> data;        // labelled points (S10)
  std::optional<std::string> world_unit;  // e.g. "m": the reports' unit of world lengths
  std::vector<Eigen::Vector2d> goals;     // extra goals (world) for the report's trajectories
  Gates gates;
  std::optional<SphereWorldSpec> sphere_world;

  // `overrides` wins field by field (a centre given either way replaces both of ours).
  PropertySpec MergedWith(const PropertySpec& overrides) const;
};

struct PropertyFile {
  std::string path;    // as given
  std::string sha256;  // of the file's bytes
  PropertySpec spec;   // relative paths already resolved against the file's folder
};

// Reads and validates a .yaml / .yml / .json property file. A missing file is
// Error(kNoInput); anything malformed is Error(kDataError) naming file and line.
PropertyFile ReadPropertyFile(const std::string& path);
// The same from text; `source` names it in errors, `base_dir` resolves relative paths.
PropertySpec ParsePropertySpec(const std::string& text, const std::string& source, const std::string& base_dir);

}  // namespace diffeocert::api
