// The soundness campaign's CLI side (issue 28, docs/trust-model.md): random
// small BiLipNets on random safe sets (tests/support/soundness_campaign.h),
// certified in 2 shards, then merged from tampered and stale parts, and
// planned from tampered certificates. No claim of the tool may be false: a
// merge either refuses (65) or the radius it certifies lies below the
// independent r* (long double); a plan either refuses or every sample of the
// trajectory lies inside the safe set. Never 70, never a crash. A few cases:
// its CI cost stays small.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "tests/cli/cli_run.h"
#include "tests/support/soundness_campaign.h"
#include "tests/support/tamper_campaign.h"
#include <diffeocert/geometry/safe_set.h>

namespace diffeocert {
namespace {

using nlohmann::json;

void Scale(json* j, double factor) {
  if (j->is_number_float())
    *j = j->get<double>() * factor;
  else if (j->is_array() || j->is_object())
    for (auto& v : *j) Scale(&v, factor);
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(TrustCampaign, TamperedAndStalePartsAndCertificatesGiveNoFalseClaim) {
  const std::string dir = testing::TempDir() + "/trust_campaign";
  std::filesystem::create_directories(dir);
  const campaign::SavedCase stale = campaign::SaveCase(99, dir, "stale");
  int merges = 0, refused = 0, certified = 0, plans = 0, plans_refused = 0;
  for (uint64_t seed : {21, 22, 23}) {
    const std::string name = "case" + std::to_string(seed);
    const campaign::SavedCase c = campaign::SaveCase(seed, dir, name);
    const std::string args = "certify " + c.CertifyArgs() + " --no-coverage --no-figures --reproducible";
    const std::string base = dir + "/" + name;
    std::vector<std::string> parts;
    for (int k = 1; k <= 2; ++k) {
      parts.push_back(base + "-part-" + std::to_string(k) + ".json");
      const testing::CliRun r =
          testing::Diffeocert(args + " --shard " + std::to_string(k) + "/2 --json " + parts.back());
      ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    }
    const std::string stale_part = base + "-stale-2.json";
    ASSERT_EQ(testing::Diffeocert("certify " + stale.CertifyArgs() +
                                  " --no-coverage --no-figures --reproducible "
                                  "--shard 2/2 --json " +
                                  stale_part)
                  .code,
              0);
    // Each tampering: which parts, edited how.
    struct Tamper {
      std::string label;
      std::vector<int> shards;
      std::function<void(int, json*)> edit;
    };
    const std::vector<Tamper> tampers = {
        {"honest", {1, 2}, [](int, json*) {}},
        {"moved-center", {1, 2}, [](int, json* j) { (*j)["center"][0] = (*j)["center"][0].get<double>() + 0.05; }},
        {"scaled-bounds",
         {1, 2},
         [](int, json* j) {
           for (const char* k : {"pass1", "unrefined_lower", "others_lower", "refined"})
             Scale(&(*j)["clearance"]["sweep"][k], 1.05);
           for (const char* k : {"pass1_witness", "final_witness"}) Scale(&(*j)["clearance"][k]["value"], 1.05);
         }},
        {"relabelled",
         {2},
         [](int, json* j) {
           (*j)["shard"] = {{"index", 1}, {"count", 1}};
         }},
        {"tiles",
         {1, 2},
         [](int, json* j) {
           if (!j->contains("local_constants")) return;
           for (auto& t : (*j)["local_constants"]["tiles"]) {
             Scale(&t["bounds"][0], 2.0);
             for (auto& rec : t["min_sigma_min"]) Scale(&rec["sigma"][2], 2.0);
           }
         }},
        {"stale", {1, 0}, [](int, json*) {}},  // 0: the stale case's shard 2
    };
    for (const Tamper& t : tampers) {
      std::string files;
      for (int k : t.shards) {
        if (k == 0) {
          files += " " + stale_part;
          continue;
        }
        json j = testing::ReadJson(parts[k - 1]);
        t.edit(k, &j);
        const std::string path = base + "-" + t.label + "-" + std::to_string(k) + ".json";
        WriteText(path, j.dump());
        files += " " + path;
      }
      const std::string out = base + "-" + t.label + "-merged.json";
      std::filesystem::remove(out);
      const testing::CliRun m = testing::Diffeocert("merge" + files + " --json " + out);
      ++merges;
      SCOPED_TRACE(name + " " + t.label + ": " + m.err);
      ASSERT_TRUE(m.code == 0 || m.code == 1 || m.code == 2 || m.code == 65) << m.code;
      if (t.label == "honest") {
        EXPECT_NE(m.code, 65);
      }
      if (m.code == 65) {
        ++refused;
        EXPECT_FALSE(std::filesystem::exists(out));
        continue;
      }
      const json cert = testing::ReadJson(out);
      if (cert["verdict"] != "certified") continue;
      ++certified;
      // A certified radius is below the independent r* (the open ball in max mode).
      EXPECT_LE(static_cast<long double>(cert["radius"].get<double>()), c.r_star * (1 + 1e-12L));
    }
    // Plans from tampered certificates of the whole run.
    const std::string whole = base + "-whole.json";
    const testing::CliRun w = testing::Diffeocert(args + " --json " + whole);
    ASSERT_LE(w.code, 2) << w.err;
    const json cert = testing::ReadJson(whole);
    if (cert["verdict"] != "certified") continue;
    const geometry::SafeSet set = geometry::SafeSet::ReadFile(c.safe_set);
    campaign::Rng rng(seed);
    const Eigen::Vector2d goal = c.center_point;
    for (int attempt = 0; attempt < 3; ++attempt) {
      const Eigen::Vector2d start = campaign::RandomInteriorPoint(set, rng);
      for (const auto& [label, edit] : std::vector<std::pair<std::string, std::function<void(json&)>>>{
               {"radius", [](json& j) { j["radius"] = j["radius"].get<double>() * 3; }},
               {"center", [](json& j) {
                  j["center"][0] = j["center"][0].get<double>() + 0.5 * j["radius"].get<double>();
                  j["center_point"] = nullptr;
                }}}) {
        json j = cert;
        edit(j);
        const std::string path = base + "-plan-" + label + ".json", out = base + "-plan-" + label + "-out.json";
        WriteText(path, j.dump());
        std::filesystem::remove(out);
        std::ostringstream points;
        points.precision(17);
        points << " --start=" << start.x() << "," << start.y() << " --goal=" << goal.x() << "," << goal.y();
        const testing::CliRun p = testing::Diffeocert("plan --certificate " + path + points.str() + " --json " + out);
        ++plans;
        SCOPED_TRACE(name + " plan " + label + ": " + p.err);
        ASSERT_TRUE(p.code == 0 || p.code == 1 || p.code == 2 || p.code == 65) << p.code;
        if (p.code == 65) ++plans_refused;
        if (p.code != 0) continue;
        const json plan = testing::ReadJson(out);
        for (const auto& x : plan["x_world"])
          EXPECT_EQ(set.Locate(Eigen::Vector2d(x[0].get<double>(), x[1].get<double>())), geometry::Location::kInside)
              << x.dump();
      }
    }
  }
  // Not vacuous: every tampered merge and plan ran; the tampered ones were refused.
  EXPECT_EQ(merges, 18);
  EXPECT_GE(refused, 12);
  EXPECT_GE(certified, 1);
  EXPECT_GE(plans, 6);
  EXPECT_EQ(plans_refused, plans);
}

// The campaign bench/diffeocert_campaign --tamper runs at size, at its
// smallest: a case whose boundary is longer than 256 edges (the merge takes
// the sweep from the parts there: 7 merges, no tiles in the parts) and one of
// a few dozen (9 merges, the tiles' tampering among them), and up to 12
// plans from tampered certificates. Every
// tampered merge is refused here; none of the tool's claims is false.
TEST(TrustCampaign, TheTamperCampaignFindsNoFalseClaimOnALongBoundary) {
  campaign::TamperCampaignOptions o;
  o.seed = 31;
  o.cases = 2;
  o.long_boundary_every = 2;
  o.diffeocert = DIFFEOCERT_BINARY;
  o.dir = testing::TempDir() + "/tamper_campaign";
  std::ostringstream log;
  const campaign::TamperCampaignSummary s = campaign::RunTamperCampaign(o, &log);
  SCOPED_TRACE(log.str());
  EXPECT_TRUE(s.ok()) << campaign::TamperSummaryText(s, o);
  EXPECT_EQ(s.long_boundaries, 1);
  EXPECT_EQ(s.merges, 7 + 9);
  EXPECT_EQ(s.tampered_refused, s.tampered_merges) << campaign::TamperSummaryText(s, o);
  EXPECT_GE(s.merges_certified, 1);
}

}  // namespace
}  // namespace diffeocert
