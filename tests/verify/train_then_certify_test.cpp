// The whole loop on the corridor without JAX: generate data, train a tiny
// BiLipNet for a few seconds, certify it, and check that the certificate is
// consistent with direct evaluation. Any verdict is allowed: this checks the
// pipeline, not the luck of a short training run.
#include <gtest/gtest.h>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/train/trainer.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {

TEST(TrainThenCertifyTest, TinyCorridorModelGetsAConsistentCertificate) {
  train::TrainConfig config;
  config.depth = 2;
  config.units = {8, 8};
  config.epochs = 15;
  config.batch_size = 128;
  config.data.safe_samples = 800;
  config.data.boundary_samples = 800;
  config.data.outside_samples = 400;
  config.seed = 3;
  const auto corridor = geometry::SafeSet::Corridor();
  const LabelledData data = train::MakeTrainingData(config, corridor);
  const train::TrainResult result = train::Train(config, data);
  ASSERT_FALSE(result.log.empty());
  EXPECT_LT(result.log.back().loss, result.log.front().loss);

  // Round trip through the users' file layout, as `certify` would read it.
  const TensorFile file = train::ModelTensorFile(result);
  const BiLipNet net(BiLipNetParams::FromTensorFile(ParseSafetensors(SerializeSafetensors(file), "mem"), "mem"));

  CertifyRequest q;
  q.map = &net;
  q.safe_set = &corridor;
  q.normalization = config.normalization;
  q.center_point_world = config.goal_world;
  q.clearance.run_search = true;
  q.data = &data;
  const Certificate c = Certify(q);
  const ClearanceResult& b = c.clearance;
  ASSERT_TRUE(b.proved);
  EXPECT_LE(b.lower_bound, b.upper_bound);
  EXPECT_LE((b.upper_bound - b.lower_bound) / b.upper_bound, 1e-9);
  // Dense samples of the boundary never beat the certified lower bound.
  PointBatch x(2, 0), y;
  const auto samples = corridor.SampleBoundary(20000);
  x.resize(2, static_cast<Eigen::Index>(samples.size()));
  for (size_t i = 0; i < samples.size(); ++i) x.col(i) = q.normalization.ToModel(Eigen::VectorXd(samples[i]));
  net.Evaluate(x, &y);
  double sampled = 1e300;
  for (Eigen::Index i = 0; i < y.cols(); ++i) sampled = std::min(sampled, (y.col(i) - c.center).norm());
  EXPECT_LE(b.lower_bound, sampled);
  EXPECT_LE(b.witness.value, sampled * (1 + 1e-12));
  // The search's value is an upper bound too.
  EXPECT_GE(b.search->value, b.lower_bound);
  if (c.verdict == Verdict::kCertified) {
    ASSERT_TRUE(c.coverage.has_value());
    EXPECT_GT(c.coverage->value, 0.0);
    EXPECT_LE(c.coverage->value, 1.0);
    // X' lies inside the safe set: every vertex of its boundary polygon does.
    for (const auto& p : c.coverage->boundary_world) EXPECT_NE(corridor.Locate(p), geometry::Location::kOutside);
    EXPECT_EQ(c.data->unsafe_inside_proved, 0);
  } else {
    EXPECT_EQ(c.verdict, Verdict::kViolated);
  }
}

}  // namespace
}  // namespace diffeocert::verify
