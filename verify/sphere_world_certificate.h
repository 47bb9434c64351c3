// The sphere-world certificate (docs/sphere-worlds.md): X' = g^{-1}(Z),
// Z = B(c_0, R) \ (D_1 u ... u D_k). Beside today's minimum over the rings
// assigned to the exterior (verify/boundary_clearance.h, run on the safe set
// without the assigned holes), this proves, with rounding:
//   (2) the MAXIMUM of |g(x) - c_i| over each hole ring assigned to D_i is
//       < rho_i. On an enclosure piece g(x(t)) lies within `error` of the
//       affine c + s l, and |c + s l - c_i| is convex in s, so its maximum
//       over the piece is at a piece end: the bound is the larger end value
//       plus the error, rounded up. Relu maps: the exact sweep's pieces (the
//       pieces that could hold the maximum re-bounded with Jacobian products);
//       other maps (the shear map): bisection of Taylor pieces (branch and bound);
//   (3) the closed disks pairwise disjoint, inside the open ball, and the
//       ball's centre c_0 outside every closed disk (so c_0 is in Z and the
//       centre-preimage check is condition 4), with the rounding of every
//       distance and sum on its safe side.
// Every disk finds its hole by point-in-hole of its hole_world (exact
// predicates, geometry/safe_set.h).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify {

enum class Verdict;

// Where a disk's hole is: safe_set.polygons()[polygon].holes[hole].
struct HoleRef {
  int polygon = 0;
  int hole = 0;
  bool operator==(const HoleRef& o) const { return polygon == o.polygon && hole == o.hole; }
};

// The hole whose ring strictly contains `p`, if any.
std::optional<HoleRef> HoleContaining(const geometry::SafeSet& safe_set, const Eigen::Vector2d& p);

// One hole per disk, in the order of world.disks. Throws Error(kDataError)
// "<source>: sphere_world.disks[i]: hole_world (x, y) lies in no hole of the
// safe set" or "... lies in the same hole as disks[j]".
std::vector<HoleRef> AssignDisksToHoles(const geometry::SafeSet& safe_set, const SphereWorld& world,
                                        const std::string& source);

// The safe set with the given holes removed: its rings are the rings assigned
// to the exterior (the outer rings and the holes without a disk).
geometry::SafeSet ExteriorRings(const geometry::SafeSet& safe_set, const std::vector<HoleRef>& assigned);

// `auto`: one disk per hole, centre the mean of the images of the ring's
// vertices, hole_world a point strictly inside the hole (the centroid of an
// ear), radius 0 (the caller certifies it: the ring's certified maximum).
SphereWorld AutoSphereWorld(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                            const Normalization& normalization);

struct RingMaximumOptions {
  int chunks_per_edge = 8;
  int max_refinements = 200000;  // pieces re-bounded (relu) or bisected (other maps)
  double tolerance = 1e-12;      // stop at relative gap (upper - lower) / upper
};

// Rigorous bounds of M = max over the ring's points x of |g_exact(x) - center|:
// lower <= M <= upper, lower attained (as a proved lower bound) at the witness.
struct RingMaximum {
  double lower = 0;
  double upper = std::numeric_limits<double>::infinity();
  Eigen::Vector2d witness_world = Eigen::Vector2d::Zero();  // a boundary point of the ring
  double witness_value = 0;                                 // |g(x) - center| evaluated in double at witness_world
  int edge = -1;                                            // index into SafeSet::BoundaryEdges()
  double t = 0;
  int64_t pieces = 0, refinements = 0;
  double max_piece_error = 0;
  bool gap_closed = false;  // the tolerance (or the decision about `stop_below`) was reached
  double seconds = 0;
};

// The maximum over the edges `edge_indices` of safe_set.BoundaryEdges().
// `decide`: stop refining as soon as upper < decide or lower >= decide.
RingMaximum ProveRingMaximum(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                             const Normalization& normalization, const std::vector<int>& edge_indices,
                             const Eigen::Vector2d& center, const std::optional<double>& decide,
                             const RingMaximumOptions& options = {});

struct SphereWorldRequest {
  SphereWorld world;           // the disks (radius ignored when minimal_radii)
  bool auto_disks = false;     // the disks were made by AutoSphereWorld (recorded)
  bool minimal_radii = false;  // rho_i := the smallest certified (the ring's certified max, strictly above)
  std::string source;          // who gave the disks, for messages and the certificate
  RingMaximumOptions ring;
};

// The outcome of one condition: verdict and the sentence that says why.
struct ConditionResult {
  Verdict status;
  std::string detail;
};

struct SphereDiskResult {
  SphereWorldDisk disk;  // as certified (radius: the given one, or the smallest certified)
  HoleRef hole;
  RingMaximum ring;
  ConditionResult inside;    // (2)
  double ring_margin = 0;    // rho_i - ring.upper (> 0 when proved)
  double ball_margin = 0;    // R - (|c_i - c_0| + rho_i), rounded down (> 0 when proved)
  double center_margin = 0;  // |c_0 - c_i| - rho_i, rounded down
};

struct SphereWorldResult {
  std::vector<SphereDiskResult> disks;
  ConditionResult disjoint;  // (3): pairwise disjoint, inside the ball, c_0 outside every disk
  double min_gap = std::numeric_limits<double>::infinity();  // min over pairs of |c_i - c_j| - rho_i - rho_j, down
  Verdict status;                                            // (2) and (3) together
  std::string explanation;
  bool auto_disks = false;
  bool minimal_radii = false;
  std::string source;
};

// (3) alone, before any proof, for disks whose radii are given: overlapping
// disks, or (with a given R) a disk not inside the ball, are refused with
// Error(kDataError) naming the disks.
void RefuseInvalidDisks(const SphereWorld& world, const Eigen::Vector2d& center, const std::optional<double>& radius,
                        const std::string& source);

// Conditions (2) and (3) (condition (1) is the caller's clearance over
// ExteriorRings, (4) its centre-preimage check). `radius` is the R certified
// (given, or the exterior's proved lower bound).
SphereWorldResult ProveSphereWorld(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                   const Normalization& normalization, const SphereWorldRequest& request,
                                   const std::vector<HoleRef>& holes, const Eigen::Vector2d& center, double radius);

}  // namespace diffeocert::verify
