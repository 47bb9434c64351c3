#include "verify/certificate_parts.h"

#include "src/error.h"

namespace diffeocert::verify {

CertificatePart CertifyPart(const CertifyRequest& q, const EdgeShard& shard) {
  DC_THROW_UNLESS(q.map != nullptr && q.safe_set != nullptr);
  if (q.map->dim() != 2) ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(q.map->dim()));
  if (q.clearance.method != ClearanceMethod::kAuto && q.clearance.method != ClearanceMethod::kExact)
    ThrowUsageError(std::string("--shard needs the exact method (got --method ") + MethodName(q.clearance.method) + ")");
  if (q.clearance.full_search)
    ThrowUsageError("--shard runs the cross-check; the full search does not split by edge (drop --full-search)");
  CertificatePart part;
  part.center = CenterOf(q);
  const std::unique_ptr<MapEnclosure> enclosure = MapEnclosure::For(*q.map);
  part.clearance = BoundaryClearancePart(*enclosure, *q.safe_set, q.normalization, part.center, q.clearance, shard);
  part.center_check = CheckCenterPreimage(*enclosure, *q.safe_set, q.normalization, part.center, q.center_point_world);
  return part;
}

Certificate MergeCertificateParts(const CertifyRequest& q, const std::vector<CertificatePart>& parts,
                                  const MapEnclosure* enclosure) {
  DC_THROW_UNLESS(!parts.empty());
  std::vector<ClearancePart> clearance;
  clearance.reserve(parts.size());
  for (const CertificatePart& p : parts) clearance.push_back(p.clearance);
  return Conclude(q, enclosure, parts[0].center, MergeClearanceParts(clearance), parts[0].center_check);
}

}  // namespace diffeocert::verify
