// The CLI as CI uses it: exit codes, one-line errors, outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "diffeocert/runtime_libraries.h"
#include "tests/cli/cli_run.h"
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

using testing::CliRun;
using testing::Diffeocert;
using testing::Lines;
using testing::Write;

const std::string kSmall = testing::TestVector("tv_small.safetensors");

TEST(CliTest, MissingModelFileIs66) {
  const CliRun r = Diffeocert("info --model /nonexistent/m.safetensors");
  EXPECT_EQ(r.code, 66);
  EXPECT_NE(r.err.find("/nonexistent/m.safetensors"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(CliTest, TruncatedModelIs65AndNamesTheFile) {
  const std::string bytes = ReadFileToString(kSmall);
  const std::string path = Write("truncated.safetensors", bytes.substr(0, bytes.size() / 2));
  const CliRun r = Diffeocert("info --model " + path);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("truncated.safetensors"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(CliTest, GarbageHeaderIs65) {
  std::string bytes = ReadFileToString(kSmall);
  bytes[8] = '@';
  const CliRun r = Diffeocert("info --model " + Write("garbage.safetensors", bytes));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("not valid JSON"), std::string::npos) << r.err;
}

TEST(CliTest, NanWeightIs65AndNamesTheTensor) {
  TensorFile f = ReadSafetensors(kSmall);
  f.tensors["params.BiLipBlock.uni_1.W"].values[2] = INFINITY;
  const CliRun r =
      Diffeocert("certify --scenario corridor --model " + Write("nan.safetensors", SerializeSafetensors(f, "F64")));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("params.BiLipBlock.uni_1.W"), std::string::npos) << r.err;
}

TEST(CliTest, SelfIntersectingPolygonIs65AndNamesTheRing) {
  const std::string poly = Write("bowtie.wkt", "POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))");
  const CliRun r = Diffeocert("certify --model " + kSmall + " --safe-set " + poly + " --center-point 0.5,0.1");
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("bowtie.wkt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("self-intersecting"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(CliTest, BadUsageIs64) {
  EXPECT_EQ(Diffeocert("certify --model " + kSmall).code, 64);  // no safe set
  EXPECT_EQ(Diffeocert("certify --scenario corridor --model " + kSmall + " --radius abc").code, 64);
  EXPECT_EQ(Diffeocert("frobnicate").code, 64);
  EXPECT_EQ(Diffeocert("--help").code, 0);
}

TEST(CliTest, CertifyExitCodesFollowTheVerdict) {
  const std::string m = testing::TestVector("tv_uneven.safetensors");
  const std::string json = testing::TempDir() + "/cert.json";
  const CliRun ok = Diffeocert("certify --scenario corridor --no-search --model " + m + " --json " + json);
  EXPECT_EQ(ok.code, 0) << ok.err;
  const auto cert = testing::ReadJson(json);
  EXPECT_EQ(cert["schema"], "diffeocert.certificate/1");
  EXPECT_EQ(cert["verdict"], "certified");
  const double lo = cert["properties"]["boundary_clearance"]["lower_bound"];
  const double hi = cert["properties"]["boundary_clearance"]["upper_bound"];
  EXPECT_EQ(Diffeocert("certify --scenario corridor --no-search --no-coverage --model " + m + " --radius " +
                       std::to_string(hi * 1.01))
                .code,
            1);
  EXPECT_EQ(Diffeocert("certify --scenario corridor --no-search --no-coverage --model " + m + " --radius " +
                       std::to_string(lo * 0.99))
                .code,
            0);
  // Falsification only: never 0.
  EXPECT_EQ(Diffeocert("certify --scenario corridor --method search --no-coverage --model " + m + " --radius 0.1").code,
            2);
}

// CI runs the tool as root inside checkouts it does not control. A RUNPATH
// with an empty element (CMake wrote one: HDF5's private -L directory plus
// the placeholder for install-time rewriting) makes the loader search the
// working directory first, so a file there named like a dependency was
// loaded. Plant garbage under every name the binary loads, at start and on
// first use (Ipopt for the search), and run from there.
TEST(CliTest, IgnoresLibrariesInTheWorkingDirectory) {
  const std::string dir = testing::TempDir() + "/planted";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  for (const char* name : {"libtbb.so.12", "libnlopt.so.0", "libyaml-cpp.so.0.7", "libgmp.so.10", "libpng16.so.16",
                           "libcrypto.so.3", "libz.so.1", "libstdc++.so.6", "libm.so.6", "libgcc_s.so.1", "libc.so.6",
                           "libtbbmalloc.so.2", DIFFEOCERT_IPOPT_SONAME, DIFFEOCERT_MATIO_SONAME}) {
    std::ofstream(dir + "/" + name) << "not a shared object\n";
  }
  const CliRun version = Diffeocert("--version", "cd " + dir + " &&");
  EXPECT_EQ(version.code, 0) << version.err;
  const CliRun search =
      Diffeocert("certify --scenario corridor --method search --no-coverage --model " + kSmall + " --radius 0.1",
                 "cd " + dir + " &&");
  EXPECT_EQ(search.code, 2) << search.err;
}

TEST(CliTest, LocalConstantsByDefaultSkippedOnRequestAndGatedOnRequest) {
  const std::string m = testing::TestVector("tv_small.safetensors");
  const std::string dir = testing::TempDir();
  ASSERT_EQ(
      Diffeocert("certify --scenario corridor --no-search --no-coverage --model " + m + " --json " + dir + "/with.json")
          .code,
      0);
  const auto with = testing::ReadJson(dir + "/with.json");
  for (const char* key : {"lipschitz", "velocity", "stability", "barrier"}) {
    ASSERT_TRUE(with["properties"].contains(key)) << key;
    EXPECT_EQ(with["properties"][key]["status"], "certified") << key;
  }
  const auto& lip = with["properties"]["lipschitz"];
  EXPECT_LE(lip["sigma_min"]["lower_bound"].get<double>(), lip["sigma_min"]["upper_bound"].get<double>());
  EXPECT_GE(lip["sigma_min"]["lower_bound"].get<double>(), lip["structural_mu"].get<double>());
  EXPECT_GT(with["properties"]["velocity"]["upper_bound_world"].get<double>(), 0);
  EXPECT_TRUE(with["figures"].contains("sigma_min_raster"));
  ASSERT_EQ(Diffeocert("certify --scenario corridor --no-search --no-coverage --no-local-bounds --model " + m +
                       " --json " + dir + "/without.json")
                .code,
            0);
  const auto without = testing::ReadJson(dir + "/without.json");
  for (const char* key : {"lipschitz", "velocity", "stability", "barrier"})  // not run: listed as skipped
    EXPECT_EQ(without["properties"][key]["status"], "skipped") << key;
  EXPECT_FALSE(without.contains("figures") && without["figures"].contains("sigma_min_raster"));
  // A kappa gate below the attained ratio fails the gate (exit 1) and says why.
  const double kappa = with["properties"]["stability"]["kappa"]["lower_bound"];
  const CliRun gated = Diffeocert("certify --scenario corridor --no-search --no-coverage --model " + m +
                                  " --max-kappa " + std::to_string(kappa * 0.5) + " --json " + dir + "/gated.json");
  EXPECT_EQ(gated.code, 1) << gated.err;
  EXPECT_EQ(testing::ReadJson(dir + "/gated.json")["properties"]["gate_max_kappa"]["status"], "violated");
  EXPECT_EQ(Diffeocert("certify --scenario corridor --no-local-bounds --max-kappa 10 --model " + m).code, 64);
  EXPECT_EQ(Diffeocert("certify --scenario corridor --max-velocity -1 --model " + m).code, 64);
}

TEST(CliTest, ReportReRendersACertificateAndKeepsTheVerdictsExitCode) {
  const std::string dir = testing::TempDir();
  const std::string m = testing::TestVector("tv_uneven.safetensors");
  ASSERT_EQ(Diffeocert("certify --scenario corridor --no-search --no-coverage --model " + m + " --radius 0.6 --json " +
                       dir + "/v.json")
                .code,
            1);
  EXPECT_EQ(
      Diffeocert("report --certificate " + dir + "/v.json --html " + dir + "/v.html --junit " + dir + "/v.xml").code,
      1);
  const std::string xml = ReadFileToString(dir + "/v.xml");
  EXPECT_NE(xml.find("<failure"), std::string::npos);
  EXPECT_NE(ReadFileToString(dir + "/v.html").find("violated"), std::string::npos);
  // A certificate that is not one: one-line data error.
  const CliRun bad =
      Diffeocert("report --certificate " + Write("bad.json", "{\"schema\": 3}") + " --html " + dir + "/b.html");
  EXPECT_EQ(bad.code, 65) << bad.err;
  EXPECT_EQ(Lines(bad.err), 1);
}

TEST(CliTest, EvalAndInverseRoundTrip) {
  const std::string pts = Write("p.csv", "x,y\n0.25,0.5\n0.75,0.125\n");
  const std::string dir = testing::TempDir();
  ASSERT_EQ(Diffeocert("eval --model " + kSmall + " --points " + pts + " --json " + dir + "/g.json").code, 0);
  const auto g = testing::ReadJson(dir + "/g.json");
  ASSERT_EQ(g["g"].size(), 2u);
  ASSERT_EQ(g["jacobian"][0].size(), 2u);
  const std::string z = Write("z.json", nlohmann::json{{"points", g["g"]}}.dump());
  ASSERT_EQ(Diffeocert("inverse --model " + kSmall + " --points " + z + " --json " + dir + "/x.json").code, 0);
  const auto x = testing::ReadJson(dir + "/x.json");
  EXPECT_NEAR(x["x"][0][0].get<double>(), 0.25, 1e-12);
  EXPECT_NEAR(x["x"][1][1].get<double>(), 0.125, 1e-12);
  EXPECT_LE(x["residual"][0].get<double>(), 1e-12);
}

// The certificate's witnesses are world points: eval and inverse read them in
// the model's own normalisation (its metadata), as certify does, so that
// re-evaluating a witness gives the certified value.
TEST(CliTest, EvalAndInverseUseTheModelsNormalisationAndReproduceTheWitness) {
  const std::string model = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
  const std::string dir = testing::TempDir();
  const CliRun c = Diffeocert("certify --model " + model +
                              " --scenario corridor --no-coverage --no-local-bounds "
                              "--no-figures --no-gradient-flow --json " +
                              dir + "/c.json");
  ASSERT_EQ(c.code, 0) << c.err;
  const auto cert = testing::ReadJson(dir + "/c.json");
  const auto& w = cert["properties"]["boundary_clearance"]["witness"];
  std::ostringstream row;
  row.precision(17);
  row << w["x_world"][0].get<double>() << "," << w["x_world"][1].get<double>() << "\n";
  const std::string pts = Write("w.csv", row.str());
  ASSERT_EQ(Diffeocert("eval --model " + model + " --points " + pts + " --json " + dir + "/g.json").code, 0);
  const auto g = testing::ReadJson(dir + "/g.json");
  EXPECT_EQ(g["normalization"]["source"], "model metadata");
  EXPECT_NEAR(g["points_model"][0][0].get<double>(), w["x_model"][0].get<double>(), 1e-6);
  const double dz = std::hypot(g["g"][0][0].get<double>() - cert["center"][0].get<double>(),
                               g["g"][0][1].get<double>() - cert["center"][1].get<double>());
  EXPECT_NEAR(dz, w["value"].get<double>(), 1e-9 * w["value"].get<double>());
  // inverse gives the world point back.
  const std::string z = Write("wz.json", nlohmann::json{{"points", g["g"]}}.dump());
  ASSERT_EQ(Diffeocert("inverse --model " + model + " --points " + z + " --json " + dir + "/x.json").code, 0);
  const auto x = testing::ReadJson(dir + "/x.json");
  EXPECT_NEAR(x["x_world"][0][0].get<double>(), w["x_world"][0].get<double>(), 1e-6);
  EXPECT_NEAR(x["x_world"][0][1].get<double>(), w["x_world"][1].get<double>(), 1e-6);
  // Flags override the metadata and say so.
  ASSERT_EQ(Diffeocert("eval --model " + model + " --input-scale 1 --input-offset 0 --points " + pts + " --json " +
                       dir + "/g1.json")
                .code,
            0);
  EXPECT_EQ(testing::ReadJson(dir + "/g1.json")["normalization"]["source"], "flags");
}

// S9's gradient-flow search is a falsification of a flow the planner does not
// use: by default batched samples only; --full-search refines the witness.
TEST(CliTest, GradientFlowSearchSamplesByDefaultAndRefinesWithFullSearch) {
  const std::string model = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
  const std::string dir = testing::TempDir();
  const std::string base =
      "certify --model " + model + " --scenario corridor --no-coverage --no-local-bounds --no-figures";
  ASSERT_EQ(Diffeocert(base + " --json " + dir + "/d.json").code, 0);
  ASSERT_EQ(Diffeocert(base + " --full-search --json " + dir + "/f.json").code, 0);
  const auto d = testing::ReadJson(dir + "/d.json")["properties"]["gradient_flow"];
  const auto f = testing::ReadJson(dir + "/f.json")["properties"]["gradient_flow"];
  EXPECT_EQ(d["gradient"]["found_by"], "sampling");
  EXPECT_EQ(d["evaluations"].get<int64_t>(), 2 * 1024);
  EXPECT_EQ(d["gradient"]["status"], "violated");
  EXPECT_NE(d["method"].get<std::string>().find("with --full-search"), std::string::npos);
  EXPECT_NE(f["method"].get<std::string>().find("NLopt DIRECT-L, Ipopt"), std::string::npos);
  EXPECT_GT(f["evaluations"].get<int64_t>(), d["evaluations"].get<int64_t>());
  const double sampled = d["gradient"]["max_outward"].get<double>(),
               refined = f["gradient"]["max_outward"].get<double>();
  EXPECT_GE(refined, sampled);
  EXPECT_LE(refined, sampled * 1.01);  // the samples already find the worst basin
  EXPECT_NEAR(d["gradient"]["witness"]["outward"].get<double>(), sampled, 1e-9 * sampled);
}

TEST(CliTest, PlanStaysInsideAndFollowsAStraightLineInZ) {
  const std::string dir = testing::TempDir();
  ASSERT_EQ(Diffeocert("plan --model shear --start 0.2,0.1 --goal -0.3,0.4 --samples 50 --t-final 5 --json " + dir +
                       "/p.json")
                .code,
            0);
  const auto p = testing::ReadJson(dir + "/p.json");
  EXPECT_LE(p["max_pushforward_residual"].get<double>(), 1e-12);
  EXPECT_NEAR(p["x_world"][0][0].get<double>(), 0.2, 1e-12);
  // After t_final = 5 / lambda = 1 the path is within e^-5 of the goal in z (shear: x1 = z1).
  EXPECT_NEAR(p["x_world"][49][0].get<double>(), -0.3 + 0.5 * std::exp(-5.0), 1e-9);
}

}  // namespace
}  // namespace diffeocert
