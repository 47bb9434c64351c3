// What a model file says about how it was trained, so that the tool uses the
// model's own coordinates by default instead of silently guessing.
//
// Read from the safetensors __metadata__ (all values are strings there):
//   "normalization": JSON {"scale": [s...], "offset": [o...]}  (x_model = s x_world + o)
//   "goal_world":    JSON [x, y]                               (the training goal)
//   "sphere_world":  JSON {"disks": [...]} (src/sphere_world.h: the disks the
//                    map was trained onto, so `certify` proves them by default)
//   "robot_radius":  a number >= 0          (the disk robot's radius the model was trained for)
//   "diffeocert_train_config": the training configuration `diffeocert train`
//     records (train/trainer.h), whose "normalization", "goal_world",
//     "safe_set", "data.box" and "robot_radius" are read the same way.
// Top-level keys win over the training configuration's.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>

#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>

namespace diffeocert {

struct ModelHints {
  std::optional<Normalization> normalization;
  std::optional<Eigen::Vector2d> goal_world;
  // The world box the training data was sampled in (data.box, or the
  // corridor's box when the model was trained on the built-in corridor).
  std::optional<Eigen::Vector2d> box_lo, box_hi;
  std::string safe_set;                     // the training safe set's name ("corridor" or a file path), if recorded
  std::optional<SphereWorld> sphere_world;  // top-level key "sphere_world"
  // The disk robot's radius the model was trained for (train --robot-radius), if recorded.
  std::optional<double> robot_radius;
};

// Throws Error(kDataError) "<source>: __metadata__ <key>: <what>" for a key
// that is present but malformed (wrong JSON, wrong length, non-finite or zero scale).
ModelHints ReadModelHints(const std::map<std::string, std::string>& metadata, const std::string& source, int dim);

}  // namespace diffeocert
