// All-pairs planning: 100 starts x 100 goals x 200 time steps (10,000
// trajectories, 2 M samples) on the shipped corridor model and on the
// paper-size test model, 1 and 2 threads, warm-started against cold inverses.
// Starts and goals are points of X' = g^{-1}(B(c, 0.9 r)) drawn from the
// model's own ball, so the numbers follow the model at hand.
// Goal (issue 8): the shipped model's 10,000 trajectories in under 10 s on 2 cores.
//
//   build/bench/diffeocert_bench --benchmark_filter=AllPairs
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>

#include "bench/bench_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/bilipnet.h>

namespace diffeocert {
namespace {

struct Scenario {
  std::unique_ptr<BiLipNet> net;
  Normalization normalization;
  Eigen::Matrix2Xd starts, goals;  // world
};

// Points g^{-1}(c + rho r (cos a, sin a)) with uniform area density in the ball.
Eigen::Matrix2Xd BallPreimages(const BiLipNet& net, const Normalization& n, const Eigen::Vector2d& c, double r,
                               int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  PointBatch z(2, count);
  for (int i = 0; i < count; ++i) {
    const double rho = 0.9 * r * std::sqrt(u(rng)), a = 2 * M_PI * u(rng);
    z.col(i) = c + rho * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return n.ToWorld(net.Inverse(z));
}

const Scenario& Load(int which) {
  static Scenario scenarios[2];
  Scenario& s = scenarios[which];
  if (!s.net) {
    if (which == 0) {
      // The shipped model with the corridor's normalisation, centre g(0, 6) and
      // its certified radius (examples/corridor.certificate.json: 2.458).
      s.net = BiLipNet::Load(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors");
      s.normalization = geometry::CorridorScenario::ModelNormalization();
      const Eigen::Vector2d c = s.net->Evaluate(s.normalization.ToModel(Eigen::VectorXd(Eigen::Vector2d(0, 6))));
      s.starts = BallPreimages(*s.net, s.normalization, c, 2.458, 100, 1);
      s.goals = BallPreimages(*s.net, s.normalization, c, 2.458, 100, 2);
    } else {
      s.net = BiLipNet::Load(bench::TestVector("tv_paper_size.safetensors"));
      s.normalization = Normalization::Identity(2);
      const Eigen::Vector2d c = s.net->Evaluate(Eigen::VectorXd(Eigen::Vector2d(0.5, 0.5)));
      s.starts = BallPreimages(*s.net, s.normalization, c, 0.5, 100, 1);
      s.goals = BallPreimages(*s.net, s.normalization, c, 0.5, 100, 2);
    }
  }
  return s;
}

// range(0): model (0 shipped, 1 paper-size); range(1): threads; range(2): warm
// start (1) or cold (0); range(3): starts = goals per side.
void BM_AllPairs(benchmark::State& state) {
  const Scenario& s = Load(static_cast<int>(state.range(0)));
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const int side = static_cast<int>(state.range(3));
  PlanOptions o;
  o.samples = 201;  // t_0 = 0 and 200 time steps
  o.warm_start = state.range(2) != 0;
  PlanStats stats;
  for (auto _ : state) {
    const std::vector<Trajectory> plans =
        PlanPairs(*s.net, s.normalization, s.starts.leftCols(side), s.goals.leftCols(side), o, &stats);
    benchmark::DoNotOptimize(plans.data());
  }
  const double pairs = static_cast<double>(side) * side;
  state.counters["trajectories_per_second"] = benchmark::Counter(pairs, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["inverses_per_trajectory"] = static_cast<double>(stats.inverses) / pairs;
  state.counters["cold_fallback_share"] =
      static_cast<double>(stats.cold_fallbacks) / std::max<int64_t>(1, stats.inverses);
  state.counters["newton_per_warm_inverse"] = stats.mean_newton_iterations();
}

}  // namespace

// The shipped model: the full 100 x 100 all-pairs problem.
BENCHMARK(BM_AllPairs)
    ->ArgNames({"model", "threads", "warm", "side"})
    ->Args({0, 1, 1, 100})
    ->Args({0, 2, 1, 100})
    ->Args({0, 1, 0, 100})
    ->Args({0, 2, 0, 100})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
// The paper-size model (1.4 M parameters): the full problem warm-started; the
// cold inverse (~180 us per point) on 20 x 20 pairs, per-trajectory rates compare.
BENCHMARK(BM_AllPairs)
    ->ArgNames({"model", "threads", "warm", "side"})
    ->Args({1, 1, 1, 100})
    ->Args({1, 2, 1, 100})
    ->Args({1, 1, 0, 20})
    ->Args({1, 2, 0, 20})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace diffeocert
