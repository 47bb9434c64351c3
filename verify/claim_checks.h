// Re-derivations of what a certificate claims, for the commands that take
// claims from files (`merge` of partial certificates, docs/trust-model.md):
// every bound the certificate reports is compared with its own witness,
// re-evaluated with the model, and with its counterpart (a lower bound above
// an attained value, an upper bound below one, a kappa upper bound below its
// lower bound, a velocity bound below the attained speed), and every region
// tile's aggregates with its own records. An honest certificate never fails
// these: a problem is reported only with a margin (kClaimRelativeTolerance)
// far above the evaluation's rounding (~1e-13 relative on the shipped models).
#pragma once

#include <optional>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/clearance_engines.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {

inline constexpr double kClaimRelativeTolerance = 1e-7;

struct ClaimProblem {
  std::string field;  // the certificate's (or the tile's) JSON path
  std::string what;   // one line: the claimed value and what the model gives
};

// The boundary clearance's witness (|g - c| re-evaluated with the rounding
// bounded, on the safe set's boundary), the local constants' witnesses and
// counterparts. `enclosure` is the map's.
std::optional<ClaimProblem> RecheckCertificateClaims(const DiffeoMap& map, const MapEnclosure& enclosure,
                                                     const geometry::SafeSet& safe_set,
                                                     const Normalization& normalization, const Certificate& c);

// The boundary clearance alone (before the rest of a merge runs on its radius).
std::optional<ClaimProblem> RecheckClearanceClaims(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                   const Normalization& normalization, const Eigen::Vector2d& center,
                                                   const ClearanceResult& clearance);

// A part's exact sweep taken from a file (a merge on a boundary too long to
// recompute every share): `edge_lower` holds one value per edge of the
// shard's label out of `edges` (so the parts of one split account for every
// edge exactly once: a dropped shard relabelled 1/1 lacks the others'), each
// at most |g - c| at its edge's start, re-evaluated with the rounding bounded,
// and their minimum is pass 1's lower bound. One point per edge: linear in the
// boundary. `field` is relative to the part ("clearance.sweep.edge_lower[3]").
std::optional<ClaimProblem> RecheckSweepEdges(const MapEnclosure& enclosure,
                                              const std::vector<geometry::BoundaryEdge>& edges,
                                              const Normalization& normalization, const Eigen::Vector2d& center,
                                              const ExactSweepPart& part);

// One tile of the local constants (from a partial certificate): each record's
// proved sigma bounds against the Jacobian re-evaluated inside its cell, and
// the tile's aggregates against its records. `field` is relative to the tile
// ("bounds", "min_sigma_min[0].sigma", ...).
std::optional<ClaimProblem> RecheckRegionTile(const DiffeoMap& map, const RegionTile& tile);

}  // namespace diffeocert::verify
