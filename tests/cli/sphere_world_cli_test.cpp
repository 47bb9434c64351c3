// certify with a sphere world end to end: the disks from the model's metadata
// (key "sphere_world"), a property file (`sphere_world: auto`) and the flag
// (--sphere-world FILE|auto|none, which wins); refusals with exit 65 and a
// one-line message naming the disk; a planted ring violation whose witness
// `diffeocert eval` re-evaluates outside the disk.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "tests/cli/cli_run.h"
#include "tests/support/soundness_campaign.h"
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sphere_world.h>

namespace diffeocert::testing {
namespace {

const char* kAnnulus = "POLYGON ((-4 -4, 4 -4, 4 4, -4 4, -4 -4), (1.2 -0.3, 1.2 0.3, 1.8 0.3, 1.8 -0.3, 1.2 -0.3))";
const char* kTwoHoles =
    "POLYGON ((-4 -4, 4 -4, 4 4, -4 4, -4 -4), (1.2 -0.3, 1.2 0.3, 1.8 0.3, 1.8 -0.3, 1.2 -0.3), "
    "(-1.8 -0.3, -1.8 0.3, -1.2 0.3, -1.2 -0.3, -1.8 -0.3))";

// A near-isometric BiLipNet (mu = 1, nu = 1.05 per layer), with `metadata`.
std::string WriteModel(const std::string& name, const std::map<std::string, std::string>& metadata) {
  campaign::Rng rng(5);
  campaign::ModelSpec spec;
  spec.depth = 2;
  spec.units = {8};
  BiLipNetParams p = campaign::RandomBiLipNet(spec, rng);
  for (auto& m : p.mon) {
    m.logmu = 0;
    m.logtau = std::log(1.05);
  }
  TensorFile file = p.ToTensorFile();
  file.metadata = metadata;
  return Write(name, SerializeSafetensors(file, "F64"));
}

nlohmann::json ReadJsonFile(const std::string& path) { return nlohmann::json::parse(Slurp(path)); }

std::string Common(const std::string& model, const std::string& wkt_path) {
  return "certify --model " + model + " --safe-set " + wkt_path +
         " --center-point=0,0 --no-coverage --no-local-bounds --no-figures --no-search --reproducible";
}

TEST(SphereWorldCli, MetadataPropertyAndFlagInTheirOrder) {
  const std::string wkt = Write("annulus.wkt", kAnnulus);
  // First the auto disk from the flag: its certified centre and radius.
  const std::string plain = WriteModel("plain.safetensors", {});
  const CliRun a = Diffeocert(Common(plain, wkt) + " --sphere-world auto --json " + TempDir() + "/auto.json");
  ASSERT_EQ(a.code, 0) << a.err;
  const nlohmann::json ca = ReadJsonFile(TempDir() + "/auto.json");
  const nlohmann::json& sw = ca["properties"]["sphere_world"];
  EXPECT_EQ(sw["status"], "certified");
  EXPECT_EQ(sw["auto"], true);
  ASSERT_EQ(sw["disks"].size(), 1u);
  const nlohmann::json& d = sw["disks"][0];
  EXPECT_EQ(d["hole"]["hole"], 0);
  const double rho = d["radius"].get<double>(), max_upper = d["ring_maximum"]["upper_bound"].get<double>();
  EXPECT_GT(rho, max_upper);
  EXPECT_EQ(rho, std::nextafter(max_upper, 1e300));  // the smallest certified radius
  EXPECT_NE(ca["properties"]["boundary_clearance"]["statement"].get<std::string>().find("assigned to the exterior"),
            std::string::npos);

  // The same disk recorded in the model's metadata: certify proves it by default.
  SphereWorld world;
  world.disks.push_back({Eigen::Vector2d(d["center"][0].get<double>(), d["center"][1].get<double>()), rho * 1.01,
                         Eigen::Vector2d(1.5, 0)});
  const std::string with_disks = WriteModel("disks.safetensors", {{"sphere_world", SphereWorldToJson(world)}});
  const CliRun m = Diffeocert(Common(with_disks, wkt) + " --radius 3.9 --json " + TempDir() + "/meta.json");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.err.find("sphere world from " + with_disks + " (model metadata sphere_world) (1 disk(s))"),
            std::string::npos)
      << m.err;
  const nlohmann::json cm = ReadJsonFile(TempDir() + "/meta.json");
  EXPECT_EQ(cm["properties"]["sphere_world"]["radii"], "given");
  EXPECT_EQ(cm["properties"]["sphere_world"]["disks"][0]["radius"].get<double>(), rho * 1.01);

  // A property file's `sphere_world: none` overrides the metadata: today's certificate.
  const std::string prop = Write("none.yaml", "sphere_world: none\n");
  const CliRun n = Diffeocert(Common(with_disks, wkt) + " --property " + prop + " --json " + TempDir() + "/none.json");
  EXPECT_EQ(n.code, 0) << n.err;  // the hole ring is far from the ball's boundary? no: the ball reaches it
  const nlohmann::json cn = ReadJsonFile(TempDir() + "/none.json");
  EXPECT_FALSE(cn["properties"].contains("sphere_world"));
  // ... and the flag overrides the property file.
  const CliRun f = Diffeocert(Common(with_disks, wkt) + " --property " + prop + " --sphere-world auto --json " +
                              TempDir() + "/f.json");
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_EQ(ReadJsonFile(TempDir() + "/f.json")["properties"]["sphere_world"]["auto"], true);

