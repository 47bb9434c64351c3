// What the clearance engines' files (verify/*_clearance_engine.cpp) share:
// the witness at a point of the boundary, the check of a search point against
// the proof, the edges in model coordinates. Not installed.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/clearance_engine.h>
#include <diffeocert/verify/clearance_engines.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify::clearance_internal {

double Seconds(std::chrono::steady_clock::time_point start);

// The boundary point at (edge, t) with |g - c| evaluated in double; none for edge < 0.
BoundaryWitness WitnessAt(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                          const std::vector<ModelSegment>& model_edges, const Eigen::Vector2d& center, int edge,
                          double t);

// A search point nearer to the centre than the proved lower bound allows
// means a bug in the proof (or the search): never report such a certificate.
void CheckAgainstProof(const MapEnclosure& enclosure, const ModelSegment& e, double t, double value, double lower,
                       const Eigen::Vector2d& center, const Eigen::Vector2d& x_world, const char* by);

std::vector<ModelSegment> ModelEdges(const std::vector<geometry::BoundaryEdge>& edges, const Normalization& n);

// Where the bounds of `best` leave the result (lower clamped at 0; the witness re-evaluated).
void SetBounds(const ClearanceProblem& p, const std::vector<geometry::BoundaryEdge>& edges,
               const std::vector<ModelSegment>& model_edges, const ClearanceBounds& best, ClearanceResult* r);

// The rigorous upper bound of |g - c| at a search point (its double value is no bound).
double SoundUpperAt(const ClearanceProblem& p, const ModelSegment& e, double t);

}  // namespace diffeocert::verify::clearance_internal
