// Every test model (tests/support/test_models.h, listed once) against every
// clearance engine, on the corridor: each engine's bounds bracket an
// independent dense-sampling estimate, and the engines agree with each other.
#include <gtest/gtest.h>

#include "tests/support/test_models.h"
#include <diffeocert/src/load_map.h>
#include <diffeocert/verify/boundary_clearance.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;

struct EngineCase {
  testing::TestModel model;
  ClearanceMethod method;
};

void PrintTo(const EngineCase& c, std::ostream* os) { *os << c.model.name << " / " << MethodName(c.method); }

std::string Name(const ::testing::TestParamInfo<EngineCase>& info) {
  std::string m = MethodName(info.param.method);
  for (char& c : m)
    if (c == '-') c = '_';
  return info.param.model.name + "_" + m;
}

std::vector<EngineCase> AllCases() {
  std::vector<EngineCase> out;
  for (const testing::TestModel& m : testing::TestModels()) {
    if (m.piecewise_affine) out.push_back({m, ClearanceMethod::kExact});
    if (!m.large) out.push_back({m, ClearanceMethod::kBranchAndBound});
    out.push_back({m, ClearanceMethod::kSearch});
  }
  return out;
}

class EnginesTest : public ::testing::TestWithParam<EngineCase> {};

// min over dense boundary samples: an upper bound of r* for every engine.
double SampledMinimum(const DiffeoMap& g, const geometry::SafeSet& set, const Normalization& n,
                      const Eigen::Vector2d& c) {
  double best = 1e300;
  for (const auto& e : set.BoundaryEdges()) {
    const int S = 2000;
    PointBatch x(2, S + 1), y;
    for (int i = 0; i <= S; ++i) x.col(i) = n.ToModel(Eigen::VectorXd(e.a + (double(i) / S) * (e.b - e.a)));
    g.Evaluate(x, &y);
    best = std::min(best, (y.colwise() - c).colwise().norm().minCoeff());
  }
  return best;
}

TEST_P(EnginesTest, BoundsBracketSamplingAndAgreeWithTheExactEngine) {
  const EngineCase& ec = GetParam();
  const auto map = LoadMap(ec.model.path);
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = map->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  ClearanceOptions options;
  options.method = ec.method;
  options.run_search = false;
  options.branch_and_bound.tolerance = 1e-6;
  const ClearanceResult r = BoundaryClearance(*map, corridor, n, c, options);
  const double sampled = SampledMinimum(*map, corridor, n, c);
  EXPECT_LE(r.lower_bound, sampled);
  EXPECT_LE(r.lower_bound, r.upper_bound);
  EXPECT_LE(r.witness.value, r.upper_bound);
  EXPECT_NEAR(corridor.DistanceToBoundary(r.witness.x_world), 0.0, 1e-12);
  EXPECT_EQ(r.proved, ec.method != ClearanceMethod::kSearch);
  if (ec.method == ClearanceMethod::kSearch) {
    EXPECT_EQ(r.lower_bound, 0.0);  // never a proof
  } else {
    EXPECT_GT(r.lower_bound, 0.0);
    // The proved gap is the proved rounding (and the engine's tolerance), on any CPU.
    const double gap = (r.upper_bound - r.lower_bound) / r.upper_bound;
    EXPECT_LE(gap, ec.method == ClearanceMethod::kExact ? 1e-8 : 2e-6) << gap;
  }
  // Against the reference engine of the model's kind.
  ClearanceOptions ref;
  ref.method = map->is_piecewise_affine() ? ClearanceMethod::kExact : ClearanceMethod::kBranchAndBound;
  ref.run_search = false;
  const ClearanceResult e = BoundaryClearance(*map, corridor, n, c, ref);
  EXPECT_LE(r.lower_bound, e.upper_bound);
  EXPECT_LE(e.lower_bound, r.upper_bound);
  EXPECT_LE(r.upper_bound, e.upper_bound * (1 + 1e-5)) << "the engine's witness is close to the true minimum";
}

INSTANTIATE_TEST_SUITE_P(AllModelsAllEngines, EnginesTest, ::testing::ValuesIn(AllCases()), Name);

}  // namespace
}  // namespace diffeocert::verify
