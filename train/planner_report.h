// What a user needs to pick a trained planner for a robot, in one record:
// the certificate's verdict, radius and coverage at --radius max (exact), the
// local constants and velocity bound over X' (sampled on a dense grid until
// certified local constants exist; `constants_method` says which), the
// structural ones, and the path quality (train/path_quality.h).
#pragma once

#include <Eigen/Core>
#include <string>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"
#include "train/path_quality.h"

namespace diffeocert::train {

struct PlannerReportOptions {
  int local_grid = 400;  // grid points per axis for the sampled local constants
  double lambda = 1.0;   // planner rate for velocities
  PathQualityOptions paths;
};

struct PlannerReport {
  std::string verdict;  // of the certificate at the largest radius
  double radius = 0;    // certified r_lo (z-space)
  double coverage = 0;  // area(X') / area(X_safe); 0 unless certified
  std::string constants_method = "sampled";  // "sampled" (dense grid over X') or "certified"
  int constants_samples = 0;
  double sigma_min = 0, sigma_max = 0, kappa_local = 0;  // of G over X' (model coordinates)
  double velocity_bound_world = 0;  // 2 r lambda / sigma_min, world units per second
  double structural_mu = 0, structural_nu = 0, kappa_structural = 0;
  double velocity_bound_structural_world = 0;  // the paper's 2 r lambda / mu_g
  double lambda = 1.0;
  PathQuality paths;
  double seconds = 0;
};

// Certifies g at the largest radius around g(goal_world) and measures the rest.
PlannerReport EvaluatePlanner(const DiffeoMap& g, const geometry::SafeSet& set, const Normalization& normalization,
                              const Eigen::Vector2d& goal_world, const PlannerReportOptions& options = {});

// JSON object (schema "diffeocert.planner-report/1").
std::string PlannerReportJson(const PlannerReport& report, int indent = 2);
// Reads PlannerReportJson's output back (Error(kDataError) "<source>: ..." on junk).
PlannerReport PlannerReportFromJson(const std::string& text, const std::string& source);

}  // namespace diffeocert::train
