// What a user needs to pick a trained planner for a robot, in one record:
// the certificate at --radius max (verify::Certify): verdict, radius,
// coverage, and the certified local constants over X' (region enumeration,
// verify/local_constants.h): sigma_min, sigma_max over X' and over the safe
// set's hull, kappa = M_hull / m (the overshoot constant of Thm 1(3)) and the
// velocity bound; beside them the structural ones, and the path quality
// (train/path_quality.h, measured on a fixed all-pairs grid).
#pragma once

#include <Eigen/Core>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/train/path_quality.h>

namespace diffeocert::train {

struct PlannerReportOptions {
  double lambda = 1.0;  // planner rate for velocities
  PathQualityOptions paths;
};

struct PlannerReport {
  std::string verdict;                            // of the certificate at the largest radius
  double radius = 0;                              // certified r_lo (z-space)
  double coverage = 0;                            // area(X') / area(X_safe); 0 unless certified
  double coverage_lower = 0, coverage_upper = 0;  // the same, proved (0, 0 without a proof)
  // "certified" when the enumeration completed (every bound below is
  // proved), else "unproved" (bounds from an incomplete enumeration).
  std::string constants_method = "certified";
  int64_t regions = 0;  // linear regions that may meet X'
  // Proved sides: sigma_min a lower bound, the others upper bounds (model coordinates).
  double sigma_min = 0, sigma_max = 0, sigma_max_hull = 0;
  double kappa_local = 0;           // M_hull / m, proved upper bound (Thm 1(3) overshoot)
  double kappa_local_attained = 0;  // the attained ratio (a lower bound of the true one)
  double kappa_x_prime = 0;         // M / m over X' alone
  double velocity_bound_world = 0;  // proved sup |f(x, x*)| over X' x X', world units per second
  double velocity_attained_world = 0;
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
