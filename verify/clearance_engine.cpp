#include <diffeocert/verify/clearance_engine.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#include <string>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engine_internal.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace clearance_internal {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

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

}  // namespace clearance_internal

// The engines themselves: exact_sweep_clearance_engine.cpp,
// branch_and_bound_clearance_engine.cpp, search_clearance_engine.cpp.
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
