// Issue 11: loading a model (read, validate, effective weights) and the
// pieces of it, on the paper-size test model; the weight rounding bounds,
// computed only when a proof needs them, beside them.
//
// The effective weights are ~46 Mflop a mon layer (12 layers), nearly all in
// 128 x 128 products: per Cayley transform of a 256 x 128 factor a symmetric
// rank update H^T H (128^3), a block inverse of I + Z (~1.7 * 128^3) and
// H (I + Z)^{-1} (2 * 128^3); the square factor's inverse; and the couplings
// C_j = 2 B_j A_{j-1}^T (2 * 128^3 each). BM_Gemm128 gives this machine's
// rate for that kernel in the portable (SSE2) build, hence the floor:
// ~550 Mflop / (BM_Gemm128's flops) of CPU.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "bench/bench_support.h"
#include <diffeocert/src/accurate_product.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert {
namespace {

const std::string& PaperSize() {
  static const std::string path = bench::TestVector("tv_paper_size.safetensors");
  return path;
}

// The hash runs beside the decoding (2 threads).
void BM_LoadRead(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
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

// The phases of one mon layer's effective weights (1 thread): the Cayley
// transforms of its factors, then their products (ComposeMonLayer).
const BiLipNetParams& Params() {
  static const BiLipNetParams params = BiLipNetParams::FromTensorFile(ReadSafetensors(PaperSize()), PaperSize());
  return params;
}

void BM_LoadMonLayerCayley(benchmark::State& state) {
  const MonLayerParams& m = Params().mon[0];
  for (auto _ : state) {
    benchmark::DoNotOptimize(ScaledCayley<double>(m.Fq, m.fq).data());
    for (size_t j = 0; j < m.Fab.size(); ++j) benchmark::DoNotOptimize(ScaledCayley<double>(m.Fab[j], m.fab[j]).data());
  }
}

void BM_LoadMonLayerCompose(benchmark::State& state) {
  const BiLipNetParams& p = Params();
  const MonLayerParams& m = p.mon[0];
  const Eigen::MatrixXd QT = ScaledCayley<double>(m.Fq, m.fq);
  std::vector<Eigen::MatrixXd> ABT;
  for (size_t j = 0; j < m.Fab.size(); ++j) ABT.push_back(ScaledCayley<double>(m.Fab[j], m.fab[j]));
  for (auto _ : state)
    benchmark::DoNotOptimize(ComposeMonLayer(m, p.units, p.LayerMu(0), p.LayerNu(0), QT, ABT).C.size());
}

// The machine's rate for the kernel that dominates: a 128 x 128 x 128 GEMM
// (2 * 128^3 flops), as the portable build compiles it.
void BM_Gemm128(benchmark::State& state) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(128, 128), B = Eigen::MatrixXd::Random(128, 128);
  Eigen::MatrixXd C(128, 128);
  for (auto _ : state) {
    C.noalias() = A * B;
    benchmark::DoNotOptimize(C.data());
  }
  state.counters["flops"] = benchmark::Counter(2.0 * 128 * 128 * 128, benchmark::Counter::kIsIterationInvariantRate);
}

// The fixed-order kernels (src/fixed_order_product.h) on the same product, by
// the doubles in a vector (2: SSE2, 4: AVX2, 8: AVX-512); skipped where the
// CPU lacks one.
void BM_FixedOrderProduct128(benchmark::State& state) {
  const auto kernel = static_cast<ProductKernel>(state.range(0));
  if (!KernelSupported(kernel)) {
    state.SkipWithError("this CPU does not run the kernel");
    return;
  }
  ScopedProductKernel use(kernel);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(128, 128), B = Eigen::MatrixXd::Random(128, 128);
  Eigen::MatrixXd C(128, 128);
  for (auto _ : state) {
    FixedOrderProduct(A, B, C);
    benchmark::DoNotOptimize(C.data());
  }
  state.SetLabel(KernelName(kernel));
  state.counters["flops"] = benchmark::Counter(2.0 * 128 * 128 * 128, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_WeightRoundingBounds(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const auto net = BiLipNet::Load(PaperSize());
  for (auto _ : state) benchmark::DoNotOptimize(verify::BoundWeightErrors(*net).max_error);
}

// Two threads before one: after a one-thread tbb::global_control ends, TBB
// brought its second worker back only partly for the next benchmark in the
// same process (BM_LoadEffectiveWeights/2: 17 ms after /1, 10 ms alone).
BENCHMARK(BM_LoadRead)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadParams)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadEffectiveWeights)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadTotal)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadMonLayerCayley)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadMonLayerCompose)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Gemm128)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FixedOrderProduct128)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WeightRoundingBounds)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace diffeocert
