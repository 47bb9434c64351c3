// The soundness campaign with fixed seeds (the larger runs: bench/
// diffeocert_campaign). Zero false certificates, bounds that bracket the
// independent r*, every witness re-evaluates inside the ball.
#include "tests/support/soundness_campaign.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "tests/support/test_models.h"
#include <diffeocert/src/bilipnet.h>

namespace diffeocert::campaign {
namespace {

using Vec2L = Eigen::Matrix<long double, 2, 1>;

// The first `n` cases of a fixed-seed run, n from DIFFEOCERT_CAMPAIGN_CASES
// when set (the sanitizer stage of CI runs a prefix of the same cases: under
// ASan they take about ten times as long), else `cases`.
int CasesOrEnv(int cases) {
  const char* env = std::getenv("DIFFEOCERT_CAMPAIGN_CASES");
  if (env == nullptr || *env == '\0') return cases;
  const int n = std::stoi(env);
  return n >= 1 && n < cases ? n : cases;
}

// The independent long-double g against the test vectors' expected outputs
// (an independent float64 implementation).
TEST(SoundnessCampaignTest, LongDoubleNetMatchesTheTestVectors) {
  for (const std::string& name : testing::TestVectorNames()) {
    const auto net = BiLipNet::Load(testing::TestVector(name + ".safetensors"));
    const LongDoubleNet g(net->params());
    const auto tv = testing::ReadJson(testing::TestVector(name + ".json"));
    for (size_t i = 0; i < tv["points"].size(); ++i) {
      const Vec2L x(tv["points"][i][0].get<double>(), tv["points"][i][1].get<double>());
      const Vec2L expected(tv["g"][i][0].get<double>(), tv["g"][i][1].get<double>());
      EXPECT_LE((g.Evaluate(x) - expected).norm(), 1e-9L * (1 + expected.norm())) << name << " point " << i;
    }
  }
}

// The restriction's minimum lies below every sample and within a piece of
// the best one (here: the samples bracket it to the sampling resolution).
TEST(SoundnessCampaignTest, ExactRestrictionAgreesWithDenseSampling) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const LongDoubleNet g(net->params());
  const Vec2L a(0.1L, 0.2L), b(0.9L, 0.7L), c(-0.3L, 0.1L);
  int64_t pieces = 0;
  const long double exact = g.MinDistanceOnSegment(a, b, c, &pieces);
  EXPECT_GT(pieces, 5);
  long double sampled = 1e300L;
  for (int k = 0; k <= 20000; ++k) sampled = std::min(sampled, (g.Evaluate(a + (k / 20000.0L) * (b - a)) - c).norm());
  EXPECT_LE(exact, sampled);
  EXPECT_NEAR(static_cast<double>(exact), static_cast<double>(sampled), 1e-6);
}

TEST(SoundnessCampaignTest, GeneratorsArePortableAndValid) {
  Rng a(7), b(7);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Next(), b.Next());
  EXPECT_EQ(Rng(1).Next(), 0x910a2dec89025cc1ull);  // SplitMix64, the same with any standard library
  Rng rng(3);
  int holes = 0;
  for (int i = 0; i < 40; ++i) {
    const geometry::SafeSet s = RandomSafeSet(rng);
    EXPECT_GT(s.Area(), 0);
    for (const auto& p : s.polygons()) holes += !p.holes.empty();
    const Eigen::Vector2d x = RandomInteriorPoint(s, rng);
    EXPECT_EQ(s.Locate(x), geometry::Location::kInside);
  }
  EXPECT_GT(holes, 5);
}

void Report(const CampaignSummary& s, const CampaignOptions& o) {
  std::cout << SummaryMarkdown(s, o);
  for (const std::string& f : s.failures) ADD_FAILURE() << f;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.false_certificates, 0);
  EXPECT_EQ(s.bracket_failures, 0);
  EXPECT_EQ(s.bad_witnesses, 0);
  EXPECT_EQ(s.evaluator_failures, 0);
  EXPECT_EQ(s.missed_decisions, 0);
  // Not vacuous: most cases are decided 1e-6 away from r*, none is certified at r*.
  EXPECT_GT(s.decisive_cases, s.cases * 3 / 4);
  EXPECT_EQ(s.verdicts.at("r*").count("certified"), 0u);
}

// Small and medium models: the mix of variants, dtypes and polygons.
TEST(SoundnessCampaignTest, FixedSeedsSmallModels) {
  CampaignOptions o;
  o.seed = 20240901;
  o.cases = CasesOrEnv(48);
  o.max_depth = 4;
  o.max_width = 16;
  o.search_every = 6;
  Report(RunCampaign(o, &std::cout), o);
}

// Up to the sizes: depth 8, widths up to 64.
TEST(SoundnessCampaignTest, FixedSeedsLargeModels) {
  CampaignOptions o;
  o.seed = 977;
  o.cases = CasesOrEnv(16);
  o.max_depth = 8;
  o.max_width = 64;
  o.search_every = 0;
  o.samples_per_edge = 64;
  Report(RunCampaign(o, &std::cout), o);
}

}  // namespace
}  // namespace diffeocert::campaign
