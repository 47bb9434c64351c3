// Reading a certificate back for the planner: what `plan --certificate`
// needs from diffeocert.certificate/1 JSON (the model file and its SHA-256,
// the normalisation, the centre and radius of X', the safe set, the verdict,
// and the certified stability constant when present). Every missing or
// malformed field is an Error(kDataError) "<path>: <field>: ..." on one line.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>

namespace diffeocert::reports {

struct PlanningCertificate {
  std::string path;          // the certificate file
  std::string verdict;       // "certified", "violated", "inconclusive"
  std::string model_path;    // as recorded by certify ("shear" for the analytic map)
  std::string model_sha256;  // empty for "shear"
  Normalization normalization;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // z-space
  double radius = 0;
  // center_point, when the centre is g of this world point (re-checked by plan).
  std::optional<Eigen::Vector2d> center_point_world;
  std::string safe_set_wkt;
  std::string safe_set_sha256;
  std::string safe_set_source;
  // properties.stability.kappa.upper_bound (certified constants), when present.
  std::optional<double> kappa_upper_bound;
  // robot.radius (--robot-radius): the safe set above is its source eroded by it,
  // so plan erodes the re-read source the same way before comparing.
  std::optional<double> robot_radius;
  // "lambda": the rate the certificate's speed statements hold at (plan's default).
  std::optional<double> lambda;
  // properties.velocity, when certified: its sup |f| over X' in world units
  // per second (upper_bound_world) divided by its lambda (sup |f| is linear
  // in lambda): plan --speed-limit states its certified rate by it.
  std::optional<double> speed_per_lambda;
  // figures.x_prime_boundary_world, when present (for figures).
  std::vector<Eigen::Vector2d> x_prime_boundary_world;
  // properties.sphere_world's disks, when the certificate is for a sphere world
  // Z = B(c, R) minus the disks (plan re-proves them and plans in Z).
  std::optional<SphereWorld> sphere_world;
};

PlanningCertificate ReadPlanningCertificate(const std::string& path);
PlanningCertificate ParsePlanningCertificate(const std::string& text, const std::string& path);

}  // namespace diffeocert::reports
