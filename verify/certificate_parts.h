// `certify --shard K/N`: the gate's work split by boundary edge. Each shard
// proves its share (CertifyPart); MergeCertificateParts combines every shard
// of the split into the certificate a single run gives (same bounds, witness,
// counts and verdict; timings apart). The checks that need the certified
// radius (coverage, local constants, data) run once, in the merge.
#pragma once

#include <vector>

#include "verify/boundary_clearance.h"
#include "verify/certificate.h"
#include "verify/edge_shard.h"

namespace diffeocert::verify {

struct CertificatePart {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  CenterCheck center_check;  // computed by every shard (cheap); the merge checks they agree
  ClearancePart clearance;
};

// Throws Error(kUsage) for maps without the exact method (the only one that splits by edge).
CertificatePart CertifyPart(const CertifyRequest& request, const EdgeShard& shard);

// `parts` are shards 1..N of one split of `request` (the caller checks that
// they are: same inputs, disjoint, complete). request.map and request.safe_set
// are needed only when the verdict is certified and coverage or the local
// constants are asked for, or for data (then `enclosure` too); null otherwise.
Certificate MergeCertificateParts(const CertifyRequest& request, const std::vector<CertificatePart>& parts,
                                  const MapEnclosure* enclosure);

}  // namespace diffeocert::verify
