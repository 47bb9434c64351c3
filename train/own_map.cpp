#include <diffeocert/train/own_map.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include <diffeocert/geometry/erosion.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert::train {

TrainConfig ShippedRecipe() {
  TrainConfig c;
  c.epochs = 2000;
  c.seed = 1;  // models/corridor.train.json's (docs/training.md: why seed 1)
  c.distortion_weight = 1.0;
  c.log_every = 50;
  c.coverage_every = 250;
  return c;
}

TrainConfig OwnMapRecipe(bool sphere_world) {
  TrainConfig c = ShippedRecipe();
  if (!sphere_world) c.label_power = kOwnMapLabelPower;
  return c;
}

Normalization NormalizationForBox(const geometry::Box& box) {
  const Eigen::Vector2d size = box.hi - box.lo;
  const double side = std::max(size.x(), size.y());
  if (!(side > 0) || !std::isfinite(side)) ThrowDataError("the safe set's bounding box has no extent");
  const Eigen::Vector2d centre = (box.lo + box.hi) / 2;
  Normalization n;
  n.scale = Eigen::Vector2d::Constant(1.0 / side);
  n.offset = Eigen::Vector2d::Constant(0.5) - n.scale.cwiseProduct(centre);
  return n;
}

TrainConfig ConfigForMap(TrainConfig base, const std::string& path, const geometry::SafeSet& set,
                         const Eigen::Vector2d& goal) {
  const geometry::Box box = set.BoundingBox();
  base.safe_set = path;
  base.data.box = box;
  base.normalization = NormalizationForBox(box);
  base.goal_world = goal;
  return base;
}

geometry::SafeSet SafeSetForRobot(const geometry::SafeSet& map, double robot_radius) {
  if (robot_radius == 0) return map;
  return geometry::ErodeSafeSet(map, robot_radius).set;
}

std::string DescribeExtent(const geometry::Box& box) {
  return "x in [" + FormatDouble(box.lo.x()) + ", " + FormatDouble(box.hi.x()) + "], y in [" +
         FormatDouble(box.lo.y()) + ", " + FormatDouble(box.hi.y()) + "]";
}

void CheckGoalInside(const geometry::SafeSet& set, const std::string& set_name, const Eigen::Vector2d& goal,
                     const std::string& goal_source) {
  const geometry::Location where = set.Locate(goal);
  if (where == geometry::Location::kInside) return;
  ThrowDataError("goal (" + FormatDouble(goal.x()) + ", " + FormatDouble(goal.y()) + ") from " + goal_source + " is " +
                 (where == geometry::Location::kOnBoundary ? "on the boundary of" : "not inside") + " the safe set " +
                 set_name + " (its extent: " + DescribeExtent(set.BoundingBox()) +
                 "); pass --goal X,Y with a point strictly inside it (or set goal_world in the --config file)");
}

