// Property files: every key of the examples, errors that name the file, line
// and key, relative paths, inline safe sets, merging with overrides.
#include <diffeocert/api/property_file.h>

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "tests/support/test_support.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert::api {
namespace {

const std::string kExamples = std::string(DIFFEOCERT_SOURCE_DIR) + "/examples";

// The error a text raises: its exit code and message.
std::pair<ExitCode, std::string> ErrorOf(const std::string& text) {
  try {
    ParsePropertySpec(text, "p.yaml", "/base");
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  return {ExitCode::kSuccess, ""};
}

TEST(PropertyFileTest, CorridorExampleHasEveryField) {
  const PropertyFile f = ReadPropertyFile(kExamples + "/corridor.property.yaml");
  EXPECT_EQ(f.sha256, Sha256Hex(ReadFileToString(kExamples + "/corridor.property.yaml")));
  const PropertySpec& p = f.spec;
  EXPECT_EQ(p.name, "corridor-safety");
  ASSERT_TRUE(p.safe_set);
  EXPECT_EQ(p.safe_set->kind, SafeSetSource::Kind::kScenario);
  EXPECT_EQ(p.safe_set->text, "corridor");
  EXPECT_EQ(p.input_scale, std::vector<double>{0.0625});
  EXPECT_EQ(p.input_offset, std::vector<double>{0.5});
  ASSERT_TRUE(p.center_point);
  EXPECT_EQ(*p.center_point, Eigen::Vector2d(0, 6));
  EXPECT_FALSE(p.center);
  EXPECT_TRUE(p.radius_max);
  EXPECT_FALSE(p.radius);
  EXPECT_EQ(p.lambda, 1.0);
  EXPECT_EQ(p.world_unit, "m");
  ASSERT_EQ(p.goals.size(), 1u);
  EXPECT_EQ(p.goals[0], Eigen::Vector2d(3, -1));
  EXPECT_EQ(p.gates.min_coverage, 0.94);
  EXPECT_FALSE(p.gates.max_velocity);
}

TEST(PropertyFileTest, RoomExampleIsJsonWithARelativePath) {
  const PropertyFile f = ReadPropertyFile(kExamples + "/room.property.json");
  ASSERT_TRUE(f.spec.safe_set);
  EXPECT_EQ(f.spec.safe_set->kind, SafeSetSource::Kind::kFile);
  EXPECT_EQ(f.spec.safe_set->text, kExamples + "/room_with_pillar.geojson");  // beside the property file
  EXPECT_EQ(f.spec.gates.min_coverage, 0.5);
  EXPECT_EQ(f.spec.goals.at(0), Eigen::Vector2d(3, -5));
}

TEST(PropertyFileTest, SphereWorldAutoNoneAndInlineDisks) {
  const PropertySpec a = ParsePropertySpec("sphere_world: auto\n", "p.yaml", "");
  ASSERT_TRUE(a.sphere_world.has_value());
  EXPECT_EQ(a.sphere_world->kind, SphereWorldSpec::Kind::kAuto);
  EXPECT_EQ(a.sphere_world->source, "p.yaml:1 (sphere_world: auto)");
  EXPECT_EQ(ParsePropertySpec("sphere_world: none\n", "p.yaml", "").sphere_world->kind, SphereWorldSpec::Kind::kNone);
  const PropertySpec d = ParsePropertySpec(
      "name: x\nsphere_world: {disks: [{center: [0.5, -1], radius: 0.25, hole_world: [3, 4]}]}\n", "p.yaml", "");
  ASSERT_EQ(d.sphere_world->kind, SphereWorldSpec::Kind::kDisks);
  ASSERT_EQ(d.sphere_world->world.disks.size(), 1u);
  EXPECT_EQ(d.sphere_world->world.disks[0].center, Eigen::Vector2d(0.5, -1));
  EXPECT_EQ(d.sphere_world->world.disks[0].radius, 0.25);
  EXPECT_EQ(d.sphere_world->world.disks[0].hole_world, Eigen::Vector2d(3, 4));
  // The flag (an override) wins over the file.
  PropertySpec flag;
  flag.sphere_world = SphereWorldSpec{};
  EXPECT_EQ(d.MergedWith(flag).sphere_world->kind, SphereWorldSpec::Kind::kNone);
  auto [code, what] = ErrorOf("sphere_world: {disks: [{center: [0, 0], radius: 0}]}\n");
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_EQ(what.rfind("p.yaml:1: sphere_world.disks[0]: missing \"hole_world\"", 0), 0u) << what;
}

TEST(PropertyFileTest, UnknownKeysNameTheKeyAndTheLine) {
  auto [code, what] = ErrorOf("safe_set: room.wkt\nradious: 2\n");
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_EQ(what.rfind("p.yaml:2: unknown key \"radious\" (known: center, center_point, data, description, gates, "
                       "goal_speed_bound, goals, lambda, max_speed, method, name, normalization, radius, robot_radius, "
                       "safe_set, sphere_world, tolerance, units)",
                       0),
            0u)
      << what;
  std::tie(code, what) = ErrorOf("safe_set: room.wkt\ngates:\n  min_coverage: 0.9\n  max_velocty: 3\n");
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(what.find("p.yaml:4: unknown key \"gates.max_velocty\""), std::string::npos) << what;
  std::tie(code, what) = ErrorOf("{\"safe_set\": \"a.wkt\",\n \"normalization\": {\"scale\": 1, \"ofset\": 0}}");
  EXPECT_NE(what.find("p.yaml:2: unknown key \"normalization.ofset\""), std::string::npos) << what;
}

TEST(PropertyFileTest, BadValuesNameTheKeyAndTheLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"radius: big\n", "p.yaml:1: radius: expected a number, got \"big\""},
      {"radius: -1\n", "p.yaml:1: radius: must be >= 0 or max"},
      {"\ncenter_point: [1]\n", "p.yaml:2: center_point: expected a point [x, y]"},
      {"center_point: [1, x]\n", "p.yaml:1: center_point[1]: expected a number, got \"x\""},
      {"lambda: 0\n", "p.yaml:1: lambda: must be > 0"},
      {"gates: {min_coverage: 95}\n", "p.yaml:1: gates.min_coverage: must be in [0, 1] (a share, not a percentage)"},
      {"gates: {max_kappa: -2}\n", "p.yaml:1: gates.max_kappa: must be > 0"},
      {"normalization: {scale: 0}\n", "p.yaml:1: normalization.scale: must be non-zero"},
      {"method: fast\n", "p.yaml:1: method: unknown method \"fast\""},
      {"tolerance: 2\n", "p.yaml:1: tolerance: must be in (0, 1)"},
      {"radius: 1\nradius: 2\n", "p.yaml:2: key \"radius\" given twice"},
      {"center: [0, 0]\ncenter_point: [1, 1]\n", "p.yaml:1: center: give center_point or center, not both"},
      {"safe_set: {wkt: a, file: b}\n", "p.yaml:1: safe_set: give exactly one of file, wkt, geojson, scenario"},
      {"safe_set: {scenario: maze}\n", "p.yaml:1: safe_set.scenario: unknown scenario \"maze\""},
      {"goals: [3, -1]\n", "p.yaml:1: goals[0]: expected a point [x, y]"},
      {"radius: [1, 2\n", "p.yaml:2: not valid YAML/JSON"},
      {"- a\n- b\n", "p.yaml:1: expected a mapping (key: value)"},
      {"", "p.yaml: empty property file"},
  };
  for (const auto& [text, message] : cases) {
    const auto [code, what] = ErrorOf(text);
    EXPECT_EQ(code, ExitCode::kDataError) << text;
    EXPECT_EQ(what.rfind(message, 0), 0u) << "text: " << text << "\n got: " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;  // one line
  }
}

