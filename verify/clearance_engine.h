// The seam of the boundary-clearance engines (S1/S2), as Drake's solvers sit
// behind SolverBase: each engine says whether it can handle a map's enclosure
// (and why not), what it proves, and runs. The registry of verify/methods.h
// holds one row per engine (enum, flag name, report name, factory);
// BoundaryClearance chooses a row, asks the engine, runs it.
//
//   exact-relu-sweep   maps with exact pieces (relu BiLipNets): every edge
//                      restricted exactly (RunExactSweep), splits by edge.
//   branch-and-bound   any map with an enclosure (RunBranchAndBound).
//   search             NLopt + Ipopt: an upper bound only, never a proof.
//
// Each runs the worst-case search beside its proof as ClearanceOptions says
// (cross-check, gap search or full search), and checks every point it finds
// against the proved lower bound.
#pragma once

#include <Eigen/Core>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::verify {

// What a clearance engine proves and how its work splits.
struct ClearanceEngineAttributes {
  bool proves = true;           // its lower bound is a proof (the search's: never)
  bool splits_by_edge = false;  // BoundaryClearancePart runs a shard of it (certify --shard)
};

// One request: r* = min over the boundary of safe_set of |g(x) - center| (model z-space).
struct ClearanceProblem {
  const MapEnclosure& enclosure;
  const geometry::SafeSet& safe_set;
  const Normalization& normalization;
  Eigen::Vector2d center;
};

class ClearanceEngine {
 public:
  virtual ~ClearanceEngine() = default;
  virtual ClearanceMethod method() const = 0;
  virtual ClearanceEngineAttributes attributes() const = 0;
  // Whether Run handles `enclosure` (its map); the one-line reason when not.
  virtual EngineSupport Supports(const MapEnclosure& enclosure) const = 0;
  // Requires Supports(problem.enclosure) and validated options.
  virtual ClearanceResult Run(const ClearanceProblem& problem, const ClearanceOptions& options) const = 0;
};

// The factories of the registry's rows (verify/methods.cpp).
std::unique_ptr<ClearanceEngine> MakeExactSweepClearanceEngine();
std::unique_ptr<ClearanceEngine> MakeBranchAndBoundClearanceEngine();
std::unique_ptr<ClearanceEngine> MakeSearchClearanceEngine();

// The engine of `method` for `enclosure`; kAuto: the first proving engine of
// the registry that supports it. Throws Error(kUsage) with the engine's
// reason when it cannot handle the map.
std::unique_ptr<ClearanceEngine> ChooseClearanceEngine(ClearanceMethod method, const MapEnclosure& enclosure);

}  // namespace diffeocert::verify
