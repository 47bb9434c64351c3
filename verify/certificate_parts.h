// `certify --shard K/N`: the gate's work split by boundary edge, and the
// local constants' region enumeration by tile. Each shard proves its share
// (CertifyPart); MergeCertificateParts combines every shard of the split into
// the certificate a single run gives (same bounds, witness, counts and
// verdict; timings apart). Coverage and data run once, in the merge.
//
// The tiles need the certified radius: with a given radius every shard
// enumerates its tiles at it; with `--radius max` on a safe set of at most
// kMaxEdgesForWholeBoundaryInEveryShard edges every shard proves the whole
// boundary (its own edges and the others', as their shards do, so that it
// finds the radius the merge will) and then enumerates its tiles: there the
// boundary proof costs a small part of the enumeration (tv_paper_size on the
// corridor: 0.5 s against 17 s). The merge enumerates every tile no part
// brought; the certificate is the same either way.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {

inline constexpr int64_t kMaxEdgesForWholeBoundaryInEveryShard = 256;

// A shard's tiles of the local constants' region enumeration.
struct LocalConstantTiles {
  double radius = 0;  // X' = g^{-1}(B(center, radius)) they were enumerated for
  int tiles_total = 0;
  std::vector<RegionTile> tiles;  // this shard's, by index
};

struct CertificatePart {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  CenterCheck center_check;  // computed by every shard (cheap); the merge checks they agree
  ClearancePart clearance;
  // When the local constants are asked for (relu BiLipNets) and the shard
  // could tell they will be computed (a positive radius, the centre's preimage
  // inside, and with --radius max the boundary certified; see above).
  std::optional<LocalConstantTiles> local_constants;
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
