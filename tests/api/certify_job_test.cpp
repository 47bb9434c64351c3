// `certify` as one call on the shipped corridor model: the property file's
// hash, the normalisation and centre from the model's metadata, the gates, and
// the figures' data checked against the proof it illustrates (every planner
// path between points of a certified X' stays in the safe set; no boundary
// sample maps closer than the proved lower bound; leak cells are really in
// g^{-1}(B) and outside the safe set).
#include <diffeocert/api/certify_job.h>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert::api {
namespace {

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
const std::string kModel = kSource + "/models/corridor-high-coverage.safetensors";
const std::string kProperty = kSource + "/examples/corridor.property.yaml";

CertifyJob CorridorJob() {
  CertifyJob job;
  job.model = kModel;
  const PropertyFile f = ReadPropertyFile(kProperty);
  job.property = f.spec;
  job.property_path = f.path;
  job.property_sha256 = f.sha256;
  job.run_search = false;
  job.measure_local_bounds = false;
  return job;
}

// The certificate of the corridor example (computed once: the proof takes a moment).
const CertifyOutcome& Certified() {
  static const CertifyOutcome out = RunCertify(CorridorJob());
  return out;
}

Eigen::Vector2d Vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

TEST(CertifyJobTest, CorridorExampleIsCertifiedAndRecordsItsInputs) {
  const CertifyOutcome& out = Certified();
  const nlohmann::json& c = out.certificate;
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_EQ(c["verdict"], "certified");
  EXPECT_FALSE(c.contains("safety_verdict"));
  EXPECT_EQ(c["property_file"]["path"], kProperty);
  EXPECT_EQ(c["property_file"]["sha256"], Sha256Hex(ReadFileToString(kProperty)));
  EXPECT_EQ(c["property_name"], "corridor-safety");
  EXPECT_EQ(c["safe_set"]["source"], "scenario:corridor");
  EXPECT_EQ(c["world_unit"], "m");
  EXPECT_EQ(c["normalization"]["scale"], nlohmann::json({0.0625, 0.0625}));
  EXPECT_EQ(c["center_point"], nlohmann::json({0.0, 6.0}));
  // The README's numbers for the high-coverage model (the one shipped before).
  const double lo = c["properties"]["boundary_clearance"]["lower_bound"];
  EXPECT_NEAR(lo, 2.4415724125931697, 1e-9);
  EXPECT_NEAR(c["properties"]["coverage"]["value"].get<double>(), 0.9802, 5e-4);
  // The gate of the property file: coverage >= 0.94, measured.
  const nlohmann::json& gate = c["properties"]["gate_min_coverage"];
  EXPECT_EQ(gate["status"], "measured");
  EXPECT_EQ(gate["passed"], true);
  EXPECT_EQ(gate["limit"], 0.94);
  // Not run: listed as skipped.
  for (const char* name : {"lipschitz", "velocity", "stability", "barrier"}) {
    EXPECT_EQ(c["properties"][name]["status"], "skipped") << name;
    EXPECT_EQ(c["properties"][name]["detail"], "not requested") << name;
  }
  EXPECT_NE(out.summary.find("certified at radius 2.441572"), std::string::npos) << out.summary;
}

TEST(CertifyJobTest, TrajectoriesOfACertifiedBallStayInTheSafeSet) {
  const nlohmann::json& f = Certified().certificate["figures"];
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  ASSERT_EQ(f["trajectories"].size(), 12u);  // 6 starts x (training goal, unseen goal (3, -1))
  int unseen = 0;
  for (const auto& t : f["trajectories"]) {
    EXPECT_TRUE(t["goal_inside_ball"].get<bool>());
    EXPECT_EQ(t["samples_outside_safe_set"], 0);
    const auto& x = t["x_world"];
    ASSERT_GE(x.size(), 60u);
    for (const auto& p : x) EXPECT_TRUE(corridor.ContainsInterior(Vec(p))) << p;
    // The path ends at its goal (up to the figures' 7 digits and the inverse's residual).
    const Eigen::Vector2d goal = Vec(t["goal_world"]);
    EXPECT_LT((Vec(x.back()) - goal).norm(), 1e-4) << t["goal"];
    // Consecutive samples are close (refined where g distorts): no chord cuts an obstacle.
    double longest = 0;
    for (std::size_t k = 0; k + 1 < x.size(); ++k) longest = std::max(longest, (Vec(x[k + 1]) - Vec(x[k])).norm());
    EXPECT_LT(longest, 0.2) << t["goal"];
    unseen += t["goal"] == "unseen goal";
    if (t["goal"] == "unseen goal") {
      EXPECT_EQ(goal, Eigen::Vector2d(3, -1));
    }
  }
  EXPECT_EQ(unseen, 6);
  EXPECT_LT(f["trajectories_max_inverse_residual"].get<double>(), 1e-9);
}

TEST(CertifyJobTest, ClearanceProfileAgreesWithTheProof) {
  const nlohmann::json& c = Certified().certificate;
  const nlohmann::json& p = c["figures"]["clearance_profile"];
  const double lo = c["properties"]["boundary_clearance"]["lower_bound"];
  const double witness = c["properties"]["boundary_clearance"]["witness"]["value"];
  ASSERT_EQ(p["arc_length"].size(), p["distance"].size());
  EXPECT_GE(p["distance"].size(), 2048u);
  double min = INFINITY;
  for (const auto& d : p["distance"]) min = std::min(min, d.get<double>());
  // No sample maps closer than the proved bound (7-digit rounding aside); the witness attains it.
  EXPECT_GE(min, lo * (1 - 1e-6));
  EXPECT_NEAR(p["witness"]["distance"].get<double>(), witness, 1e-6 * witness);
  EXPECT_NEAR(min, witness, 1e-6 * witness);
  EXPECT_DOUBLE_EQ(p["perimeter"].get<double>(), geometry::SafeSet::Corridor().Perimeter());
  EXPECT_EQ(p["arc_length"].back().get<double>(), p["perimeter"].get<double>());
  // The boundary's image in z-space stays outside the ball (what figure 2 shows).
  const Eigen::Vector2d center = Vec(c["center"]);
  for (const auto& ring : c["figures"]["boundary_image_z"])
    for (const auto& z : ring) EXPECT_GE((Vec(z) - center).norm(), lo * (1 - 1e-6));
  EXPECT_FALSE(c["figures"].contains("leak"));
}

TEST(CertifyJobTest, ViolatedRadiusLeaksWhereTheMapSays) {
  CertifyJob job = CorridorJob();
  job.property.radius_max = false;
  job.property.radius = 3.0;
  job.measure_coverage = false;
  const CertifyOutcome out = RunCertify(job);
  const nlohmann::json& c = out.certificate;
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_EQ(c["verdict"], "violated");
  // The gate could not be measured on a violated run: skipped, and the verdict stays violated.
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "skipped");
  EXPECT_EQ(c["properties"]["coverage"]["status"], "skipped");
  const nlohmann::json& leak = c["figures"]["leak"];
  ASSERT_GT(leak["cells_total"].get<int>(), 0);
  ASSERT_EQ(leak["cells"].size(), static_cast<std::size_t>(leak["cells_total"].get<int>()));
  EXPECT_GT(leak["area_estimate"].get<double>(), 0);
  // Re-evaluate a sample of the leak cells independently: inside the ball, outside the corridor.
  const auto map = LoadMap(kModel);
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const Normalization n = geometry::CorridorScenario::ModelNormalization();
  const Eigen::Vector2d center = Vec(c["center"]);
  const double x0 = leak["x0"], y0 = leak["y0"], h = leak["dx"];
  int checked = 0;
  for (std::size_t k = 0; k < leak["cells"].size(); k += 7) {
    const auto& cell = leak["cells"][k];
    const Eigen::Vector2d x(x0 + (cell[0].get<int>() + 0.5) * h, y0 + (cell[1].get<int>() + 0.5) * h);
    // Outside (the figure data's 7 digits may move a centre on a wall by 1e-7).
    EXPECT_TRUE(!corridor.ContainsInterior(x) || corridor.DistanceToBoundary(x) < 1e-6) << x.transpose();
    EXPECT_LT((map->Evaluate(n.ToModel(Eigen::VectorXd(x))) - center).norm(), 3.0) << x.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 0);
  // The boundary stretches drawn as inside the ball are inside it; the witness is among them.
  int inside = 0;
  for (const auto& run : leak["boundary_inside_ball_world"])
    for (const auto& p : run) {
      EXPECT_LE((map->Evaluate(n.ToModel(Eigen::VectorXd(Vec(p)))) - center).norm(), 3.0 * (1 + 1e-6));
      ++inside;
    }
  EXPECT_GT(inside, 0);
  EXPECT_GT(leak["ball_preimage_world"].size(), 100u);
  // The deepest point of the leak: on the ball's boundary, outside the corridor by `depth`.
  const Eigen::Vector2d deep = Vec(leak["deepest_world"]);
  const double depth = leak["depth"];
  EXPECT_GT(depth, 0);
  EXPECT_FALSE(corridor.ContainsInterior(deep));
  EXPECT_NEAR(corridor.DistanceToBoundary(deep), depth, 1e-5);
  EXPECT_NEAR((map->Evaluate(n.ToModel(Eigen::VectorXd(deep))) - center).norm(), 3.0, 1e-4);
  EXPECT_GT(leak["ball_preimage_outside_world"].size(), 0u);
}

