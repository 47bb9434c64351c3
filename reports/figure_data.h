// Data for the report's figures, computed with the map at certify time and
// stored under the certificate's "figures" key (no claims, drawing only), so
// that `diffeocert report` can redraw every figure from the JSON alone:
//
//   boundary_image_z    the image g(boundary of X_safe) in z-space, one curve per ring
//   clearance_profile   |g(x) - c| along the boundary's arc length, with the witness
//   trajectories        planner paths x(t) = g^{-1}(z(t)), z straight from starts on
//                       the ball to the training goal and to extra (unseen) goals
//   ball_preimage_world g^{-1}(boundary of B(c, r)) when coverage did not draw X'
//   leak                on a violated run: grid cells of g^{-1}(B(c, r)) outside
//                       X_safe, and the stretches of boundary inside the ball
//   sphere_world        with disks (docs/sphere-worlds.md): which ring of
//                       boundary_image_z each disk's hole is, the sampled maximum
//                       of |g(x) - c_i| over it, and g^{-1}(boundary of D_i), the
//                       holes of X' = g^{-1}(Z); the trajectories then follow the
//                       shortest z-paths among the disks (planner/sphere_world_paths.h)
//                       instead of straight z-lines, which may cross a disk
//
// Numbers are rounded to 7 significant digits: these are pictures, and the
// proofs' exact numbers stay in "properties".
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>
#include <diffeocert/verify/sphere_world_certificate.h>

namespace diffeocert::reports {

struct FigureDataOptions {
  int boundary_samples = 2048;  // over the whole boundary, by arc length (every vertex kept)
  int trajectory_starts = 6;    // starts g^{-1}(c + start_fraction r (cos, sin)) at even angles
  double start_fraction = 0.9;
  int trajectory_samples = 60;        // initial points per trajectory, evenly spaced in z
  int max_trajectory_samples = 1500;  // after refining where consecutive world points are far apart
  int ball_preimage_points = 1024;    // initial points of g^{-1}(boundary of the ball), refined where long
  int leak_grid = 180;                // cells along the longer side of the leak raster
  int max_leak_cells = 40000;
};

struct FigureInputs {
  const DiffeoMap* map = nullptr;
  const geometry::SafeSet* safe_set = nullptr;
  Normalization normalization;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // z-space
  double radius = 0;
  std::optional<Eigen::Vector2d> training_goal_world;  // the centre point, when given
  std::vector<Eigen::Vector2d> extra_goals_world;      // e.g. the corridor's unseen goal (3, -1)
  std::optional<Eigen::Vector2d> witness_world;
  int witness_edge = -1;  // index into SafeSet::BoundaryEdges()
  double witness_t = 0;
  double lambda = 1.0;
  bool draw_ball_preimage = false;  // true when the certificate has no X' curve (no coverage)
  bool violated = false;            // draw the leak
  // The sphere world's disks as certified and the hole each is assigned to
  // (same order); empty for a single ball, and then the data is as before.
  SphereWorld sphere_world;
  std::vector<verify::HoleRef> sphere_holes;
};

// An object whose keys go under the certificate's "figures".
nlohmann::json ComputeFigureData(const FigureInputs& in, const FigureDataOptions& options = {});

}  // namespace diffeocert::reports
