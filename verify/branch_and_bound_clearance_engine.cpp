// The branch-and-bound clearance engine (verify/clearance_engine.h):
// RunBranchAndBound (branch_and_bound_engine.cpp) with the cross-check, or the
// gap search whose point may lower the upper bound.
#include <diffeocert/verify/clearance_engine.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <diffeocert/verify/clearance_engine_internal.h>
#include <diffeocert/verify/worst_case_search.h>

namespace diffeocert::verify {

using clearance_internal::CheckAgainstProof;
using clearance_internal::ModelEdges;
using clearance_internal::Seconds;
using clearance_internal::SetBounds;
using clearance_internal::SoundUpperAt;

namespace {

class BranchAndBoundClearanceEngine final : public ClearanceEngine {
 public:
  ClearanceMethod method() const override { return ClearanceMethod::kBranchAndBound; }
  ClearanceEngineAttributes attributes() const override { return {true, false}; }
  EngineSupport Supports(const MapEnclosure&) const override { return EngineSupport::Yes(); }
  ClearanceResult Run(const ClearanceProblem& p, const ClearanceOptions& options) const override {
    const DiffeoMap& map = p.enclosure.map();
    const Eigen::Vector2d& center = p.center;
    const auto start = std::chrono::steady_clock::now();
    const std::vector<geometry::BoundaryEdge> edges = p.safe_set.BoundaryEdges();
    const std::vector<ModelSegment> model_edges = ModelEdges(edges, p.normalization);
    ClearanceResult r;
    r.edges = static_cast<int64_t>(edges.size());
    r.method = ClearanceMethod::kBranchAndBound;
    double independent_sample = std::numeric_limits<double>::infinity();  // the cross-check's boundary samples
    if ((options.run_search || options.full_search) && options.progress)
      options.progress({"worst-case search", 0, 0, NAN, NAN});
    BranchAndBoundOptions bnb = options.branch_and_bound;
    if (!bnb.progress) bnb.progress = options.progress;
    ClearanceBounds best = RunBranchAndBound(p.enclosure, model_edges, center, bnb, &r.branch_and_bound.emplace());
    // Every box's lower bound is sound, even when the budget stopped the refinement.
    r.proved = true;
    r.gap_closed = r.branch_and_bound->gap_closed;
    if (options.run_search && r.gap_closed && !options.full_search) {
      // The search cannot change the bounds: a cross-check only.
      const auto search_start = std::chrono::steady_clock::now();
      SearchResult s;
      s.role = SearchRole::kCrossCheck;
      const EdgeSampling sampled = SampleEdges(map, edges, p.normalization, center, options.search, EdgeShard{});
      independent_sample = sampled.value;
      const EdgeRefinement refined = CheckWitnessPiece(map, edges, p.normalization, center, best.edge, best.piece_lo,
                                                       best.piece_hi, best.t, options.search);
      const bool ipopt_better = refined.value < sampled.value;
      s.value = ipopt_better ? refined.value : sampled.value;
      s.edge = ipopt_better ? best.edge : sampled.edge;
      s.t = ipopt_better ? refined.t : sampled.t;
      s.x_world = edges[s.edge].a + s.t * (edges[s.edge].b - edges[s.edge].a);
      s.found_by = ipopt_better && refined.ipopt ? WorstCaseSource::kIpopt : WorstCaseSource::kSampling;
      s.samples = sampled.samples;
      s.evaluations = sampled.samples + refined.evaluations;
      CheckAgainstProof(p.enclosure, model_edges[s.edge], s.t, s.value, best.lower, center, s.x_world,
                        SourceName(s.found_by));
      s.seconds = Seconds(search_start);
      r.search = s;
      r.evaluations += s.evaluations;
    } else if (options.run_search || options.full_search) {
      // The gap stayed open (or the full search was asked for): the full
      // search, whose point may lower the upper bound.
      r.search = SearchBoundaryMinimum(map, edges, p.normalization, center, options.search);
      r.search->role = options.full_search ? SearchRole::kFull : SearchRole::kGapSearch;
      r.evaluations += r.search->evaluations;
      const auto& s = *r.search;
      const double upper = SoundUpperAt(p, model_edges[s.edge], s.t);
      if (upper < best.upper) {
        best.upper = upper;
        best.edge = s.edge;
        best.t = s.t;
      }
    }
    SetBounds(p, edges, model_edges, best, &r);
    r.worst_case_by = WorstCaseSource::kBranchAndBound;
    // If a search found the same worst case (to 1e-9) on its own, credit it:
    // the cross-check only through its boundary samples (its points on the
    // witness piece start from the proof's witness).
    const double found = r.search && r.search->role == SearchRole::kCrossCheck ? independent_sample
                         : r.search                                            ? r.search->value
                                    : std::numeric_limits<double>::infinity();
    if (found <= r.witness.value * (1 + 1e-9)) {
      r.worst_case_by = r.search->role == SearchRole::kCrossCheck ? WorstCaseSource::kSampling : r.search->found_by;
      r.worst_case_confirmed = true;
    }
    r.seconds = Seconds(start);
    return r;
  }
};

}  // namespace

std::unique_ptr<ClearanceEngine> MakeBranchAndBoundClearanceEngine() {
  return std::make_unique<BranchAndBoundClearanceEngine>();
}

}  // namespace diffeocert::verify
