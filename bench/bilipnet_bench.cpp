// Throughput of g, g with its Jacobian, and g^{-1} for the paper-size model
// (depth 12, units [128]*4, 1.4 M parameters), one thread and all threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>
#include <thread>

#include "bench/bench_support.h"
#include <diffeocert/src/bilipnet.h>

namespace diffeocert {
namespace {

const BiLipNet& PaperModel() {
  static const auto net = BiLipNet::Load(bench::TestVector("tv_paper_size.safetensors"));
  return *net;
}

PointBatch UnitBox(int n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  PointBatch x(2, n);
  for (int i = 0; i < n; ++i) x.col(i) << u(rng), u(rng);
  return x;
}

void BM_Forward(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const PointBatch x = UnitBox(static_cast<int>(state.range(0)));
  PointBatch y;
  for (auto _ : state) {
    PaperModel().Evaluate(x, &y);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["points_per_second"] =
      benchmark::Counter(static_cast<double>(x.cols()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ForwardJacobian(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const PointBatch x = UnitBox(static_cast<int>(state.range(0)));
  PointBatch y;
  Eigen::MatrixXd J;
  for (auto _ : state) {
    PaperModel().EvaluateWithJacobian(x, &y, &J);
    benchmark::DoNotOptimize(J.data());
  }
  state.counters["points_per_second"] =
      benchmark::Counter(static_cast<double>(x.cols()), benchmark::Counter::kIsIterationInvariantRate);
}

// Our inverse (splitting warm start + exact finish) beside the reference's
// setting of 500 splitting iterations per layer (no finish).
void BM_Inverse(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const PointBatch x = UnitBox(2048);
  PointBatch z, gx;
  PaperModel().Evaluate(x, &z);
  InverseOptions options;
  if (state.range(0) == 500) {
    options.splitting_iterations = 500;
    options.newton_iterations = 0;
  }
  InverseStats stats;
  for (auto _ : state) {
    PointBatch xi = PaperModel().Inverse(z, options, &stats);
    benchmark::DoNotOptimize(xi.data());
  }
  state.counters["points_per_second"] =
      benchmark::Counter(static_cast<double>(x.cols()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["us_per_point"] = benchmark::Counter(
      static_cast<double>(x.cols()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["max_rel_residual"] = stats.max_relative_residual;
  state.counters["splitting_iters_per_layer"] = options.splitting_iterations;
  state.counters["newton_iters_per_layer"] = stats.mean_newton_iterations;
  state.SetLabel(state.range(0) == 500 ? "reference: 500 splitting iterations" : "splitting 2 + exact finish");
}

const int kAll = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
BENCHMARK(BM_Forward)->Args({50000, 1})->Args({50000, kAll})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ForwardJacobian)->Args({50000, 1})->Args({50000, kAll})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Inverse)->Args({0, kAll})->Args({500, kAll})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace diffeocert
