// Training on a map of one's own without a configuration file: the shipped
// recipe's settings, a normalisation derived from the map's bounding box, the
// goal checked against the map (an error that names the map's extent), and
// the full configuration with a description per field, for editing.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/train/config.h>

namespace diffeocert::train {

// The recipe of models/corridor.safetensors (models/corridor.train.json):
// TrainConfig{}'s defaults with the shipped run's epochs, distortion penalty
// and monitoring. `diffeocert train` without --config starts from this
// (`--safe-set MAP` from OwnMapRecipe).
TrainConfig ShippedRecipe();

// Safe labels of an own map's single-ball recipe: (cost-to-go)^0.5 instead of
// the corridor's linear labels. On maps of rooms joined by doors both faces of
// a thin wall must map to the ball's circle, far apart where the wall meets the
// outer wall; the linear labels hold the samples beside it far inside the ball
// (V <= cost) while the wall must reach V >= 1 + delta, and the fit gives up
// there: it maps the top of a wall near the goal (the office of
// docs/own-map.md at 400 epochs: X' covers 3.1%; with 0.5, 90.6-91.2% over
// three seeds; the L room 90.6% -> 90.7%).
inline constexpr double kOwnMapLabelPower = 0.5;

// The configuration `train --safe-set MAP` starts from without --config:
// ShippedRecipe() with label_power = kOwnMapLabelPower for the single ball.
// A sphere world (`sphere_world`) keeps the linear labels its disks' radii
// were measured with (docs/sphere-worlds.md). The shipped corridor model's
// path (--scenario corridor, models/corridor.train.json) never uses this.
TrainConfig OwnMapRecipe(bool sphere_world);

// The normalisation rule for a map: the box's longer side maps to length 1
// and its centre to (0.5, 0.5), the same scale on both axes (so that the
// model sees distances undistorted), i.e. the box maps into the unit square,
// centred: x_model = (x_world - centre) / max(width, height) + 0.5. For the
// corridor's box [-8, 8]^2 this is the shipped x / 16 + 0.5 exactly.
// Requires a box with positive width or height.
Normalization NormalizationForBox(const geometry::Box& box);

// The configuration `train --safe-set MAP` uses without --config: `base`
// with safe_set = path, data.box = the map's bounding box (recorded in the
// model, which `certify` compares maps against), the normalisation of
// NormalizationForBox and goal_world = goal.
TrainConfig ConfigForMap(TrainConfig base, const std::string& path, const geometry::SafeSet& set,
                         const Eigen::Vector2d& goal);

// The set a disk robot of radius `robot_radius` trains in: `map` eroded by
// it (geometry::ErodeSafeSet, the same inset certify --robot-radius uses, so
// that certify with the model's recorded radius sees the same polygon), or
// `map` itself for 0. Error(kDataError) when nothing of the map is left.
geometry::SafeSet SafeSetForRobot(const geometry::SafeSet& map, double robot_radius);

// "x in [lo, hi], y in [lo, hi]" of the map's bounding box, for messages.
std::string DescribeExtent(const geometry::Box& box);

// Throws Error(kDataError) unless `goal` lies strictly inside the set; the
// message gives the goal, its source (`goal_source`, e.g. "--goal" or
// "goal_world of models/x.json"), the set's extent and the fix.
void CheckGoalInside(const geometry::SafeSet& set, const std::string& set_name, const Eigen::Vector2d& goal,
                     const std::string& goal_source);

// One line per configuration field ("data.labels" for nested ones): what it
// means, its unit, and what it does. Every field TrainConfigToJson writes has
// exactly one entry (checked by tests/train/own_map_test.cpp).
const std::map<std::string, std::string>& TrainConfigFieldDocs();

// TrainConfigToJson(config) with a "_doc" object (field -> description) that
// ReadTrainConfig ignores: a file to edit and pass back with --config.
std::string TrainConfigToDocumentedJson(const TrainConfig& config);

}  // namespace diffeocert::train
