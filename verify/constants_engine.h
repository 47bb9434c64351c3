// The seam of the local-constants engines (S3-S6), beside the clearance
// engines' (verify/clearance_engine.h): each engine says whether it can
// handle a map's enclosure (and why not) and proves the map-specific part of
// the local constants; CertifyLocalConstants (verify/local_constants.h)
// chooses one from the registry (verify/methods.h), runs it, then derives
// what every map shares (the velocity's worst pair, kappa, the barrier).
//
//   region-enumeration  relu BiLipNets: exact linear-region enumeration over
//                       conv(X_safe) (verify/region_enumeration.h), splits by tile.
//   branch-and-bound    the shear map: branch-and-bound over x1 with Taylor
//                       enclosures of phi' (closed-form singular values, det G = 1).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/methods.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {

struct ConstantsEngineAttributes {
  bool splits_by_tile = false;  // EnumerateTiles proves a shard's share (certify --shard)
};

// X' = g^{-1}(B(center, radius)) within conv(safe_set), model z-space.
struct ConstantsProblem {
  const MapEnclosure& enclosure;
  const geometry::SafeSet& safe_set;
  const Normalization& normalization;
  Eigen::Vector2d center;
  double radius;
};

// Where the worst velocity pair is searched (model units).
struct VelocityPairCandidate {
  using InverseJacobian =
      std::function<void(const Eigen::Vector2d& z, Eigen::Matrix2d* Ginv, Eigen::Matrix2d* dGinv_dz1)>;
  Eigen::Matrix2d G = Eigen::Matrix2d::Zero();  // relu: the region's Jacobian
  std::vector<Eigen::Vector2d> image;           // the region's image polygon (a point for the shear map)
  InverseJacobian ginv;                         // where G varies: G^{-1}(z) for the start grid and Ipopt
  bool constant_jacobian = false;               // G is constant on the region (WorstPairOfLinearRegion)
};

struct ConstantsEngineResult {
  // method, proved, regions, the sigma brackets with their witnesses,
  // velocity.upper_bound, max_pushforward_residual, coverage and the
  // engine's details; CertifyLocalConstants fills in the rest.
  LocalConstantsResult constants;
  std::vector<VelocityPairCandidate> pair_candidates;
};

class ConstantsEngine {
 public:
  virtual ~ConstantsEngine() = default;
  virtual LocalConstantsMethod method() const = 0;
  virtual ConstantsEngineAttributes attributes() const = 0;
  // Whether the engine handles `enclosure` (its map); the one-line reason when not.
  virtual EngineSupport Supports(const MapEnclosure& enclosure) const = 0;
  // The members below require Supports(problem.enclosure) and validated options.
  virtual ConstantsEngineResult Run(const ConstantsProblem& problem, const LocalConstantsOptions& options) const = 0;
  // ProveBallPreimageArea's bracket (verify/local_constants.h).
  virtual std::optional<ProvedCoverage> ProveBallPreimageArea(const ConstantsProblem& problem,
                                                              const LocalConstantsOptions& options) const = 0;
  // A shard's share of Run's work (attributes().splits_by_tile only).
  virtual std::vector<RegionTile> EnumerateTiles(const ConstantsProblem& problem, const LocalConstantsOptions& options,
                                                 const EdgeShard& shard, int* tiles_total) const;
};

// The factories of the registry's rows (verify/methods.cpp): the engine for `enclosure`.
std::unique_ptr<ConstantsEngine> MakeRegionEnumerationConstantsEngine(const MapEnclosure& enclosure);
std::unique_ptr<ConstantsEngine> MakeShearConstantsEngine(const MapEnclosure& enclosure);

// The first engine of the registry that supports `enclosure`; null when none
// does, with the reason in *why_not.
std::unique_ptr<ConstantsEngine> FindConstantsEngine(const MapEnclosure& enclosure, std::string* why_not = nullptr);

}  // namespace diffeocert::verify
