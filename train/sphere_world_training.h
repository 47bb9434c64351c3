// Training onto a sphere world (TrainConfig::sphere_world; docs/sphere-worlds.md):
// which disk each hole gets, which training samples belong to which hole,
// the disks a trained model records (metadata "sphere_world", read by
// `certify` and `plan`), and a sampled check of the result.
//
// The disks: every hole h of the safe set gets D_h = B(c_h, rho_h) with
//  - c_h = g(hole_world_h): the image of a point strictly inside the hole
//    (RingInteriorPoint), so the centre moves with the map while it learns and
//    the trainer never has to guess where the map will put the hole;
//  - rho_h fixed before training: at most radius_scale * sqrt(2n) *
//    sqrt(area(h) / area(outer ring)) (the disk takes the share of the
//    training ball |z - g(x*)| < sqrt(2n) that the hole takes of the room),
//    and at most what the cost-to-go labels leave room for across the hole
//    (LabelGeometry): a larger disk would swallow the safe samples behind it.
// Disjointness, containment (the certificate's condition 3) and the goal's
// image outside every disk (condition 4) are kept by a penalty with the same
// margin on the disks as they will be recorded (rho_h grown to the ring's
// reach, train/loss.h); the trained disks are checked by sampling and proved
// by `certify`.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>
#include <diffeocert/train/config.h>

namespace diffeocert::train {

// A point strictly inside the simple polygon `ring` (any orientation), far
// from its edges: of the midpoints of the scanline intervals inside the ring
// (one scanline between each pair of consecutive vertex heights), the one
// with the largest clearance, confirmed by the exact point-in-polygon
// predicate. Unlike a centroid it is inside for non-convex rings (an L, a U).
// Throws Error(kDataError) naming `what` if no candidate is confirmed inside.
geometry::Point2 RingInteriorPoint(const std::vector<geometry::Point2>& ring, const std::string& what);

struct HoleDisk {
  int polygon = 0, hole = 0;  // SafeSet::polygons()[polygon].holes[hole]
  geometry::Point2 hole_world = geometry::Point2::Zero();
  double radius = 0;  // rho_h, z-space
  double area = 0;    // of the hole, world units^2
};

struct SphereWorldPlan {
  std::vector<HoleDisk> holes;
  std::vector<geometry::SafeSet> hole_regions;  // each hole as a polygon of its own (point-in-hole)
  double ball_radius = 2;                       // sqrt(2n): the level V = 1 the safe samples are trained inside
  double margin = 0, weight = 0;
};

// The cost-to-go labels' scale: safe samples are trained to |g(x) - g(x*)|
// <= sqrt(2n) c(x)^(1/2) with c = ((d - cost_min) / span)^label_power, d the
// geodesic distance to the goal; across a hole that bound leaves the map
// sqrt(2n) dc^(1/2)/dd z-units per metre (radially), which bounds a disk
// that the safe samples behind the hole can clear.
struct LabelGeometry {
  geometry::Point2 goal = geometry::Point2::Zero();
  double cost_min = 0, cost_max = 1, label_power = 1;
};

// Throws Error(kDataError) for a set without holes and for a margin that is
// not below every radius (one line naming the field and the hole). With
// `labels`, each radius is the smaller of the equal-area radius and
// radius_scale * (the labels' z-units per metre at the hole's ring, from the
// mean geodesic distance of its vertices) * (the ring's reach: its largest
// distance from hole_world). The reach, not sqrt(area / pi): a disk must hold
// the whole ring, and a long thin hole (a 1 x 7 m shelf: reach 3.54 m,
// sqrt(area / pi) 1.49 m) never fitted the smaller disk, which the trained
// model then grew into its neighbours (docs/own-map.md).
SphereWorldPlan PlanSphereWorld(const SphereWorldOptions& options, const geometry::SafeSet& set,
                                const LabelGeometry* labels = nullptr);

// Per column of `world_points` (2 x N): the index into plan.holes of the hole
// whose closed region contains it (its ring included, to a relative 1e-9 for
// boundary samples computed in floating point), or -1.
std::vector<int> AssignToHoles(const SphereWorldPlan& plan, const Eigen::MatrixXd& world_points);

// The disks a trained model records, evaluated by the float32 weights the
// file stores: centres g(hole_world); radii the training radius, grown to
// the ring's sampled maximum |g - c| plus the margin where the ring's image
// reaches beyond rho - margin (sampled every 1/4000 of the set's extent; the
// hinge loss leaves a ring's corners a little outside; certify proves or
// refutes the recorded disks).
SphereWorld TrainedDisks(const BiLipNetParams& params, const Normalization& normalization, const SphereWorldPlan& plan,
                         const geometry::SafeSet& set);

// The smallest gap between two disks of `world`: min over pairs of
// |c_i - c_j| - rho_i - rho_j (+inf for fewer than two disks).
double MinDiskGap(const SphereWorld& world);

// How far the disks of `world` are from overlapping each other (MinDiskGap)
// and from the training ball B(goal_image, ball_radius): min over disks of
// ball_radius - |c_i - goal_image| - rho_i.
struct DiskGaps {
  double min_gap = 0, ball_room = 0;
};
DiskGaps MeasureDiskGaps(const SphereWorld& world, const Eigen::Vector2d& goal_image, double ball_radius);

// Dense sampling of a model against a sphere world (not a proof: `certify`
// proves). Rings are sampled every `spacing` world units (vertices included);
// a hole ring goes with the disk whose hole_world it contains, the outer
// rings and unassigned holes with the ball's exterior.
struct SphereWorldSample {
  geometry::Point2 goal_image = geometry::Point2::Zero();  // c_0 = g(goal)
  double outer_min = 0;  // min |g - c_0| over the rings assigned to the exterior: the sampled R
  struct Disk {
    double radius = 0, ring_max = 0;  // rho_i and max |g - c_i| over its ring
    double margin() const { return radius - ring_max; }
    double extent = 0;  // |c_i - c_0| + rho_i
  };
  std::vector<Disk> disks;
  double ball_margin = 0;    // outer_min - max extent (> 0: every disk inside the sampled ball)
  double min_gap = 0;        // min over pairs |c_i - c_j| - rho_i - rho_j (+inf for fewer than 2)
  int unassigned_holes = 0;  // holes whose ring no disk claims
  int ring_points = 0;
  // Grid points of the safe set (step `grid_step`) mapping into Z (R = outer_min),
  // and into the single ball B(c_0, min over every ring), as fractions.
  double coverage = 0, coverage_single_ball = 0;
  int grid_points = 0;
};
SphereWorldSample SampleSphereWorld(const DiffeoMap& map, const geometry::SafeSet& set,
                                    const Normalization& normalization, const geometry::Point2& goal_world,
                                    const SphereWorld& world, double spacing, double grid_step);

}  // namespace diffeocert::train
