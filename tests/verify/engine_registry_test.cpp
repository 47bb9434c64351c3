// The engines behind one seam (verify/clearance_engine.h,
// verify/constants_engine.h, the registry of verify/methods.h): the registry
// lists every engine once with unique names, the names the CLI and the
// certificates used before it; an engine refuses a map it cannot handle with
// a reason, which the certificate request reports as before; and each
// engine, run through the seam on a test vector, gives the numbers the code
// gave before the seam (pinned from commit 9e1ffbe).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/clearance_engine.h>
#include <diffeocert/verify/constants_engine.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

const char* const kExactOnShear =
    "--method exact needs a piecewise-affine (relu) map; 'shear' is smooth: use branch-and-bound";

// Equal up to a few ulps' worth of relative error (the engines are deterministic).
void ExpectSame(double got, double pinned, const char* what) {
  EXPECT_NEAR(got, pinned, 1e-12 * std::abs(pinned)) << what;
}

TEST(EngineRegistryTest, ListsEveryClearanceMethodOnceWithUniqueNames) {
  std::set<ClearanceMethod> methods;
  std::set<std::string> flags, reports;
  for (const ClearanceMethodEntry& e : ClearanceMethods()) {
    EXPECT_TRUE(methods.insert(e.method).second);
    EXPECT_TRUE(flags.insert(e.flag_name).second) << e.flag_name;
    EXPECT_TRUE(reports.insert(e.report_name).second) << e.report_name;
    EXPECT_TRUE(ClearanceMethodFromFlag(e.flag_name) == e.method) << e.flag_name;
    EXPECT_STREQ(MethodName(e.method), e.report_name);
    if (e.method == ClearanceMethod::kAuto) {
      EXPECT_TRUE(e.make == nullptr);  // a request, resolved by ChooseClearanceEngine
      continue;
    }
    ASSERT_TRUE(e.make != nullptr) << e.flag_name;
    EXPECT_EQ(e.make()->method(), e.method);
  }
  EXPECT_TRUE(methods == (std::set<ClearanceMethod>{ClearanceMethod::kAuto, ClearanceMethod::kExact,
                                                    ClearanceMethod::kBranchAndBound, ClearanceMethod::kSearch}));
  // The names the CLI, the property file and the certificates used before the registry.
  EXPECT_EQ(ClearanceMethodFlagNames(), (std::vector<std::string>{"auto", "exact", "branch-and-bound", "search"}));
  EXPECT_EQ(ClearanceMethodFlagHelp(), "auto | exact | branch-and-bound | search (falsification only)");
  EXPECT_STREQ(MethodName(ClearanceMethod::kExact), "exact-relu-sweep");
  EXPECT_STREQ(MethodName(ClearanceMethod::kBranchAndBound), "branch-and-bound");
  EXPECT_STREQ(MethodName(ClearanceMethod::kSearch), "search");
  EXPECT_STREQ(SourceName(WorstCaseSource::kExactSweep), "exact-relu-sweep");
  EXPECT_FALSE(ClearanceMethodFromFlag("exact-relu-sweep").has_value());
  // What each engine proves and splits.
  EXPECT_TRUE(MakeExactSweepClearanceEngine()->attributes().proves);
  EXPECT_TRUE(MakeExactSweepClearanceEngine()->attributes().splits_by_edge);
  EXPECT_TRUE(MakeBranchAndBoundClearanceEngine()->attributes().proves);
  EXPECT_FALSE(MakeBranchAndBoundClearanceEngine()->attributes().splits_by_edge);
  EXPECT_FALSE(MakeSearchClearanceEngine()->attributes().proves);
}

