// Issue 11: safe sets with many vertices (the noisy corridor of
// tools/scale_inputs.h): construction (validation + spatial index), point
// location and distance queries, and the memory the set holds per vertex.
#include <benchmark/benchmark.h>

#include <map>
#include <random>

#include "tools/scale_inputs.h"
#include <diffeocert/geometry/edge_grid.h>
#include <diffeocert/geometry/safe_set.h>

namespace diffeocert {
namespace {

const std::vector<geometry::PolygonWithHoles>& Polygons(int vertices) {
  static std::map<int, std::vector<geometry::PolygonWithHoles>> cache;
  auto it = cache.find(vertices);
  if (it == cache.end()) it = cache.emplace(vertices, tools::NoisyCorridor(vertices)).first;
  return it->second;
}

void BM_SafeSetConstruct(benchmark::State& state) {
  const auto& polygons = Polygons(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(geometry::SafeSet::FromPolygons(polygons, "bench").Area());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

std::vector<geometry::Point2> QueryPoints(int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-8, 8);
  std::vector<geometry::Point2> q(static_cast<std::size_t>(count));
  for (auto& p : q) p = geometry::Point2(u(rng), u(rng));
  return q;
}

void BM_Locate(benchmark::State& state) {
  const geometry::SafeSet set = geometry::SafeSet::FromPolygons(Polygons(static_cast<int>(state.range(0))), "bench");
  const auto q = QueryPoints(10000);
  for (auto _ : state)
    for (const auto& p : q) benchmark::DoNotOptimize(set.Locate(p));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(q.size()));
}

void BM_DistanceToBoundary(benchmark::State& state) {
  const geometry::SafeSet set = geometry::SafeSet::FromPolygons(Polygons(static_cast<int>(state.range(0))), "bench");
  const auto q = QueryPoints(10000);
  for (auto _ : state)
    for (const auto& p : q) benchmark::DoNotOptimize(set.DistanceToBoundary(p));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(q.size()));
}

void BM_EdgeGridBytesPerEdge(benchmark::State& state) {
  const geometry::SafeSet set = geometry::SafeSet::FromPolygons(Polygons(static_cast<int>(state.range(0))), "bench");
  const auto edges = set.BoundaryEdges();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const geometry::internal::EdgeGrid grid(edges);
    bytes = grid.MemoryBytes();
  }
  state.counters["grid_bytes_per_edge"] = static_cast<double>(bytes) / static_cast<double>(edges.size());
}

BENCHMARK(BM_SafeSetConstruct)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Locate)->Arg(16)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DistanceToBoundary)->Arg(16)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EdgeGridBytesPerEdge)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace diffeocert
