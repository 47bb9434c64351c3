// The search clearance engine (verify/clearance_engine.h): NLopt + Ipopt
// over the boundary, an upper bound only (its rigorous enclosure at the point
// found), never a proof.
#include <diffeocert/verify/clearance_engine.h>

#include <chrono>
#include <cmath>
#include <vector>

#include <diffeocert/verify/clearance_engine_internal.h>
#include <diffeocert/verify/worst_case_search.h>

namespace diffeocert::verify {

using clearance_internal::ModelEdges;
using clearance_internal::Seconds;
using clearance_internal::SetBounds;
using clearance_internal::SoundUpperAt;

namespace {

class SearchClearanceEngine final : public ClearanceEngine {
 public:
  ClearanceMethod method() const override { return ClearanceMethod::kSearch; }
  ClearanceEngineAttributes attributes() const override { return {false, false}; }
  EngineSupport Supports(const MapEnclosure&) const override { return EngineSupport::Yes(); }
  ClearanceResult Run(const ClearanceProblem& p, const ClearanceOptions& options) const override {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<geometry::BoundaryEdge> edges = p.safe_set.BoundaryEdges();
    const std::vector<ModelSegment> model_edges = ModelEdges(edges, p.normalization);
    ClearanceResult r;
    r.edges = static_cast<int64_t>(edges.size());
    r.method = ClearanceMethod::kSearch;
    if (options.progress) options.progress({"worst-case search", 0, 0, NAN, NAN});
    r.search = SearchBoundaryMinimum(p.enclosure.map(), edges, p.normalization, p.center, options.search);
    r.search->role = SearchRole::kEngine;
    r.evaluations += r.search->evaluations;
    // A double evaluation's value is not a bound: report its rigorous upper bound.
    const auto& s = *r.search;
    ClearanceBounds best;
    best.upper = SoundUpperAt(p, model_edges[s.edge], s.t);
    best.lower = 0;
    best.edge = s.edge;
    best.t = s.t;
    r.proved = false;
    SetBounds(p, edges, model_edges, best, &r);
    r.worst_case_by = r.search->found_by;
    r.seconds = Seconds(start);
    return r;
  }
};

}  // namespace

std::unique_ptr<ClearanceEngine> MakeSearchClearanceEngine() { return std::make_unique<SearchClearanceEngine>(); }

}  // namespace diffeocert::verify