TEST(EngineRegistryTest, ListsEveryConstantsEngineOnceWithUniqueNames) {
  ShearMap g;
  const ShearMapEnclosure shear(g);
  std::set<LocalConstantsMethod> methods;
  std::set<std::string> reports;
  for (const ConstantsMethodEntry& e : ConstantsMethods()) {
    EXPECT_TRUE(methods.insert(e.method).second);
    EXPECT_TRUE(reports.insert(e.report_name).second) << e.report_name;
    EXPECT_STREQ(LocalConstantsMethodName(e.method), e.report_name);
    ASSERT_TRUE(e.make != nullptr);
    EXPECT_EQ(e.make(shear)->method(), e.method);
  }
  EXPECT_EQ(reports, (std::set<std::string>{"region-enumeration", "branch-and-bound"}));
  EXPECT_EQ(methods.size(), 2u);
}

TEST(EngineSupportTest, TheExactSweepRefusesTheShearMapAndTheRequestSaysWhy) {
  ShearMap g;
  const ShearMapEnclosure shear(g);
  const EngineSupport s = MakeExactSweepClearanceEngine()->Supports(shear);
  EXPECT_FALSE(s.supported);
  EXPECT_EQ(s.reason, kExactOnShear);
  EXPECT_TRUE(MakeBranchAndBoundClearanceEngine()->Supports(shear).supported);
  EXPECT_EQ(ChooseClearanceEngine(ClearanceMethod::kAuto, shear)->method(), ClearanceMethod::kBranchAndBound);
  const auto net = LoadMap(testing::TestVector("tv_small.safetensors"));
  const auto relu = MapEnclosure::For(*net);
  EXPECT_TRUE(MakeExactSweepClearanceEngine()->Supports(*relu).supported);
  EXPECT_EQ(ChooseClearanceEngine(ClearanceMethod::kAuto, *relu)->method(), ClearanceMethod::kExact);
  // The request reports the engine's reason, word for word, as a usage error (64).
  const SafeSet box = SafeSet::ParseWkt("POLYGON((-2 -6, 2 -6, 2 6, -2 6, -2 -6))", "box");
  CertifyRequest q;
  q.map = &g;
  q.safe_set = &box;
  q.normalization = Normalization::Identity(2);
  q.center = Eigen::Vector2d(0, 0);
  q.clearance.method = ClearanceMethod::kExact;
  const std::string message = testing::ExpectError([&] { Certify(q); }, ExitCode::kUsage, {kExactOnShear});
  EXPECT_EQ(message, kExactOnShear);
}

TEST(EngineSupportTest, EachConstantsEngineRefusesTheOtherMapWithAReason) {
  ShearMap g;
  const ShearMapEnclosure shear(g);
  const auto net = LoadMap(testing::TestVector("tv_small.safetensors"));
  const auto relu = MapEnclosure::For(*net);
  const EngineSupport regions_on_shear = MakeRegionEnumerationConstantsEngine(shear)->Supports(shear);
  EXPECT_FALSE(regions_on_shear.supported);
  EXPECT_NE(regions_on_shear.reason.find("'shear'"), std::string::npos) << regions_on_shear.reason;
  const EngineSupport shear_on_relu = MakeShearConstantsEngine(*relu)->Supports(*relu);
  EXPECT_FALSE(shear_on_relu.supported);
  EXPECT_NE(shear_on_relu.reason.find("'bilipnet'"), std::string::npos) << shear_on_relu.reason;
  EXPECT_TRUE(MakeRegionEnumerationConstantsEngine(*relu)->Supports(*relu).supported);
  EXPECT_TRUE(MakeShearConstantsEngine(shear)->Supports(shear).supported);
  // An engine made for one enclosure does not claim another.
  EXPECT_FALSE(MakeRegionEnumerationConstantsEngine(*relu)->Supports(shear).supported);
  EXPECT_EQ(FindConstantsEngine(shear)->method(), LocalConstantsMethod::kBranchAndBound);
  EXPECT_EQ(FindConstantsEngine(*relu)->method(), LocalConstantsMethod::kRegionEnumeration);
  EXPECT_TRUE(LocalConstantsSplitByTile(*relu));
  EXPECT_FALSE(LocalConstantsSplitByTile(shear));
}