TEST(PropertyFileTest, InlineSafeSets) {
  PropertySpec p = ParsePropertySpec("safe_set: \"POLYGON ((0 0, 1 0, 1 1, 0 1))\"\n", "p.yaml", "/base");
  EXPECT_EQ(p.safe_set->kind, SafeSetSource::Kind::kWkt);
  p = ParsePropertySpec("safe_set:\n  wkt: POLYGON ((0 0, 1 0, 1 1, 0 1))\n", "p.yaml", "/base");
  EXPECT_EQ(p.safe_set->kind, SafeSetSource::Kind::kWkt);
  EXPECT_EQ(p.safe_set->text, "POLYGON ((0 0, 1 0, 1 1, 0 1))");
  p = ParsePropertySpec(
      "safe_set:\n  geojson:\n    type: Polygon\n    coordinates: [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]\n",
      "p.yaml", "/base");
  EXPECT_EQ(p.safe_set->kind, SafeSetSource::Kind::kGeoJson);
  EXPECT_EQ(nlohmann::json::parse(p.safe_set->text),
            nlohmann::json::parse(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]})"));
  p = ParsePropertySpec("safe_set: {file: rooms/a.wkt}\ndata: d.csv\n", "p.yaml", "/base");
  EXPECT_EQ(p.safe_set->text, "/base/rooms/a.wkt");
  EXPECT_EQ(p.data, "/base/d.csv");
  p = ParsePropertySpec("safe_set: /abs/a.wkt\n", "p.yaml", "/base");
  EXPECT_EQ(p.safe_set->text, "/abs/a.wkt");
  EXPECT_EQ(SafeSetSource::Guess("scenario:corridor").kind, SafeSetSource::Kind::kScenario);
  EXPECT_EQ(SafeSetSource::Guess("  {\"type\": \"Polygon\"}").kind, SafeSetSource::Kind::kGeoJson);
  EXPECT_EQ(SafeSetSource::Guess("multipolygon (((0 0, 1 0, 1 1)))").kind, SafeSetSource::Kind::kWkt);
  EXPECT_EQ(SafeSetSource::Guess("polygons.wkt").kind, SafeSetSource::Kind::kFile);
  EXPECT_EQ(SafeSetSource::Guess("POLYGON Z ((0 0 0, 1 0 0, 1 1 0))").kind, SafeSetSource::Kind::kWkt);
  EXPECT_EQ(SafeSetSource::Guess("POLYGON ((0 0, 1 0, 1 1))").Describe("p.yaml"), "inline WKT in p.yaml");
}