  // A planted violation: rho 1e-6 below the proved maximum, with a witness that eval re-evaluates.
  SphereWorld tight = world;
  tight.disks[0].radius = d["ring_maximum"]["lower_bound"].get<double>() - 1e-6;
  const std::string tight_path = Write("tight.json", SphereWorldToJson(tight));
  const CliRun v = Diffeocert(Common(plain, wkt) + " --radius 3.9 --sphere-world " + tight_path + " --json " +
                              TempDir() + "/v.json");
  EXPECT_EQ(v.code, 1) << v.err;
  const nlohmann::json cv = ReadJsonFile(TempDir() + "/v.json");
  EXPECT_EQ(cv["verdict"], "violated");
  // The safety proof's own verdict is the disks' too (it was "certified" from the exterior rings alone).
  EXPECT_EQ(cv.value("safety_verdict", cv["verdict"].get<std::string>()), "violated") << cv.dump();
  const nlohmann::json& w = cv["properties"]["sphere_world"]["disks"][0]["ring_maximum"]["witness"]["x_world"];
  const std::string points = Write("w.csv", w[0].dump() + "," + w[1].dump() + "\n");
  const CliRun e = Diffeocert("eval --model " + plain + " --points " + points + " --no-jacobian");
  ASSERT_EQ(e.code, 0) << e.err;
  const nlohmann::json g = nlohmann::json::parse(e.out)["g"][0];
  const double dx = g[0].get<double>() - tight.disks[0].center.x(), dy = g[1].get<double>() - tight.disks[0].center.y();
  EXPECT_GT(std::hypot(dx, dy), tight.disks[0].radius);
}

TEST(SphereWorldCli, BadDisksAreRefusedWithExit65AndTheDisk) {
  const std::string plain = WriteModel("plain.safetensors", {});
  const std::string wkt = Write("annulus.wkt", kAnnulus), two = Write("two.wkt", kTwoHoles);
  const std::string nohole =
      Write("nohole.json", R"({"disks": [{"center": [1.5, 0], "radius": 0.5, "hole_world": [-2, 0]}]})");
  CliRun r = Diffeocert(Common(plain, wkt) + " --sphere-world " + nohole);
  EXPECT_EQ(r.code, 65);
  // One line of error (after the note that says where the disks came from).
  EXPECT_EQ(r.err.find("diffeocert: "), r.err.rfind("diffeocert: ")) << r.err;
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_NE(r.err.find(nohole + ": sphere_world.disks[0]: hole_world (-2, 0) lies in no hole"), std::string::npos)
      << r.err;
  const std::string overlap = Write(
      "overlap.json",
      R"({"disks": [{"center": [1, 0], "radius": 1.005, "hole_world": [1.5, 0]}, {"center": [-1, 0], "radius": 1.005, "hole_world": [-1.5, 0]}]})");
  r = Diffeocert("certify --model " + plain + " --safe-set " + two +
                 " --center-point=0,2 --radius 3 --no-search --sphere-world " + overlap);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("sphere_world: disk 0 and disk 1 overlap"), std::string::npos) << r.err;
  const std::string bad = Write("bad.json", R"({"disks": [{"center": [1, 0], "radius": -1, "hole_world": [1.5, 0]}]})");
  r = Diffeocert(Common(plain, wkt) + " --sphere-world " + bad);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(bad + ": sphere_world.disks[0].radius: expected a finite number > 0"), std::string::npos)
      << r.err;
  r = Diffeocert(Common(plain, wkt) + " --sphere-world " + TempDir() + "/missing.json");
  EXPECT_EQ(r.code, 66) << r.err;
  const std::string prop =
      Write("p.yaml", "sphere_world: {disks: [{center: [1.5, 0], radius: 0.5, hole_world: [3, 3]}]}\n");
  r = Diffeocert(Common(plain, wkt) + " --property " + prop);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(prop + ":1 (sphere_world): sphere_world.disks[0]: hole_world (3, 3) lies in no hole"),
            std::string::npos)
      << r.err;
  const std::string meta_bad = WriteModel("metabad.safetensors", {{"sphere_world", R"({"disks": 3})"}});
  r = Diffeocert(Common(meta_bad, wkt));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("__metadata__: sphere_world: expected an object with an array \"disks\""), std::string::npos)
      << r.err;
  r = Diffeocert(Common(plain, wkt) + " --sphere-world auto --shard 1/2 --json " + TempDir() + "/part.json");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--shard does not split a sphere-world certificate"), std::string::npos) << r.err;
}

// issue 27: info shows what the model stores, the disks of a sphere world included.
TEST(SphereWorldCli, InfoShowsTheModelsDisks) {
  const CliRun r = Diffeocert("info --model " + SourceDir() + "/models/room-sphere-world.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sphere world 3 disk(s), certify's default --sphere-world: hole at ("), std::string::npos)
      << r.out;
  const CliRun plain = Diffeocert("info --model " + SourceDir() + "/models/corridor.safetensors");
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_NE(plain.out.find("sphere world not stored (the single ball"), std::string::npos) << plain.out;
}

}  // namespace
}  // namespace diffeocert::testing
