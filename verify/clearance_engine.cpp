#include <diffeocert/verify/clearance_engine.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/rounding.h>
#include <diffeocert/verify/worst_case_search.h>

namespace diffeocert::verify {

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

namespace {

BoundaryWitness WitnessAt(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                          const std::vector<ModelSegment>& model_edges, const Eigen::Vector2d& center, int edge,
                          double t) {
  BoundaryWitness w;
  if (edge < 0) return w;
  w.edge = edge;
  w.t = t;
  w.x_world = edges[edge].a + t * (edges[edge].b - edges[edge].a);
  w.x_model = model_edges[edge].a + t * (model_edges[edge].b - model_edges[edge].a);
  w.value = (map.Evaluate(Eigen::VectorXd(w.x_model)) - center).norm();
  return w;
}

// A search point nearer to the centre than the proved lower bound allows
// means a bug in the proof (or the search): never report such a certificate.
void CheckAgainstProof(const MapEnclosure& enclosure, const ModelSegment& e, double t, double value, double lower,
                       const Eigen::Vector2d& center, const Eigen::Vector2d& x_world, const char* by) {
  if (!(value < lower)) return;  // the double value already agrees
  const PointBound p = enclosure.EnclosePoint(e.a + t * (e.b - e.a), e.input_error);
  const double sound_upper = RoundUp((p.value - center).norm() + p.error, 4);
  if (sound_upper < lower) {
    std::ostringstream m;
    m.precision(17);
    m << "cross-check contradicts the proof: " << by << " found the boundary point (" << x_world.x() << ", "
      << x_world.y() << ") within " << sound_upper << " of the centre, below the proved lower bound " << lower
      << " (please report this bug)";
    ThrowInternal(m.str());
  }
}

std::vector<ModelSegment> ModelEdges(const std::vector<geometry::BoundaryEdge>& edges, const Normalization& n) {
  std::vector<ModelSegment> out;
  out.reserve(edges.size());
  for (const auto& e : edges) out.push_back(ToModelSegment(e, n));
  return out;
}

}  // namespace

// ---------------------------------------------------------------- exact sweep: shards and their merge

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

// ---------------------------------------------------------------- the engines

namespace {

// Where the bounds of `best` leave the result (lower clamped at 0; the witness re-evaluated).
void SetBounds(const ClearanceProblem& p, const std::vector<geometry::BoundaryEdge>& edges,
               const std::vector<ModelSegment>& model_edges, const ClearanceBounds& best, ClearanceResult* r) {
  r->lower_bound = std::max(0.0, best.lower);
  r->upper_bound = best.upper;
  r->max_piece_error = best.max_error;
  r->witness = WitnessAt(p.enclosure.map(), edges, model_edges, p.center, best.edge, best.t);
}

// The rigorous upper bound of |g - c| at a search point (its double value is no bound).
double SoundUpperAt(const ClearanceProblem& p, const ModelSegment& e, double t) {
  const PointBound v = p.enclosure.EnclosePoint(e.a + t * (e.b - e.a), e.input_error);
  return RoundUp((v.value - p.center).norm() + v.error, 4);
}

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

std::unique_ptr<ClearanceEngine> MakeExactSweepClearanceEngine() {
  return std::make_unique<ExactSweepClearanceEngine>();
}
std::unique_ptr<ClearanceEngine> MakeBranchAndBoundClearanceEngine() {
  return std::make_unique<BranchAndBoundClearanceEngine>();
}
std::unique_ptr<ClearanceEngine> MakeSearchClearanceEngine() { return std::make_unique<SearchClearanceEngine>(); }

std::unique_ptr<ClearanceEngine> ChooseClearanceEngine(ClearanceMethod method, const MapEnclosure& enclosure) {
  if (method == ClearanceMethod::kAuto) {
    for (const ClearanceMethodEntry& e : ClearanceMethods()) {
      if (!e.make) continue;
      std::unique_ptr<ClearanceEngine> engine = e.make();
      if (engine->attributes().proves && engine->Supports(enclosure).supported) return engine;
    }
    ThrowUsageError("no clearance engine proves a bound for map kind '" + enclosure.map().kind() + "'");
  }
  const ClearanceMethodEntry& entry = ClearanceMethodEntryOf(method);
  DC_THROW_UNLESS(entry.make != nullptr);
  std::unique_ptr<ClearanceEngine> engine = entry.make();
  if (const EngineSupport s = engine->Supports(enclosure); !s.supported) ThrowUsageError(s.reason);
  return engine;
}

}  // namespace diffeocert::verify