TEST(PropertyFileTest, OverridesWinFieldByField) {
  const PropertySpec file = ParsePropertySpec(
      "safe_set: a.wkt\ncenter_point: [0, 6]\nradius: 2\nlambda: 2\ngates: {min_coverage: 0.9, max_kappa: 10}\n",
      "p.yaml", "/base");
  PropertySpec flags;
  flags.center = Eigen::Vector2d(1, 1);
  flags.radius_max = true;
  flags.gates.max_kappa = 20;
  const PropertySpec m = file.MergedWith(flags);
  EXPECT_EQ(m.safe_set->text, "/base/a.wkt");
  EXPECT_FALSE(m.center_point);  // a centre given either way replaces both
  EXPECT_EQ(m.center, Eigen::Vector2d(1, 1));
  EXPECT_TRUE(m.radius_max);
  EXPECT_FALSE(m.radius);
  EXPECT_EQ(m.lambda, 2.0);
  EXPECT_EQ(m.gates.min_coverage, 0.9);
  EXPECT_EQ(m.gates.max_kappa, 20.0);
}

// Before: the self-referencing alias crashed (SIGSEGV, unbounded recursion);
// the alias bomb took 15 s and 3.9 GB before an uncaught bad_alloc; a later
// document was ignored; a name not in UTF-8 failed only when a report was
// rendered, naming neither file nor key.
TEST(PropertyFileTest, AliasesDocumentsAndEncodingsAreBounded) {
  auto expect = [](const std::string& text, const std::string& message) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto [code, what] = ErrorOf(text);
    EXPECT_EQ(code, ExitCode::kDataError) << text;
    EXPECT_EQ(what.rfind(message, 0), 0u) << "text: " << text << "\n got: " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  };
  expect("safe_set: &a {geojson: *a}\n",
         "p.yaml:1: safe_set.geojson: nested more than 64 levels deep (an alias that contains itself?)");
  expect("safe_set:\n  geojson: &a [1, [*a]]\n", "p.yaml:2: safe_set.geojson: nested more than 64 levels deep");
  std::string bomb = "a0: &a0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]\n";
  for (int i = 1; i <= 9; ++i)
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + [&] {
      std::string list;
      for (int k = 0; k < 10; ++k) list += (k ? ", *a" : "*a") + std::to_string(i - 1);
      return list;
    }() + "]\n";
  // The anchors live inside the GeoJSON value (unknown keys elsewhere are refused first).
  std::string indented;
  for (size_t at = 0, next; at < bomb.size(); at = next + 1) {
    next = bomb.find('\n', at);
    indented += "    " + bomb.substr(at, next - at) + "\n";
  }
  expect("safe_set:\n  geojson:\n" + indented,
         "p.yaml:3: safe_set.geojson: expands to more than 1048576 values (aliases repeated into an exponential "
         "expansion?)");
  expect("name: a\n---\nname: b\n", "p.yaml:3: a second YAML document (2 in all); a property file holds one");
  // (A YAML escape "caf\xe9" is the code point U+00E9, valid; a raw byte 0xE9 is not UTF-8.)
  expect("name: caf\xe9\n", "p.yaml:1: name: not valid UTF-8 (incomplete UTF-8 string; last byte: 0xE9)");
  expect("units: \xff\n", "p.yaml:1: units: not valid UTF-8");
  expect("safe_set: {geojson: {type: \"\xc3\"}}\n", "p.yaml:1: safe_set.geojson: not valid UTF-8");
  // A small, honest use of aliases still reads.
  const PropertySpec spec = ParsePropertySpec("center_point: &c [1, 2]\ngoals: [*c, *c]\n", "p.yaml", "/base");
  ASSERT_EQ(spec.goals.size(), 2u);
  EXPECT_EQ(spec.goals[1], Eigen::Vector2d(1, 2));
}

// Before: `{...} garbage` in a .json property file was read as YAML and accepted.
TEST(PropertyFileTest, JsonFilesAreStrictJson) {
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/trailing.json";
  std::ofstream(path) << "{\"radius\": 1} {\"radius\": 2}";
  try {
    ReadPropertyFile(path);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_EQ(std::string(e.what()).rfind(path + ": not valid JSON at byte 15 (", 0), 0u) << e.what();
  }
  std::ofstream(dir + "/ok.json") << "{\"radius\": 1.5}\n";
  EXPECT_EQ(*ReadPropertyFile(dir + "/ok.json").spec.radius, 1.5);
}

TEST(PropertyFileTest, FileErrors) {
  try {
    ReadPropertyFile("/nonexistent/p.yaml");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kNoInput);
  }
  try {
    ReadPropertyFile(kExamples + "/room_with_pillar.geojson");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kUsage);
  }
}

}  // namespace
}  // namespace diffeocert::api
