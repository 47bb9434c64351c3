// Issue 7: the certified local constants (linear-region enumeration over the
// corridor's convex hull, X' at the certified radius) beside the boundary
// proof they build on, on the shipped model and on tv_paper_size, 1 and all
// threads. Counters: regions, regions per second, the proved constants.
//
//   build/bench/diffeocert_bench --benchmark_filter='LocalConstants|RegionEnumeration|ClearanceProof'
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <thread>

#include "bench/bench_support.h"
#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert {
namespace {

struct Model {
  explicit Model(const std::string& path) : net(BiLipNet::Load(path)), enclosure(*net) {
    enclosure.weights();  // computed once, outside the timings
    center = net->Evaluate(n.ToModel(Eigen::VectorXd(geometry::CorridorScenario::TrainingGoal())));
    verify::ClearanceOptions o;
    o.run_search = false;
    radius = verify::BoundaryClearance(enclosure, corridor, n, center, o).lower_bound;
  }
  std::unique_ptr<BiLipNet> net;
  verify::ReluBiLipNetEnclosure enclosure;
  geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  Normalization n = geometry::CorridorScenario::ModelNormalization();
  std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(corridor);
  Eigen::Vector2d center;
  double radius = 0;
};
// range(1): 0 = tv_paper_size, 1 = the shipped corridor model, 2 = the high-coverage corridor model.
const Model& M(int which) {
  static const Model paper(bench::TestVector("tv_paper_size.safetensors"));
  static const Model shipped(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors");
  static const Model high_coverage(std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors");
  return which == 0 ? paper : which == 1 ? shipped : high_coverage;
}

// The boundary proof alone (exact sweep, no search): what the constants are compared with.
void BM_ClearanceProof(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Model& m = M(static_cast<int>(state.range(1)));
  verify::ClearanceOptions o;
  o.run_search = false;
  for (auto _ : state) benchmark::DoNotOptimize(verify::BoundaryClearance(m.enclosure, m.corridor, m.n, m.center, o));
}

void BM_RegionEnumeration(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Model& m = M(static_cast<int>(state.range(1)));
  verify::RegionEnumerationResult r;
  for (auto _ : state) r = verify::EnumerateRegions(m.enclosure, m.hull, m.n, m.center, m.radius);
  state.counters["regions"] = static_cast<double>(r.regions);
  state.counters["regions_per_s"] =
      benchmark::Counter(static_cast<double>(r.regions), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["flip_sets"] = static_cast<double>(r.flip_sets);
  state.counters["flip_sets_precise"] = static_cast<double>(r.flip_sets_precise);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

// The whole step certify runs: enumeration, witnesses, the Ipopt worst pair.
void BM_LocalConstants(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Model& m = M(static_cast<int>(state.range(1)));
  verify::LocalConstantsResult r;
  for (auto _ : state) r = verify::CertifyLocalConstants(m.enclosure, m.corridor, m.n, m.center, m.radius);
  state.counters["sigma_min_lower"] = r.sigma_min.lower_bound;
  state.counters["sigma_max_upper"] = r.sigma_max.upper_bound;
  state.counters["kappa_upper"] = r.kappa_upper;
  state.counters["sigma_min_gap"] = (r.sigma_min.upper_bound - r.sigma_min.lower_bound) / r.sigma_min.upper_bound;
}

const int kAll = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
BENCHMARK(BM_ClearanceProof)
    ->Args({1, 1})
    ->Args({kAll, 1})
    ->Args({1, 2})
    ->Args({kAll, 2})
    ->Args({1, 0})
    ->Args({kAll, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RegionEnumeration)
    ->Args({1, 1})
    ->Args({kAll, 1})
    ->Args({1, 2})
    ->Args({kAll, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LocalConstants)
    ->Args({1, 1})
    ->Args({kAll, 1})
    ->Args({1, 2})
    ->Args({kAll, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
// tv_paper_size: ~230,000 regions, about a minute a run: one iteration each.
BENCHMARK(BM_RegionEnumeration)->Args({1, 0})->Args({kAll, 0})->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace diffeocert
