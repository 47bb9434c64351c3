// The exact-relu-sweep clearance engine (verify/clearance_engine.h) and its
// shards: RunExactSweep (exact_sweep_engine.cpp) with the cross-check or the
// full search beside it.
#include <diffeocert/verify/clearance_engine.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engine_internal.h>
#include <diffeocert/verify/rounding.h>
#include <diffeocert/verify/worst_case_search.h>

namespace diffeocert::verify {

using clearance_internal::CheckAgainstProof;
using clearance_internal::ModelEdges;
using clearance_internal::Seconds;
using clearance_internal::WitnessAt;

ClearancePart BoundaryClearancePart(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                    const ClearanceOptions& options, const EdgeShard& shard) {
  ThrowUnlessValid(options);
  ThrowUnlessValid(shard);
  const DiffeoMap& map = enclosure.map();
  DC_THROW_UNLESS(map.dim() == 2);
  if (!enclosure.exact_pieces())
    ThrowUsageError("sharding needs the exact method (relu BiLipNets); '" + map.kind() + "' has none");
  const auto start = std::chrono::steady_clock::now();
  const std::vector<geometry::BoundaryEdge> edges = safe_set.BoundaryEdges();
  const std::vector<ModelSegment> model_edges = ModelEdges(edges, normalization);
  ClearancePart part;
  part.shard = shard;
  part.edges = static_cast<int64_t>(edges.size());
  part.exact = options.exact;
  if (!part.exact.progress) part.exact.progress = options.progress;
  part.sweep = RunExactSweepPart(enclosure, model_edges, center, part.exact, shard);
  part.pass1_witness = WitnessAt(map, edges, model_edges, center, part.sweep.pass1.edge, part.sweep.pass1.t);
  // The shard on its own: the lower bound over its edges (for the
  // cross-check) and the witness a merge picks if the worst case is here.
  ExactSweepDetails own;
  const ClearanceBounds mine = MergeExactSweep({part.sweep}, options.exact, &own);
  part.final_witness = WitnessAt(map, edges, model_edges, center, mine.edge, mine.t);
  // The samples run in every shard (also one whose pieces the sweep's cutoff
  // all stopped early, which has no witness piece): their sum is the single run's.
  if (options.run_search && part.sweep.pieces + part.sweep.cut_pieces > 0) {
    if (options.progress) options.progress({"worst-case cross-check", 0, 0, NAN, NAN});
    const auto search_start = std::chrono::steady_clock::now();
    part.cross_check = true;
    part.samples = SampleEdges(map, edges, normalization, center, options.search, shard);
    const auto world = [&](int e, double t) { return Eigen::Vector2d(edges[e].a + t * (edges[e].b - edges[e].a)); };
    if (mine.edge >= 0) {
      part.refinement = CheckWitnessPiece(map, edges, normalization, center, mine.edge, mine.piece_lo, mine.piece_hi,
                                          mine.t, options.search);
      part.refinement_world = world(mine.edge, part.refinement.t);
      CheckAgainstProof(enclosure, model_edges[mine.edge], part.refinement.t, part.refinement.value, mine.lower, center,
                        part.refinement_world, part.refinement.ipopt ? "ipopt" : "the witness piece's points");
    }
    if (part.samples.edge >= 0) {
      part.sample_world = world(part.samples.edge, part.samples.t);
      CheckAgainstProof(enclosure, model_edges[part.samples.edge], part.samples.t, part.samples.value, mine.lower,
                        center, part.sample_world, "sampling");
    }
    part.search_seconds = Seconds(search_start);
  }
  part.seconds = Seconds(start);
  return part;
}

ClearanceResult MergeClearanceParts(const std::vector<ClearancePart>& parts) {
  DC_THROW_UNLESS(!parts.empty());
  const ExactSweepOptions& exact = parts[0].exact;
  std::vector<ExactSweepPart> sweeps;
  sweeps.reserve(parts.size());
  for (const ClearancePart& p : parts) sweeps.push_back(p.sweep);
  ClearanceResult r;
  r.method = ClearanceMethod::kExact;
  r.edges = parts[0].edges;
  const ClearanceBounds best = MergeExactSweep(sweeps, exact, &r.exact_sweep.emplace());
  r.proved = true;
  r.gap_closed = true;
  r.lower_bound = std::max(0.0, best.lower);
  r.upper_bound = best.upper;
  r.max_piece_error = best.max_error;
  // The shard that holds the worst case has it as its own final witness.
  const ClearancePart* owner = nullptr;
  for (const ClearancePart& p : parts)
    if (p.final_witness.edge == best.edge && p.final_witness.t == best.t) owner = &p;
  if (!owner) ThrowInternal("merge: no shard holds the worst case (edge " + std::to_string(best.edge) + ")");
  r.witness = owner->final_witness;
  r.worst_case_by = WorstCaseSource::kExactSweep;
  for (const ClearancePart& p : parts) r.seconds += p.seconds;
  if (owner->cross_check) {
    SearchResult s;
    s.role = SearchRole::kCrossCheck;
    EdgeSampling sampled;
    Eigen::Vector2d sample_world = Eigen::Vector2d::Zero();
    for (const ClearancePart& p : parts) {
      s.samples += p.samples.samples;
      s.seconds += p.search_seconds;
      const EdgeSampling& q = p.samples;
      if (q.edge >= 0 &&
          (q.value < sampled.value ||
           (q.value == sampled.value && std::make_pair(q.edge, q.t) < std::make_pair(sampled.edge, sampled.t)))) {
        sampled = q;
        sample_world = p.sample_world;
      }
    }
    s.evaluations = s.samples + owner->refinement.evaluations;
    if (owner->refinement.value < sampled.value) {
      s.value = owner->refinement.value;
      s.edge = r.witness.edge;
      s.t = owner->refinement.t;
      s.x_world = owner->refinement_world;
      s.found_by = owner->refinement.ipopt ? WorstCaseSource::kIpopt : WorstCaseSource::kSampling;
    } else {
      s.value = sampled.value;
      s.edge = sampled.edge;
      s.t = sampled.t;
      s.x_world = sample_world;
      s.found_by = WorstCaseSource::kSampling;
    }
    // Sampling is independent of the proof: if it found the same worst case
    // (to 1e-9), credit it; the witness piece's points (and Ipopt) start from
    // the proof's witness: never.
    if (sampled.value <= r.witness.value * (1 + 1e-9)) {
      r.worst_case_by = WorstCaseSource::kSampling;
      r.worst_case_confirmed = true;
    }
    r.evaluations = s.evaluations;
    r.search = s;
  }
  return r;
}

namespace {

class ExactSweepClearanceEngine final : public ClearanceEngine {
 public:
  ClearanceMethod method() const override { return ClearanceMethod::kExact; }
  ClearanceEngineAttributes attributes() const override { return {true, true}; }
  EngineSupport Supports(const MapEnclosure& enclosure) const override {
    if (enclosure.exact_pieces()) return EngineSupport::Yes();
    return EngineSupport::No("--method exact needs a piecewise-affine (relu) map; '" + enclosure.map().kind() +
                             "' is smooth: use branch-and-bound");
  }
  // One whole shard, merged: a split gives the same result.
  ClearanceResult Run(const ClearanceProblem& p, const ClearanceOptions& options) const override {
    if (!options.full_search)
      return MergeClearanceParts(
          {BoundaryClearancePart(p.enclosure, p.safe_set, p.normalization, p.center, options, EdgeShard{})});
    ClearanceOptions proof_only = options;
    proof_only.run_search = false;
    ClearanceResult r = MergeClearanceParts(
        {BoundaryClearancePart(p.enclosure, p.safe_set, p.normalization, p.center, proof_only, EdgeShard{})});
    // The full NLopt/Ipopt search beside the sweep, on request, instead of the cross-check.
    const auto start = std::chrono::steady_clock::now();
    const std::vector<geometry::BoundaryEdge> edges = p.safe_set.BoundaryEdges();
    r.search = SearchBoundaryMinimum(p.enclosure.map(), edges, p.normalization, p.center, options.search);
    r.search->role = SearchRole::kFull;
    r.evaluations = r.search->evaluations;
    const auto& s = *r.search;
    CheckAgainstProof(p.enclosure, ToModelSegment(edges[s.edge], p.normalization), s.t, s.value, r.lower_bound,
                      p.center, s.x_world, SourceName(s.found_by));
    if (s.value <= r.witness.value * (1 + 1e-9)) {
      r.worst_case_by = s.found_by;
      r.worst_case_confirmed = true;
    }
    r.seconds += Seconds(start);
    return r;
  }
};

}  // namespace

std::unique_ptr<ClearanceEngine> MakeExactSweepClearanceEngine() {
  return std::make_unique<ExactSweepClearanceEngine>();
}

}  // namespace diffeocert::verify
