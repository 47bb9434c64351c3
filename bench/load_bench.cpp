// Issue 11: loading a model (read, validate, effective weights) and the
// pieces of it, on the paper-size test model; the weight rounding bounds,
// computed only when a proof needs them, beside them.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "bench/bench_support.h"
#include "src/bilipnet.h"
#include "src/safetensors.h"
#include "verify/weight_error.h"

namespace diffeocert {
namespace {

const std::string& PaperSize() {
  static const std::string path = bench::TestVector("tv_paper_size.safetensors");
  return path;
}

void BM_LoadRead(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ReadSafetensors(PaperSize()).tensors.size());
}

void BM_LoadParams(benchmark::State& state) {
  const TensorFile file = ReadSafetensors(PaperSize());
  for (auto _ : state) benchmark::DoNotOptimize(BiLipNetParams::FromTensorFile(file, PaperSize()).depth());
}

void BM_LoadEffectiveWeights(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const BiLipNetParams params = BiLipNetParams::FromTensorFile(ReadSafetensors(PaperSize()), PaperSize());
  for (auto _ : state) benchmark::DoNotOptimize(BiLipNet(params).depth());
}

// Read, validate, effective weights: what `info` and `eval` do before work.
void BM_LoadTotal(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(BiLipNet::Load(PaperSize())->depth());
}

void BM_WeightRoundingBounds(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const auto net = BiLipNet::Load(PaperSize());
  for (auto _ : state) benchmark::DoNotOptimize(verify::BoundWeightErrors(*net).max_error);
}

BENCHMARK(BM_LoadRead)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadParams)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadEffectiveWeights)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadTotal)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WeightRoundingBounds)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace diffeocert