// ---------------------------------------------------------------- the numbers of before

struct Corridor {
  std::unique_ptr<DiffeoMap> map = LoadMap(testing::TestVector("tv_small.safetensors"));
  SafeSet set = SafeSet::Corridor();
  Normalization n = CorridorScenario::ModelNormalization();
  Eigen::Vector2d c = map->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  std::unique_ptr<MapEnclosure> enclosure = MapEnclosure::For(*map);
};

struct PinnedClearance {
  ClearanceMethod method;
  double lower, upper, witness_value;
  int edge;
  double t;
  const char* worst_case;
};

TEST(EngineRunTest, EachClearanceEngineGivesTheNumbersOfBefore) {
  const Corridor k;
  // Default options (the cross-check beside a proof), tv_small on the corridor.
  const PinnedClearance pinned[] = {
      {ClearanceMethod::kExact, 0.99960172226101296, 0.99960172226436672, 0.9996017222626894, 6, 0.40964876908377273,
       "exact-relu-sweep (cross-checked by sampling)"},
      {ClearanceMethod::kBranchAndBound, 0.99960172225898936, 0.99960172226639055, 0.99960172226269028, 6,
       0.4096487690837729, "branch-and-bound (cross-checked by sampling)"},
      {ClearanceMethod::kSearch, 0, 0.9996017222662742, 0.99960172226268718, 6, 0.40964876947772783, "nlopt-direct-l"},
  };
  for (const PinnedClearance& p : pinned) {
    SCOPED_TRACE(MethodName(p.method));
    ClearanceOptions options;
    options.method = p.method;
    const ClearanceResult r = ClearanceMethodEntryOf(p.method).make()->Run({*k.enclosure, k.set, k.n, k.c}, options);
    EXPECT_EQ(r.method, p.method);
    ExpectSame(r.lower_bound, p.lower, "lower bound");
    ExpectSame(r.upper_bound, p.upper, "upper bound");
    ExpectSame(r.witness.value, p.witness_value, "witness value");
    EXPECT_EQ(r.witness.edge, p.edge);
    ExpectSame(r.witness.t, p.t, "witness t");
    EXPECT_EQ(r.WorstCaseDescription(), p.worst_case);
    // BoundaryClearance, choosing the same engine, gives the same result.
    EXPECT_EQ(BoundaryClearance(*k.enclosure, k.set, k.n, k.c, options).upper_bound, r.upper_bound);
  }
  // The shear map through branch-and-bound (auto chooses it).
  ShearMap g;
  const ShearMapEnclosure shear(g);
  const SafeSet box = SafeSet::ParseWkt("POLYGON((-2 -6, 2 -6, 2 6, -2 6, -2 -6))", "box");
  const ClearanceResult s = ChooseClearanceEngine(ClearanceMethod::kAuto, shear)
                                ->Run({shear, box, Normalization::Identity(2), Eigen::Vector2d(0, 0)}, {});
  EXPECT_EQ(s.method, ClearanceMethod::kBranchAndBound);
  ExpectSame(s.lower_bound, 1.6768178601414634, "shear lower bound");
  ExpectSame(s.upper_bound, 1.6768188315984545, "shear upper bound");
  ExpectSame(s.witness.value, 1.6768183463315276, "shear witness value");
  EXPECT_EQ(s.witness.edge, 2);
  EXPECT_EQ(s.WorstCaseDescription(), "branch-and-bound (cross-checked by sampling)");
}