TEST(CertifyJobTest, NormalisationAndCentreFromTheModelsMetadata) {
  // The shipped model records its training config (normalisation, goal): a plain
  // WKT safe set without either gives the scenario's certificate.
  CertifyJob job;
  job.model = kModel;
  job.property.safe_set = SafeSetSource::Guess(geometry::SafeSet::Corridor().ToWkt());
  job.run_search = false;
  job.measure_coverage = false;
  job.measure_local_bounds = false;
  job.figures = false;
  const CertifyOutcome out = RunCertify(job);
  const nlohmann::json& c = out.certificate;
  EXPECT_EQ(c["normalization"]["source"], "model metadata");
  EXPECT_EQ(c["center_point_source"], "model metadata goal_world");
  EXPECT_EQ(c["center_point"], nlohmann::json({0.0, 6.0}));
  EXPECT_EQ(c["safe_set"]["source"], "inline WKT");
  EXPECT_EQ(c["properties"]["boundary_clearance"]["lower_bound"],
            Certified().certificate["properties"]["boundary_clearance"]["lower_bound"]);
  EXPECT_FALSE(c.contains("figures") && c["figures"].contains("trajectories"));
  EXPECT_EQ(c["properties"]["coverage"]["detail"], "not requested");
}

TEST(CertifyJobTest, ATestVectorWithoutMetadataNeedsACentre) {
  CertifyJob job;
  job.model = diffeocert::testing::TestVector("tv_small.safetensors");
  job.property.safe_set = SafeSetSource::Guess(kSource + "/examples/room_with_pillar.geojson");
  try {
    RunCertify(job);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kUsage);
    EXPECT_NE(std::string(e.what()).find("needs a centre"), std::string::npos);
  }
}

