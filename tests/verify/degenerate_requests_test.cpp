// Requests that used to end in exit 70 get a verdict from Certify, and the
// explanation of an inconclusive one tells its three numbers apart.
#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/directed_decimal.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

CertifyRequest Corridor(const DiffeoMap& map, const SafeSet& set) {
  CertifyRequest q;
  q.map = &map;
  q.safe_set = &set;
  q.normalization = CorridorScenario::ModelNormalization();
  q.center_point_world = CorridorScenario::TrainingGoal();
  q.clearance.run_search = false;
  q.measure_coverage = false;
  return q;
}

// The lower bound is 0 with the centre on the boundary; the local bounds
// (which need r > 0) ran anyway, whatever measure_local_bounds said (now: the certified local constants).
TEST(DegenerateRequestsTest, CentreOnTheBoundaryIsInconclusive) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = Corridor(*net, corridor);
  q.center_point_world = Eigen::Vector2d(-8, -8);
  q.certify_local_constants = true;
  const Certificate c = Certify(q);
  EXPECT_EQ(c.verdict, Verdict::kInconclusive);
  EXPECT_EQ(c.radius, 0.0);
  EXPECT_FALSE(c.local_constants.has_value());
}

// g^{-1}((1e300, 0)) overflows: the centre check decides nothing, no exception.
TEST(DegenerateRequestsTest, CentreBeyondTheRangeOfTheMapIsInconclusive) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = Corridor(*net, corridor);
  q.center_point_world.reset();
  q.center = Eigen::Vector2d(1e300, 0);
  q.certify_local_constants = false;
  const Certificate c = Certify(q);
  EXPECT_EQ(c.center_status, Verdict::kInconclusive);
  EXPECT_EQ(c.verdict, Verdict::kInconclusive);
  EXPECT_NE(c.center_check.detail.find("not a finite number"), std::string::npos) << c.center_check.detail;
}

TEST(DegenerateRequestsTest, InconclusiveExplanationHasEnoughDigits) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = Corridor(*net, corridor);
  q.certify_local_constants = false;
  const Certificate max = Certify(q);
  q.radius = 0.5 * (max.clearance.lower_bound + max.clearance.upper_bound);
  ASSERT_GT(*q.radius, max.clearance.lower_bound);
  const Certificate c = Certify(q);
  ASSERT_EQ(c.verdict, Verdict::kInconclusive);
  // Every digit, the bounds on their safe sides (src/directed_decimal.h).
  std::ostringstream expected;
  expected << "r = " << FormatRoundedExact(*q.radius, Rounding::kNearest) << " lies between the bounds ["
           << FormatRoundedExact(max.clearance.lower_bound, Rounding::kDown) << ", "
           << FormatRoundedExact(max.clearance.upper_bound, Rounding::kUp) << "]";
  EXPECT_NE(c.explanation.find(expected.str()), std::string::npos) << c.explanation;
}

}  // namespace
}  // namespace diffeocert::verify