TEST(EngineRunTest, EachConstantsEngineGivesTheNumbersOfBefore) {
  const Corridor k;
  const double radius = BoundaryClearance(*k.enclosure, k.set, k.n, k.c).lower_bound;
  const LocalConstantsOptions options;
  const ConstantsEngineResult relu =
      FindConstantsEngine(*k.enclosure)->Run({*k.enclosure, k.set, k.n, k.c, radius}, options);
  const LocalConstantsResult lc = CertifyLocalConstants(*k.enclosure, k.set, k.n, k.c, radius);
  // The engine's part (the enumeration's proofs and witnesses)...
  EXPECT_EQ(relu.constants.method, LocalConstantsMethod::kRegionEnumeration);
  EXPECT_TRUE(relu.constants.proved);
  ExpectSame(relu.constants.sigma_min.lower_bound, 5.1477893378197441, "sigma_min lower");
  ExpectSame(relu.constants.sigma_min.upper_bound, 5.1477893378260866, "sigma_min upper");
  ExpectSame(relu.constants.sigma_max.upper_bound, 20.413443362182555, "sigma_max upper");
  ExpectSame(relu.constants.sigma_max_hull.upper_bound, 48.637502985623513, "sigma_max_hull upper");
  ExpectSame(relu.constants.velocity.upper_bound, 0.3883615496528372, "velocity upper");
  EXPECT_EQ(relu.constants.regions, 725);
  EXPECT_EQ(relu.constants.regions_x_prime, 11);
  ASSERT_TRUE(relu.constants.coverage.has_value());
  ExpectSame(relu.constants.coverage->lower, 0.051936230701579357, "coverage lower");
  ExpectSame(relu.constants.coverage->upper, 0.051936230744435728, "coverage upper");
  EXPECT_FALSE(relu.pair_candidates.empty());
  // ... and what CertifyLocalConstants derives from it.
  ExpectSame(lc.sigma_min.lower_bound, 5.1477893378197441, "sigma_min lower");
  ExpectSame(lc.velocity.upper_bound, 0.3883615496528372, "velocity upper");
  ExpectSame(lc.velocity.attained, 0.38836154926417377, "velocity attained");
  ExpectSame(lc.kappa_upper, 9.4482310354648451, "kappa upper");
  ShearMap g;
  const ShearMapEnclosure shear(g);
  const SafeSet box = SafeSet::ParseWkt("POLYGON((-2 -6, 2 -6, 2 6, -2 6, -2 -6))", "box");
  const ConstantsEngineResult sr =
      FindConstantsEngine(shear)->Run({shear, box, Normalization::Identity(2), Eigen::Vector2d(0, 0), 1.0}, options);
  const LocalConstantsResult ls =
      CertifyLocalConstants(shear, box, Normalization::Identity(2), Eigen::Vector2d(0, 0), 1.0);
  EXPECT_EQ(sr.constants.method, LocalConstantsMethod::kBranchAndBound);
  EXPECT_TRUE(sr.constants.proved);
  ExpectSame(sr.constants.sigma_min.lower_bound, 0.11857734234957257, "shear sigma_min lower");
  ExpectSame(sr.constants.sigma_max.lower_bound, 8.433314319865552, "shear sigma_max lower");
  ExpectSame(sr.constants.sigma_max.upper_bound, 8.4333143262052896, "shear sigma_max upper");
  ExpectSame(sr.constants.sigma_max_hull.upper_bound, 16.507709841463473, "shear sigma_max_hull upper");
  ExpectSame(sr.constants.velocity.upper_bound, 16.866628652410594, "shear velocity upper");
  EXPECT_EQ(sr.constants.regions, 358);
  ASSERT_TRUE(sr.constants.coverage.has_value());
  ExpectSame(sr.constants.coverage->lower, 0.065449846949787102, "shear coverage lower");
  ExpectSame(sr.constants.coverage->upper, 0.065449846949787546, "shear coverage upper");
  ASSERT_EQ(sr.pair_candidates.size(), 1u);
  ExpectSame(ls.velocity.attained, 16.807963724253483, "shear velocity attained");
  ExpectSame(ls.kappa_upper, 139.21470589885408, "shear kappa upper");
}

}  // namespace
}  // namespace diffeocert::verify