TEST(CertifyJobTest, FailingGateTurnsTheVerdictButKeepsTheSafetyVerdict) {
  CertifyJob job = CorridorJob();
  job.property.gates.min_coverage = 0.999;
  job.figures = false;
  const CertifyOutcome out = RunCertify(job);
  const nlohmann::json& c = out.certificate;
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_EQ(c["verdict"], "violated");
  EXPECT_EQ(c["safety_verdict"], "certified");
  EXPECT_EQ(c["properties"]["boundary_clearance"]["status"], "certified");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "violated");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["passed"], false);
  EXPECT_NE(
      c["explanation"].get<std::string>().find("; gate min_coverage (measured coverage 98.02% < required 99.90%)"),
      std::string::npos)
      << c["explanation"];
}

TEST(CertifyJobTest, GatesOnProvedConstantsJoinTheVerdict) {
  // The lead's certified local constants on the shipped model: a generous speed
  // limit passes, a tiny one is refuted by the attained speed.
  CertifyJob job = CorridorJob();
  job.measure_local_bounds = true;
  job.measure_coverage = false;
  job.figures = false;
  job.property.gates = Gates{};
  job.property.gates.max_velocity = 1e12;
  CertifyOutcome out = RunCertify(job);
  const nlohmann::json& c = out.certificate;
  ASSERT_EQ(c["properties"]["velocity"]["status"], "certified") << c["properties"]["velocity"].dump();
  EXPECT_EQ(c["properties"]["gate_max_velocity"]["status"], "certified");
  EXPECT_EQ(c["properties"]["gate_max_velocity"]["passed"], true);
  EXPECT_EQ(out.exit_code, 0);
  const double attained = c["properties"]["velocity"]["attained"]["value_world"];
  job.property.gates.max_velocity = attained / 2;
  out = RunCertify(job);
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_EQ(out.certificate["verdict"], "violated");
  EXPECT_EQ(out.certificate["safety_verdict"], "certified");
  EXPECT_EQ(out.certificate["properties"]["gate_max_velocity"]["passed"], false);
  // Without the local constants those gates are a usage error, not a silent pass.
  job.measure_local_bounds = false;
  EXPECT_THROW(RunCertify(job), Error);
}

