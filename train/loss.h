// The training loss and its gradient (paper, "Loss Function"), plus the two
// optional terms of this project:
//
//   L = safe_weight * mean_safe max(V_i - c_i, 0)^2 + unsafe_weight * mean_unsafe max(c_j - V_j, 0)^2
//     + distortion_weight * P_distortion + demo_weight * L_demo
//
// with V(x) = |g(x) - g(x*)|^2 / (2n), c_i the safe samples' cost-to-go mapped
// from [min, max] to [0, 1] (to the power label_power), c_j = 1 + delta for
// unsafe samples; P_distortion and L_demo as TrainConfig describes them. The
// last two differentiate G(x) by reverse mode through forward tangents.
//
// With config.sphere_world (train/sphere_world_training.h) the hinge terms
// get the disks D_h = B(g(p_h), rho_h) of the holes: an unsafe sample of hole
// h costs weight * max(|g(x) - c_h| - (rho_h - m), 0)^2 instead of the ball's
// hinge, a safe sample adds sum_h max(rho_h + m - |g(x) - c_h|, 0)^2, and
// every batch adds weight * P_disks,
//   P_disks = sum_{h<k} max(r_h + r_k + m - |c_h - c_k|, 0)^2
//           + sum_h max(|c_h - g(x*)| + r_h + m - sqrt(2n), 0)^2 + max(r_h + m - |c_h - g(x*)|, 0)^2
// (disjoint closures inside the training ball V < 1, the goal's image
// outside them), with the radii the model will record (PreparedData::
// probe_points): r_h = max(rho_h, max_probes(h) |g(x) - c_h| + m). With rho_h
// alone the penalty was blind to a ring that outgrows its disk: TrainedDisks
// then grew the disks, and grown disks overlapped (docs/own-map.md).
//
// Sums are taken over fixed chunks of columns in a fixed order, so the result
// does not depend on the number of threads.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/train/bilipnet_gradient.h>
#include <diffeocert/train/config.h>
#include <diffeocert/train/sphere_world_training.h>

namespace diffeocert::train {

struct LabelScaling {
  double cost_min = 0, cost_max = 1;  // finite safe costs (world units) mapped to [0, 1]
  double unsafe_label = 2;            // 1 + delta
};

// Training data in model coordinates with normalised labels and the per-sample
// weights that make a batch mean an unbiased estimate of
// safe_weight * mean_safe + unsafe_weight * mean_unsafe.
struct PreparedData {
  Eigen::MatrixXd x;  // 2 x N model coordinates
  Eigen::VectorXd c;  // labels
  Eigen::VectorXd w;  // weights
  std::vector<char> safe;
  std::vector<int> safe_index;        // columns of the safe samples
  std::vector<int> distortion_index;  // the distortion penalty's points (config.distortion_points)
  Eigen::VectorXd goal;               // model coordinates
  LabelScaling scaling;
  int n_safe = 0, n_unsafe = 0;
  // Sphere world (empty unless config.sphere_world.enabled): the holes' inner
  // points (model coordinates, 2 x k), their radii, and per sample the hole it
  // belongs to (-1: none; unsafe samples only).
  Eigen::MatrixXd disk_points;
  Eigen::VectorXd disk_radius;
  std::vector<int> disk;
  double disk_margin = 0, disk_weight = 0, ball_radius = 0;
  // Ring probes (model coordinates, 2 x P): every hole ring's vertices and
  // edge midpoints, probe_disk[j] the disk of column j's hole. P_disks takes
  // its disks' radii as TrainedDisks will record them: rho_h grown to the
  // probes' max |g - c_h| + margin.
  Eigen::MatrixXd probe_points;
  std::vector<int> probe_disk;
  // sphere_world.disk_penalty "recorded": the probes above, and P_disks keeps
  // g(x*) out of every disk; "planned": no probes, no goal term.
  bool disks_as_recorded = false;
  SphereWorldPlan sphere_plan;
  bool sphere_world() const { return disk_radius.size() > 0; }
};
// Throws Error(kDataError) naming data.source for data that cannot be trained
// on. config.sphere_world needs `set` (Error(kUsage) without it).
PreparedData PrepareData(const TrainConfig& config, const LabelledData& data, const geometry::SafeSet* set = nullptr);

// Demonstrations (model coordinates): start x, goal x*, and the unit
// direction u of the shortest path from x to x* at x.
struct Demonstrations {
  Eigen::MatrixXd start, goal, direction;  // 2 x K each
  int size() const { return static_cast<int>(start.cols()); }
};
// Goals: config.goal_world and demo_goals - 1 uniform samples of the set;
// demo_points starts per goal, uniform inside, at least 0.5 m from the goal.
// Deterministic for config.data.seed.
Demonstrations MakeDemonstrations(const TrainConfig& config, const geometry::SafeSet& set);

// One optimisation step's samples: columns of PreparedData (the hinge loss
// and the distortion penalty), demonstration indices.
struct BatchIndices {
  const int* loss = nullptr;
  int loss_count = 0;
  const int* distortion = nullptr;
  int distortion_count = 0;
  const int* demo = nullptr;
  int demo_count = 0;
  // The share of sphere_world.weight the disks' penalty P_disks gets in this
  // step (the trainer's ramp, SphereWorldOptions::penalty_ramp_epochs).
  double disks_share = 1.0;
};

// The share of sphere_world.weight P_disks gets at step `step` (from 0) of
// epoch `epoch` (from 1): rising linearly over the first `ramp_epochs` epochs,
// 1 after them and without a ramp.
double DiskPenaltyShare(int ramp_epochs, int epoch, int step, int steps_per_epoch);

struct LossTerms {
  double loss = 0;              // the weighted total
  double safe = 0, unsafe = 0;  // weighted hinge terms (their sum is the paper's L)
  double distortion = 0;        // P_distortion (unweighted)
  double demo = 0;              // L_demo (unweighted)
  double disks = 0;             // weight * P_disks (sphere world)
  int safe_violations = 0;      // safe samples with V > c_i (or inside a disk)
  int unsafe_violations = 0;    // unsafe samples with V < 1 (inside the c_bar level; a hole's: outside its disk)
};

// Loss of one batch and, if grad is not null, its gradient w.r.t. the weights
// of `net` (the goal's image included). Terms with weight 0 or no indices are
// skipped. `demos` may be null when batch.demo_count == 0.
LossTerms LossAndGradient(const DifferentiableBiLipNet& net, const TrainConfig& config, const PreparedData& data,
                          const Demonstrations* demos, const BatchIndices& batch, WeightGradient* grad, bool parallel);

// The distortion penalty alone at model points x (2 x K), with its gradient
// added to *grad (if not null): exposed for tests and monitoring.
double DistortionPenalty(const DifferentiableBiLipNet& net, const Eigen::MatrixXd& x, double target,
                         WeightGradient* grad, bool parallel);
// The demonstration loss alone over all of `demos`.
double DemonstrationLoss(const DifferentiableBiLipNet& net, const Demonstrations& demos, WeightGradient* grad,
                         bool parallel);

// Singular values of a 2 x 2 matrix [[a, b], [c, d]] (closed form).
void SingularValues2x2(double a, double b, double c, double d, double* s_max, double* s_min);

}  // namespace diffeocert::train
