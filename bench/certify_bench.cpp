// The issue-3 goal: the exact certificate of the paper-size model on the
// corridor against what the paper's code does (evaluate g at 50,000 boundary
// samples, no proof). Both in the same run, same threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <thread>

#include "bench/bench_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert {
namespace {

struct Setup {
  explicit Setup(const std::string& path) : net(BiLipNet::Load(path)) {}
  std::unique_ptr<BiLipNet> net;
  geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  Normalization n = Normalization::FromLists({1.0 / 16}, {0.5}, 2);
  Eigen::Vector2d center = net->Evaluate(n.ToModel(Eigen::VectorXd(Eigen::Vector2d(0, 6))));
};
// range(1): 0 = the paper-size test model, 1 = the shipped corridor model.
const Setup& S(int which = 0) {
  static const Setup paper(bench::TestVector("tv_paper_size.safetensors"));
  static const Setup corridor(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors");
  return which == 0 ? paper : corridor;
}

void BM_SampleBoundary50k(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Setup& s = S(static_cast<int>(state.range(1)));
  const PointBatch x = s.n.ToModel([&] {
    const auto pts = s.corridor.SampleBoundary(50000);
    PointBatch p(2, static_cast<Eigen::Index>(pts.size()));
    for (size_t i = 0; i < pts.size(); ++i) p.col(static_cast<Eigen::Index>(i)) = pts[i];
    return p;
  }());
  PointBatch y;
  for (auto _ : state) {
    s.net->Evaluate(x, &y);
    benchmark::DoNotOptimize(y.data());
  }
}

void BM_ExactCertificate(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Setup& s = S(static_cast<int>(state.range(1)));
  verify::ClearanceOptions options;
  options.run_search = false;
  verify::ClearanceResult r;
  // range(2) = 1: the weight rounding bounds are given (they depend on the model only).
  const verify::WeightErrorBounds weights = verify::BoundWeightErrors(*s.net);
  for (auto _ : state) {
    const verify::ReluBiLipNetEnclosure enclosure(*s.net, state.range(2) ? &weights : nullptr);
    r = verify::BoundaryClearance(enclosure, s.corridor, s.n, s.center, options);
    benchmark::DoNotOptimize(r.lower_bound);
  }
  state.counters["pieces"] = static_cast<double>(r.exact_sweep->pieces);
  state.counters["cut_pieces"] = static_cast<double>(r.exact_sweep->cut_pieces);
  state.counters["relative_gap"] = (r.upper_bound - r.lower_bound) / r.upper_bound;
  state.counters["threads"] = static_cast<double>(state.range(0));
}

void BM_WeightErrorBounds(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(verify::BoundWeightErrors(*S().net).max_error);
}

const int kAll = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
// Args: threads, model (0 paper-size, 1 corridor)[, weight bounds given].
BENCHMARK(BM_SampleBoundary50k)
    ->Args({1, 0})
    ->Args({kAll, 0})
    ->Args({1, 1})
    ->Args({kAll, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ExactCertificate)
    ->Args({1, 0, 0})
    ->Args({kAll, 0, 0})
    ->Args({1, 0, 1})
    ->Args({kAll, 0, 1})
    ->Args({1, 1, 0})
    ->Args({kAll, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_WeightErrorBounds)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace diffeocert
