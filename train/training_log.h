// The training log: one entry per logged epoch, written as JSON lines.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace diffeocert::train {

struct EpochLog {
  static constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();
  int epoch = 0;      // 1-based
  int64_t steps = 0;  // optimiser steps so far
  double loss = 0;    // mean of the epoch's batch losses (all terms, weighted)
  double loss_safe = 0;
  double loss_unsafe = 0;
  double distortion = kNotComputed;  // mean distortion penalty (unweighted), when enabled
  double demo = kNotComputed;        // mean demonstration loss (unweighted), when enabled
  double learning_rate = 0;          // at the epoch's last step
  double seconds = 0;                // training time so far (resumed runs add up)
  double mu = 0, nu = 0;             // structural bounds of g
  // Coverage estimate and sampled local constants (when computed; see
  // CoverageEstimate): sampled, not certified.
  double r_star = kNotComputed;
  double coverage = kNotComputed;
  double sigma_min = kNotComputed, sigma_max = kNotComputed;
  double kappa_local = kNotComputed;
  double velocity_bound_world = kNotComputed;  // lambda = 1, world units per second
  // Sphere world only (config.sphere_world): the epoch's mean of the disks'
  // penalty (weighted, as in the loss) and, of the disks the model would
  // record now (TrainedDisks), the smallest gap between two disks and the
  // smallest room between a disk and the training ball's boundary (< 0:
  // overlap or a disk beyond the ball).
  double loss_disks = kNotComputed;
  double disk_min_gap = kNotComputed;
  double disk_ball_room = kNotComputed;
};

// One JSON object per line and entry; not-computed values are left out.
std::string EpochLogJson(const EpochLog& e);
// Parses EpochLogJson's output (Error(kDataError) "<source>: ..." on junk).
EpochLog EpochLogFromJson(const std::string& line, const std::string& source);
std::string TrainingLogJsonLines(const std::vector<EpochLog>& log);
std::vector<EpochLog> ParseTrainingLog(const std::string& text, const std::string& source);
void WriteTrainingLog(const std::string& path, const std::vector<EpochLog>& log);

}  // namespace diffeocert::train
