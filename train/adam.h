// The optimiser: Adam (bias-corrected, epsilon outside the square root as in
// optax) with optax's one-cycle cosine learning-rate schedule, and the
// projection that keeps chosen parameters in a box (the per-layer logtau
// bounds of the structural kappa cap).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include <diffeocert/train/config.h>

namespace diffeocert::train {

// optax.cosine_onecycle_schedule at `step` (0-based) of `total`.
double OneCycleRate(const TrainConfig& config, int64_t step, int64_t total);

struct AdamState {
  Eigen::VectorXd m1, m2;  // first and second moment estimates
  int64_t step = 0;        // steps taken
};

// Entries of the flat parameter vector clamped to [lo, hi] after every step.
struct BoxConstraint {
  std::vector<Eigen::Index> index;
  double lo = 0, hi = 0;
};

class Adam {
 public:
  Adam(const TrainConfig& config, Eigen::Index parameters, int64_t total_steps);
  // Restores a saved state (sizes must match).
  void Restore(AdamState state);
  const AdamState& state() const { return state_; }
  void AddConstraint(BoxConstraint c) { constraints_.push_back(std::move(c)); }
  // Projects theta onto the constraints (also applied after every Step).
  void Project(Eigen::VectorXd* theta) const;
  // One step on theta with gradient `grad`; returns the learning rate used.
  double Step(const Eigen::VectorXd& grad, Eigen::VectorXd* theta);

 private:
  TrainConfig config_;
  int64_t total_steps_;
  AdamState state_;
  std::vector<BoxConstraint> constraints_;
};

}  // namespace diffeocert::train
