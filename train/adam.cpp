#include <diffeocert/train/adam.h>

#include <algorithm>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert::train {

double OneCycleRate(const TrainConfig& c, int64_t step, int64_t total) {
  const double peak = c.peak_learning_rate;
  const double init = peak / c.initial_div_factor;
  const double final = init / c.final_div_factor;
  const double warm = std::max<double>(1.0, c.warmup_fraction * static_cast<double>(total));
  const double t = static_cast<double>(step);
  auto cosine = [](double from, double to, double frac) {
    frac = std::clamp(frac, 0.0, 1.0);
    return to + (from - to) * 0.5 * (1.0 + std::cos(M_PI * frac));
  };
  if (t < warm) return cosine(init, peak, t / warm);
  const double rest = std::max(1.0, static_cast<double>(total) - warm);
  return cosine(peak, final, (t - warm) / rest);
}

Adam::Adam(const TrainConfig& config, Eigen::Index parameters, int64_t total_steps)
    : config_(config), total_steps_(total_steps) {
  state_.m1 = Eigen::VectorXd::Zero(parameters);
  state_.m2 = Eigen::VectorXd::Zero(parameters);
}

void Adam::Restore(AdamState state) {
  DC_THROW_UNLESS(state.m1.size() == state_.m1.size() && state.m2.size() == state_.m2.size());
  DC_THROW_UNLESS(state.step >= 0);
  state_ = std::move(state);
}

void Adam::Project(Eigen::VectorXd* theta) const {
  for (const BoxConstraint& c : constraints_)
    for (Eigen::Index i : c.index) (*theta)[i] = std::clamp((*theta)[i], c.lo, c.hi);
}

double Adam::Step(const Eigen::VectorXd& grad, Eigen::VectorXd* theta) {
  DC_THROW_UNLESS(grad.size() == state_.m1.size() && theta->size() == grad.size());
  const double lr = OneCycleRate(config_, state_.step, total_steps_);
  ++state_.step;
  const double b1 = config_.adam_beta1, b2 = config_.adam_beta2;
  state_.m1 = b1 * state_.m1 + (1 - b1) * grad;
  state_.m2 = b2 * state_.m2 + (1 - b2) * grad.cwiseAbs2();
  const double c1 = 1 - std::pow(b1, static_cast<double>(state_.step));
  const double c2 = 1 - std::pow(b2, static_cast<double>(state_.step));
  theta->array() -= lr * (state_.m1.array() / c1) / ((state_.m2.array() / c2).sqrt() + config_.adam_epsilon);
  Project(theta);
  return lr;
}

}  // namespace diffeocert::train