// ApplyGates (the measured min_coverage gate) on hand-written certificates.
nlohmann::json WithCoverage(double value, const std::string& verdict = "certified") {
  nlohmann::json c = {{"verdict", verdict}, {"explanation", "proved"}, {"properties", nlohmann::json::object()}};
  c["properties"]["coverage"] = {{"status", "measured"}, {"value", value}};
  return c;
}

TEST(ApplyGatesTest, MinCoverageIsDecidedByProvedBoundsWhenTheyDecide) {
  auto with_proof = [](const std::string& verdict = "certified") {
    nlohmann::json c = WithCoverage(0.9500, verdict);
    c["properties"]["coverage"]["status"] = "certified";
    c["properties"]["coverage"]["proved"] = {{"lower", 0.9499}, {"upper", 0.9501}};
    return c;
  };
  Gates g;
  g.min_coverage = 0.9;
  nlohmann::json c = with_proof();
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "certified");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "certified");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["passed"], true);
  // The double 0.9499 is 0.949899999...: as a lower bound it reads 94.98%, not 94.99% (issue 28).
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["detail"], "proved coverage >= 94.98% >= required 90.00%");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["proved_lower"], 0.9499);

  g.min_coverage = 0.96;  // the proof refutes it, whatever the measurement says
  c = with_proof();
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "violated");
  EXPECT_EQ(c["safety_verdict"], "certified");
  EXPECT_EQ(c["explanation"], "proved; gate min_coverage (proved coverage <= 95.01% < required 96.00%)");

  g.min_coverage = 0.95;  // inside the bracket: the polygon's 0.9500 does not decide it
  c = with_proof();
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "inconclusive");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "inconclusive");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["detail"],
            "coverage is proved only within [0.949899999999, 0.9501], which contains the required 0.95");
}

TEST(CertifyJobTest, CoverageGateOnTheProvedBracketOfTheCorridorModel) {
  // With the local constants, the coverage is proved: a limit just above the
  // proved upper bound fails, one at the proved lower bound passes.
  CertifyJob job = CorridorJob();
  job.measure_local_bounds = true;
  job.property.gates = Gates{};
  CertifyOutcome out = RunCertify(job);  // with figures: the polygon too
  const nlohmann::json cov = out.certificate["properties"]["coverage"];
  ASSERT_EQ(cov["status"], "certified") << cov.dump();
  const double lo = cov["proved"]["lower"], hi = cov["proved"]["upper"], v = cov["polygon_value"];
  EXPECT_LT(hi - lo, 1e-8);
  EXPECT_NEAR(v, lo, 1e-5);  // the polygon (chords of 1e-3 sqrt(area)) is close
  EXPECT_EQ(cov["value"].get<double>(), 0.5 * (lo + hi));
  EXPECT_TRUE(out.certificate["figures"].contains("x_prime_boundary_world"));
  // Without figures the proof alone: the same bracket, no polygon.
  job.figures = false;
  out = RunCertify(job);
  const nlohmann::json bare = out.certificate["properties"]["coverage"];
  EXPECT_EQ(bare["proved"], cov["proved"]);
  EXPECT_EQ(bare["value"], cov["value"]);
  EXPECT_FALSE(bare.contains("polygon_value"));
  EXPECT_FALSE(bare.contains("polygon_points"));
  EXPECT_FALSE(out.certificate.contains("figures") && out.certificate["figures"].contains("x_prime_boundary_world"));
  EXPECT_NEAR(lo, 0.98020582, 1e-6);  // docs/training.md's figure
  job.property.gates.min_coverage = std::nextafter(hi, 1.0);
  out = RunCertify(job);
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_EQ(out.certificate["properties"]["gate_min_coverage"]["status"], "violated");
  job.property.gates.min_coverage = lo;
  out = RunCertify(job);
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_EQ(out.certificate["properties"]["gate_min_coverage"]["status"], "certified");
}