const std::map<std::string, std::string>& TrainConfigFieldDocs() {
  static const std::map<std::string, std::string> docs = {
      {"model", "fixed: \"bilipnet\" (the only model trained)"},
      {"variant", "fixed: \"logmu-logtau\" (the BiLipNet parametrisation trained)"},
      {"activation", "fixed: \"relu\""},
      {"depth", "number of BiLipNet layers (integer >= 1); more layers: a more flexible map, slower training"},
      {"units", "hidden units of each layer's sublayers, e.g. [32, 32] (every entry >= 1); a larger model"},
      {"init_mu", "initial structural lower Lipschitz bound of the whole map, spread evenly over the layers (> 0)"},
      {"init_nu", "initial structural upper Lipschitz bound (> init_mu)"},
      {"epochs", "passes over the training data (>= 1); the shipped recipe uses 2000"},
      {"batch_size", "samples per Adam step (>= 1)"},
      {"peak_learning_rate", "peak of the one-cycle cosine learning-rate schedule (> 0)"},
      {"warmup_fraction", "share of the steps spent rising to the peak learning rate, in [0, 1]"},
      {"initial_div_factor", "the schedule starts at peak / initial_div_factor (>= 1)"},
      {"final_div_factor", "the schedule ends at start / final_div_factor (>= 1)"},
      {"adam_beta1", "Adam's first-moment decay, in [0, 1)"},
      {"adam_beta2", "Adam's second-moment decay, in [0, 1)"},
      {"adam_epsilon", "Adam's denominator guard (> 0)"},
      {"seed", "seed of the weight initialisation and the batch order (integer >= 0)"},
      {"threads", "worker threads of training (>= 1)"},
      {"unsafe_delta", "unsafe samples are labelled 1 + unsafe_delta (safe labels lie in [0, 1]) (> 0)"},
      {"label_power",
       "safe labels are (normalised cost-to-go)^label_power; 1: linear (> 0); `train --safe-set MAP` without "
       "--config uses 0.5 (single ball; docs/own-map.md), the shipped corridor model 1"},
      {"safe_weight", "weight of the safe samples' loss (>= 0)"},
      {"unsafe_weight", "weight of the unsafe samples' loss (>= 0)"},
      {"kappa_cap", "structural cap on nu_g / mu_g (0: no cap, else > 1)"},
      {"distortion_weight", "weight of the local-distortion penalty (0: off); the shipped recipe uses 1"},
      {"distortion_target", "the penalty is zero where the sampled local kappa is below this (>= 1)"},
      {"distortion_batch", "safe samples per step the distortion penalty is evaluated at (>= 1)"},
      {"distortion_points", "where the penalty samples: \"safe\" (inside the safe set) or \"all\" (every sample)"},
      {"demo_weight", "weight of the demonstration (path direction) loss (0: off)"},
      {"demo_goals", "goals of the demonstrations: the training goal and demo_goals - 1 random safe points (>= 1)"},
      {"demo_points", "demonstration start points per goal (>= 1)"},
      {"demo_batch", "demonstration pairs per step (>= 1)"},
      {"sphere_world.enabled",
       "train onto a sphere world: every hole of the map gets a disk inside the ball (`train --sphere-world`); "
       "false: the single ball"},
      {"sphere_world.margin",
       "z-space margin: hole rings map to |g - c_i| < rho_i - margin, safe samples to |g - c_i| > rho_i + margin "
       "(> 0)"},
      {"sphere_world.weight",
       "weight of the hole samples' disk term and of the disks' disjointness penalty against the safe samples' "
       "(>= 0)"},
      {"sphere_world.radius_scale",
       "multiplies the disks' radii (the smaller of an equal-area radius and the room the cost-to-go labels leave "
       "across the hole; train/sphere_world_training.h) (> 0)"},
      {"sphere_world.penalty_ramp_epochs",
       "epochs over which the disks' penalty rises linearly from 0 to its weight (0: full weight from the start; "
       ">= 0)"},
      {"sphere_world.disk_penalty",
       "\"recorded\": the disks' penalty on the disks as the model will record them (radius grown to the ring's "
       "reach), the goal's image kept out of them; \"planned\": on the planned radii only (models/room-sphere-world)"},
      {"robot_radius",
       "a disk robot's radius (world units, >= 0): training, and certify by default, use the map eroded by it; "
       "0: a point robot"},
      {"safe_set", "the map: \"corridor\" (built in) or a WKT / GeoJSON / ROS occupancy map file (world units)"},
      {"data_file", "labelled data file (.mat / .csv) to train on instead of generating data (\"\": generate)"},
      {"data.labels", "cost-to-go labels: \"geodesic\" (exact shortest paths) or \"rrt\" (the paper's tree)"},
      {"data.safe_samples", "safe samples inside the map (>= 1)"},
      {"data.boundary_samples", "unsafe samples spread over the map's boundary (>= 0)"},
      {"data.outside_samples", "unsafe samples uniform in the box outside the map (>= 0)"},
      {"data.near_boundary_samples", "unsafe samples within near_boundary_band outside the walls (>= 0)"},
      {"data.near_boundary_band", "width of that band (world units, > 0)"},
      {"data.box", "sampling box {\"lo\": [x, y], \"hi\": [x, y]} in world units; null: the map's bounding box"},
      {"data.rrt_step", "RRT extension step (world units, > 0; labels \"rrt\" only)"},
      {"data.rrt_max_iterations", "RRT iteration cap (0: 1000 * safe_samples)"},
      {"data.seed", "seed of the data generation"},
      {"goal_world", "the training goal [x, y] in world units, strictly inside the map (`train --goal X,Y`)"},
      {"normalization",
       "x_model = scale * x_world + offset; `train --safe-set MAP` without --config derives it from the map's "
       "bounding box: scale = 1 / max(width, height), offset = 0.5 - scale * centre (the box maps into the unit "
       "square, centred)"},
      {"log_every", "the training log keeps every log_every-th epoch (>= 1)"},
      {"coverage_every", "every coverage_every epochs the log estimates coverage and local constants (0: at the end)"},
      {"coverage_boundary_samples", "boundary samples of that estimate (>= 1)"},
      {"coverage_grid_step", "grid step of that estimate (world units, > 0)"},
  };
  return docs;
}

std::string TrainConfigToDocumentedJson(const TrainConfig& config) {
  nlohmann::json j = nlohmann::json::parse(TrainConfigToJson(config, -1));
  j["_doc"] = TrainConfigFieldDocs();
  return j.dump(2) + "\n";
}

}  // namespace diffeocert::train
