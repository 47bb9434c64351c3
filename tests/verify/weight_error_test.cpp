// The rounding bounds of the effective weights for models the format allows
// but that used to stop with exit 70: genuine float64 weights, float32 weights
// of mixed magnitudes (G - G^T not exact in double), layers with nu = mu
// (logtau = 0), and Cayley scales of 1e30. Each bound is checked against the
// weights recomputed in quadruple precision (113 bits, Boost.Multiprecision),
// and the certificate against sampling.
#include <diffeocert/verify/weight_error.h>

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <boost/multiprecision/cpp_bin_float.hpp>
#include <boost/multiprecision/eigen.hpp>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify {
namespace {

using Quad = boost::multiprecision::cpp_bin_float_quad;

TensorFile Small() { return ReadSafetensors(testing::TestVector("tv_small.safetensors")); }

BiLipNet Load(const TensorFile& f, const char* dtype) {
  return BiLipNet(BiLipNetParams::FromTensorFile(ParseSafetensors(SerializeSafetensors(f, dtype), "m"), "m"));
}

// ||R_double - R_exact|| <= bound, R_exact to ~1e-33 by the quadruple-precision Cayley transform.
void ExpectUniBoundsHold(const BiLipNet& net, const WeightErrorBounds& w) {
  for (int k = 0; k <= net.depth(); ++k) {
    const auto& p = net.params().uni[k];
    const MatrixX<Quad> exact = ScaledCayley<Quad>(p.W.cast<Quad>(), Quad(p.a));
    const double distance = static_cast<double>((net.uni_layers()[k].R.cast<Quad>() - exact).norm());
    EXPECT_LE(distance, w.uni[k].R) << "uni_" << k;
    EXPECT_LT(w.uni[k].R, 1e-13) << "uni_" << k;
  }
}

// The clearance on the corridor brackets dense sampling, with a small gap.
void ExpectCertifiable(const BiLipNet& net, double max_gap) {
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const Normalization n = geometry::CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net.Evaluate(n.ToModel(Eigen::VectorXd(geometry::CorridorScenario::TrainingGoal())));
  ClearanceOptions o;
  o.run_search = false;
  const ClearanceResult r = BoundaryClearance(net, corridor, n, c, o);
  double sampled = 1e300;
  for (const auto& e : corridor.BoundaryEdges())
    for (int i = 0; i <= 1000; ++i)
      sampled = std::min(
          sampled,
          (net.Evaluate(Eigen::VectorXd(n.ToModel(Eigen::VectorXd(e.a + i / 1000.0 * (e.b - e.a))))) - c).norm());
  EXPECT_GT(r.lower_bound, 0);
  EXPECT_LE(r.lower_bound, sampled);
  EXPECT_LE((r.upper_bound - r.lower_bound) / r.upper_bound, max_gap);
}

TEST(WeightErrorTest, GenuineFloat64Weights) {
  TensorFile f = Small();
  for (auto& [name, t] : f.tensors)
    for (double& v : t.values) v *= 1 + 3e-10;  // not float32 values: G - G^T is rounded in double
  const BiLipNet net = Load(f, "F64");
  const WeightErrorBounds w = BoundWeightErrors(net);
  ExpectUniBoundsHold(net, w);
  ExpectCertifiable(net, 1e-9);
}

TEST(WeightErrorTest, Float32WeightsOfMixedMagnitudes) {
  TensorFile f = Small();
  for (auto& [name, t] : f.tensors)
    if (name.find(".W") != std::string::npos || name.find(".F") != std::string::npos)
      for (size_t i = 0; i < t.values.size(); ++i) t.values[i] *= i % 5 == 0 ? 1e5 : i % 7 == 0 ? 1e-7 : 1;
  const BiLipNet net = Load(f, "F32");
  const WeightErrorBounds w = BoundWeightErrors(net);
  ExpectUniBoundsHold(net, w);
  ExpectCertifiable(net, 1e-9);
}

TEST(WeightErrorTest, LayersWithNuEqualToMu) {
  TensorFile f = Small();
  for (auto& [name, t] : f.tensors)
    if (name.size() > 6 && name.compare(name.size() - 6, 6, "logtau") == 0) t.values = {0.0};
  const BiLipNet net = Load(f, "F32");
  const WeightErrorBounds w = BoundWeightErrors(net);
  for (const auto& m : w.mon) {
    EXPECT_LE(m.U, 1e-290);  // gam = 0 exactly: the layer is mu x + by, no rounding in U, V
    EXPECT_LE(m.V, 1e-290);
  }
  ExpectCertifiable(net, 1e-9);
}

TEST(WeightErrorTest, CayleyScalesOf1e30) {
  TensorFile f = Small();
  for (auto& [name, t] : f.tensors) {
    const std::string last = name.substr(name.rfind('.') + 1);
    if (last == "a" || last == "fq" || last.rfind("fab", 0) == 0) t.values = {1e30};
  }
  const BiLipNet net = Load(f, "F32");
  const WeightErrorBounds w = BoundWeightErrors(net);
  ExpectUniBoundsHold(net, w);
  EXPECT_LT(w.max_error, 1e-10);  // was 1e76 with ||(I+Z)^{-1}|| <= 1 alone
  ExpectCertifiable(net, 1e-8);
}

// Issue 11: the bounds cost ~10x the effective weights, so only proofs
// compute them, and a certification computes them once however many of its
// proofs need them (clearance, centre, local constants, the gradient-flow
// witness's membership in X').
TEST(WeightErrorTest, ComputedOnlyByProofsAndOncePerCertification) {
  const auto net = BiLipNet::Load(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors");
  const int64_t before = WeightErrorBoundComputations();
  // What eval, inverse and info do.
  const PointBatch x = Eigen::MatrixXd::Random(2, 300);
  PointBatch y;
  Eigen::MatrixXd J;
  net->EvaluateWithJacobian(x, &y, &J);
  const PointBatch back = net->Inverse(y);
  EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(WeightErrorBoundComputations(), before);
  const geometry::SafeSet set = geometry::SafeSet::Corridor();
  CertifyRequest q;
  q.map = net.get();
  q.safe_set = &set;
  q.normalization = geometry::CorridorScenario::ModelNormalization();
  q.center_point_world = geometry::CorridorScenario::TrainingGoal();
  q.measure_coverage = false;
  q.compare_gradient_flows = true;
  const Certificate cert = Certify(q);
  ASSERT_EQ(cert.verdict, Verdict::kCertified) << cert.explanation;
  ASSERT_TRUE(cert.local_constants.has_value());
  // The gradient-flow witness (its goal checked in X') is a proof that needs them too.
  ASSERT_TRUE(cert.gradient_flow && cert.gradient_flow->gradient_witness);
  EXPECT_EQ(WeightErrorBoundComputations(), before + 1);
}

// The enclosure computes its bounds on first use, which may come from inside
// an engine's parallel loop: every task that asks gets the one result (their
// own parallel loop must not run an outer task that asks again on the same
// thread, a deadlock of the once-flag), and Prepare() computes them up front.
TEST(WeightErrorTest, FirstUseInsideAParallelLoopComputesOnce) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  const WeightErrorBounds reference = BoundWeightErrors(*net);
  for (int round = 0; round < 3; ++round) {
    const ReluBiLipNetEnclosure enclosure(*net);
    const int64_t before = WeightErrorBoundComputations();
    std::vector<double> seen(64, 0.0);
    tbb::parallel_for(0, 64, [&](int i) { seen[i] = enclosure.weights().max_error; });
    EXPECT_EQ(WeightErrorBoundComputations(), before + 1);
    for (double v : seen) EXPECT_EQ(v, reference.max_error);
  }
  const ReluBiLipNetEnclosure prepared(*net);
  const int64_t before = WeightErrorBoundComputations();
  prepared.Prepare();
  EXPECT_EQ(WeightErrorBoundComputations(), before + 1);
  const ModelSegment s{Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(0.3, 0.2), 0.0};
  EXPECT_FALSE(prepared.EncloseSegment(s, 0, 1).empty());
  EXPECT_EQ(WeightErrorBoundComputations(), before + 1);
  EXPECT_EQ(prepared.weights().max_error, reference.max_error);
}

}  // namespace
}  // namespace diffeocert::verify