// The halves a split run uses: the job survives its JSON (every field), and
// PrepareCertify + verify::Certify + FinishCertify is RunCertify, byte for byte
// (--reproducible), notes included.
TEST(CertifyJobTest, JobJsonRoundTripsAndPrepareFinishIsRunCertify) {
  CertifyJob job = CorridorJob();
  job.reproducible = true;
  job.figures = true;
  job.full_search = false;
  job.compare_gradient_flows = false;
  job.property.goal_speed_bound = 0.25;
  job.property.tolerance = 1e-5;
  job.property.goals = {Eigen::Vector2d(3, -1), Eigen::Vector2d(-2, 4)};
  job.property.gates.max_kappa = 1e6;
  job.property.input_offset = std::vector<double>{0.5, 0.5};
  const nlohmann::json j = CertifyJobToJson(job);
  const CertifyJob back = CertifyJobFromJson(j, "part.json");
  EXPECT_EQ(CertifyJobToJson(back), j);
  EXPECT_EQ(back.property.goals.size(), 2u);
  EXPECT_EQ(*back.property.gates.max_kappa, 1e6);
  EXPECT_TRUE(back.reproducible);
  EXPECT_EQ(back.property.safe_set->kind, SafeSetSource::Kind::kScenario);

  // A malformed job names where.
  nlohmann::json bad = j;
  bad["property"]["safe_set"]["kind"] = "shapefile";
  try {
    CertifyJobFromJson(bad, "part.json");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("part.json: job.property: unknown safe_set kind"), std::string::npos)
        << e.what();
  }
  bad = j;
  bad.erase("figures");
  EXPECT_THROW(CertifyJobFromJson(bad, "part.json"), Error);

  std::vector<std::string> notes_run, notes_halves;
  job.measure_local_bounds = true;  // the max_kappa gate needs them
  job.on_note = [&](const std::string& n) { notes_run.push_back(n); };
  const LoadedMap loaded = LoadMapWithProvenance(kModel);
  const CertifyOutcome run = RunCertify(job, *loaded.map, loaded.sha256);
  CertifyJob halves = CertifyJobFromJson(CertifyJobToJson(job), "part.json");
  halves.on_note = [&](const std::string& n) { notes_halves.push_back(n); };
  const auto prepared = PrepareCertify(halves, *loaded.map, loaded.sha256);
  const CertifyOutcome finished = FinishCertify(halves, *prepared, *loaded.map, verify::Certify(prepared->request));
  EXPECT_EQ(finished.certificate.dump(1), run.certificate.dump(1));
  EXPECT_EQ(finished.exit_code, run.exit_code);
  EXPECT_EQ(finished.summary, run.summary);
  EXPECT_EQ(notes_halves, notes_run);
  EXPECT_TRUE(run.certificate["properties"].contains("moving_goal"));
  EXPECT_TRUE(run.certificate["properties"].contains("gate_max_kappa"));
}

TEST(ApplyGatesTest, MinCoverageIsMeasuredAndFoldedIntoTheVerdict) {
  Gates g;
  g.min_coverage = 0.9;
  nlohmann::json c = WithCoverage(0.95);
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "certified");
  EXPECT_FALSE(c.contains("safety_verdict"));
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "measured");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["passed"], true);
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["detail"], "measured coverage 95.00% >= required 90.00%");

  c = WithCoverage(0.85);
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "violated");
  EXPECT_EQ(c["safety_verdict"], "certified");
  EXPECT_EQ(c["explanation"], "proved; gate min_coverage (measured coverage 85.00% < required 90.00%)");

  // An earlier gate already made it inconclusive: the safety verdict it recorded stays.
  c = WithCoverage(0.85, "inconclusive");
  c["safety_verdict"] = "certified";
  ApplyGates(g, &c);
  EXPECT_EQ(c["verdict"], "violated");
  EXPECT_EQ(c["safety_verdict"], "certified");

  c = WithCoverage(0.95);
  c["properties"]["coverage"] = {{"status", "skipped"}};
  ApplyGates(g, &c);  // certified but unmeasured: the gate cannot pass
  EXPECT_EQ(c["verdict"], "inconclusive");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "inconclusive");

  c = WithCoverage(0.95, "violated");
  c["properties"].erase("coverage");
  ApplyGates(g, &c);  // the proof failed: the gate is not measured, the verdict stays
  EXPECT_EQ(c["verdict"], "violated");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["status"], "skipped");

  c = WithCoverage(0.5);
  ApplyGates(Gates{}, &c);  // no gates: nothing added
  EXPECT_EQ(c, WithCoverage(0.5));
}

}  // namespace
}  // namespace diffeocert::api
