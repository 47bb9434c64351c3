// Sphere-world all-pairs planning (issue 26): 100 starts x 100 goals x 200
// time steps on the shipped corridor model, the z-paths the shortest paths
// among three disks planted in its certified ball (planner/sphere_world_paths.h),
// against the same points with no disks (straight z-paths through the same
// code) and against today's straight-line PlanPairs (which also refines the
// path length between samples). Starts and goals are preimages of points
// drawn uniformly from B(c, 0.9 r) outside the disks.
// Aim (issue 26): the sphere-world run within 2x of the straight lines.
// Measured 2026-12-25 on the shared 2-core machine under load 7-12 (other
// agents), medians of 3, natural-gradient law, 2 threads: wall / main-thread CPU
//   disks (3,862 of 10,000 pairs go round one)  39.1 s / 9.77 s
//   no disks (same code, straight z-paths)      27.3 s / 9.54 s
//   today's PlanPairs on the same ends          57.8 s / 14.4 s  (335 inverses per pair, ours 282)
// Re-measure on an idle machine for absolute figures; the ratios hold.
//
//   build/bench/diffeocert_bench --benchmark_filter='SphereWorld|StraightSameEnds'
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/sphere_world_paths.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/bilipnet.h>

namespace diffeocert {
namespace {

struct SphereScenario {
  std::unique_ptr<BiLipNet> net;
  Normalization normalization;
  SphereWorldSet with_disks, without_disks;
  Eigen::Matrix2Xd starts, goals;  // world
};

const SphereScenario& LoadSphere() {
  static SphereScenario s;
  if (s.net) return s;
  s.net = BiLipNet::Load(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors");
  s.normalization = geometry::CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = s.net->Evaluate(s.normalization.ToModel(Eigen::VectorXd(Eigen::Vector2d(0, 6))));
  const double r = 2.458;
  s.without_disks.ball_center = s.with_disks.ball_center = c;
  s.without_disks.ball_radius = s.with_disks.ball_radius = r;
  for (const auto& [offset, rho] :
       {std::pair<Eigen::Vector2d, double>{{0.9, 0.0}, 0.35}, {{-0.8, 0.7}, 0.30}, {{-0.3, -1.0}, 0.40}}) {
    SphereWorldDisk d;
    d.center = c + offset;
    d.radius = rho;
    s.with_disks.world.disks.push_back(d);
  }
  const SphereWorldGraph graph(s.with_disks);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (Eigen::Matrix2Xd* m : {&s.starts, &s.goals}) {
    PointBatch z(2, 100);
    for (int i = 0; i < 100;) {
      const double rho = 0.9 * r * std::sqrt(u(rng)), a = 2 * M_PI * u(rng);
      const Eigen::Vector2d p = c + rho * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (graph.Inadmissible(p).empty()) z.col(i++) = p;
    }
    *m = s.normalization.ToWorld(s.net->Inverse(z));
  }
  return s;
}

// range(0): disks (1) or none (0); range(1): threads; range(2): flow (0 natural gradient, 1 finite time).
void BM_SphereWorldAllPairs(benchmark::State& state) {
  const SphereScenario& s = LoadSphere();
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const SphereWorldGraph graph(state.range(0) ? s.with_disks : s.without_disks);
  PlanOptions o;
  o.samples = 201;  // t_0 = 0 and 200 time steps
  o.flow = state.range(2) ? Flow::kFiniteTime : Flow::kNaturalGradient;
  PlanStats stats;
  double around = 0, ratio = 0;
  for (auto _ : state) {
    std::vector<ZPath> paths;
    const std::vector<Trajectory> plans =
        PlanSphereWorldPairs(*s.net, s.normalization, graph, s.starts, s.goals, o, &stats, &paths);
    benchmark::DoNotOptimize(plans.data());
    around = ratio = 0;
    for (const ZPath& p : paths) {
      around += p.pieces.size() > 1;
      ratio += p.length / std::max(1e-300, (p.goal - p.start).norm());
    }
  }
  state.counters["trajectories_per_second"] = benchmark::Counter(1e4, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["inverses_per_trajectory"] = static_cast<double>(stats.inverses) / 1e4;
  state.counters["cold_fallback_share"] =
      static_cast<double>(stats.cold_fallbacks) / std::max<int64_t>(1, stats.inverses);
  state.counters["pairs_around_a_disk"] = around;
  state.counters["mean_z_length_over_chord"] = ratio / 1e4;
}

// Today's straight-line planner on the same ends (range(1): threads, range(2): flow).
void BM_StraightSameEnds(benchmark::State& state) {
  const SphereScenario& s = LoadSphere();
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  PlanOptions o;
  o.samples = 201;
  o.flow = state.range(2) ? Flow::kFiniteTime : Flow::kNaturalGradient;
  PlanStats stats;
  for (auto _ : state) {
    const std::vector<Trajectory> plans = PlanPairs(*s.net, s.normalization, s.starts, s.goals, o, &stats);
    benchmark::DoNotOptimize(plans.data());
  }
  state.counters["trajectories_per_second"] = benchmark::Counter(1e4, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["inverses_per_trajectory"] = static_cast<double>(stats.inverses) / 1e4;
}

}  // namespace

BENCHMARK(BM_SphereWorldAllPairs)
    ->ArgNames({"disks", "threads", "finite_time"})
    ->Args({1, 2, 0})
    ->Args({0, 2, 0})
    ->Args({1, 2, 1})
    ->Args({0, 2, 1})
    ->Args({1, 1, 0})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_StraightSameEnds)
    ->ArgNames({"disks", "threads", "finite_time"})
    ->Args({0, 2, 0})
    ->Args({0, 2, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace diffeocert
