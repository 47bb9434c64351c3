// The training configuration: one struct, one field table (config.cpp) that
// drives validation, JSON output and JSON input, so a field is declared in
// exactly two places: here (type, default, meaning) and in the table (name,
// check).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include <diffeocert/src/normalization.h>
#include <diffeocert/train/data_generation.h>

namespace diffeocert::train {

DataGenerationOptions DefaultTrainingData();

// Training onto a sphere world (docs/sphere-worlds.md; train/sphere_world_training.h):
// every hole of the safe set is assigned a disk D_i = B(c_i, rho_i) inside the
// training ball |z - g(x*)| < sqrt(2n) (the level V = 1). The centre is the
// image of a point strictly inside the hole, c_i = g(hole_world_i), learned
// with the map; the radius is fixed before training: the smaller of an
// equal-area radius radius_scale * sqrt(2n) * sqrt(area(hole_i) / area(outer
// ring)) and the room the cost-to-go labels leave across the hole
// (train/sphere_world_training.h).
// The loss then pushes the hole's samples (its ring's boundary samples and
// the unsafe samples inside it) to |g - c_i| < rho_i - margin, keeps the safe
// samples at |g - c_i| > rho_i + margin, and penalises disks that come within
// `margin` of each other or of the training ball's boundary. `weight` weighs
// the hole samples against the safe ones next to them: the two hinges pull a
// ring's image to where they balance, and the certificate needs the whole
// ring inside its disk, so the hole side weighs more (the safe samples lost
// are a thin layer along the ring).

struct SphereWorldOptions {
  bool enabled = false;
  double margin = 0.02;       // z-space units (> 0, below every rho_i)
  double weight = 10.0;       // weight of the hole samples' term and of the disks' penalty (>= 0)
  double radius_scale = 1.0;  // multiplies the equal-area radii (> 0)
  // The disks' penalty P_disks rises linearly from 0 to `weight` over the
  // first penalty_ramp_epochs epochs (0: full weight from the first step).
  // At full weight from the start it holds the map near its initial scale
  // (the recorded disks grow with the map, and the containment term pushes
  // back): 40 epochs never expand the L room (docs/own-map.md).
  int penalty_ramp_epochs = 25;
  // Which disks P_disks keeps apart and inside the ball. "recorded" (the
  // default): the disks as TrainedDisks will record them (each radius grown to
  // its ring's reach), with the goal's image kept out of every disk, and radii
  // planned from the ring's reach. "planned": the planned radii only (from
  // sqrt(area / pi)), the recipe that trained models/room-sphere-world; blind
  // to rings that outgrow their disks (docs/own-map.md).
  std::string disk_penalty = "recorded";
};

// The defaults are the recipe of the shipped models/corridor.safetensors
// (see models/corridor.train.json).
struct TrainConfig {
  // --- Model: BiLipNet, variant logmu-logtau, relu.
  int depth = 6;
  std::vector<int> units = {32, 32};
  // Initial structural bounds, spread evenly: each layer gets mu^(1/depth), nu^(1/depth).
  double init_mu = 0.1;
  double init_nu = 128.0;

  // --- Optimiser: Adam, one-cycle cosine schedule (optax.cosine_onecycle_schedule).
  int epochs = 4000;
  int batch_size = 256;
  double peak_learning_rate = 1e-2;
  double warmup_fraction = 0.3;      // share of the steps spent rising to the peak
  double initial_div_factor = 25.0;  // start at peak / initial_div_factor
  double final_div_factor = 1e4;     // end at start / final_div_factor
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
  uint64_t seed = 0;
  // TBB threads (chunks of a batch, layers of the weights); Train caps TBB's
  // process-wide parallelism to this while it runs (tbb::global_control).
  int threads = 2;

  // --- Loss (paper, "Loss Function").
  double unsafe_delta = 1.0;  // unsafe label = c_bar + delta with c_bar = 1
  // Safe labels are ((c - min) / (max - min))^label_power: 1 is the paper's
  // linear normalisation; < 1 relaxes the bound near the goal (only the
  // separation from the unsafe level matters for the certificate).
  double label_power = 1.0;
  double safe_weight = 1.0;  // L = safe_weight * L_safe + unsafe_weight * L_unsafe
  double unsafe_weight = 1.0;

  // --- Distortion control.
  // Structural cap: every layer's logtau is kept in [0, log(kappa_cap) / depth]
  // (projected after each step, and stored exactly in float32), so that
  // nu_g / mu_g = exp(sum logtau) <= kappa_cap holds by construction.
  // 0: no cap.
  double kappa_cap = 0;
  // Penalty on the local distortion at `distortion_batch` safe samples per
  // step: with s_max, s_min the singular values of G(x) and m the batch mean
  // of (log s_max + log s_min) / 2,
  //   P = mean_x [ max(log s_max - m - h, 0)^2 + max(m - log s_min - h, 0)^2 ],
  // h = log(distortion_target) / 2: zero when every sampled sigma lies in a
  // band of ratio distortion_target, i.e. the sampled local kappa is below
  // it. Total loss L + distortion_weight * P. 0: off.
  double distortion_weight = 0;
  double distortion_target = 100;
  int distortion_batch = 64;
  // Where: "safe" (the safe samples: X') or "all" (every training sample,
  // the unsafe ones in the set's bounding box included: the certified kappa
  // M_hull / m takes sigma_max over the convex hull of the safe set).
  std::string distortion_points = "safe";

  // --- Demonstrations (the paper's optional task loss, in z-space): pairs
  // (x, x*) of safe samples with u the direction of the shortest path from x
  // to x*; the loss is mean (1 - cos angle(G(x) u, g(x*) - g(x))), zero when
  // the straight z-line from x to x* leaves x along the geodesic. Goals: the
  // training goal and demo_goals - 1 uniform safe samples; demo_points starts
  // per goal; demo_batch pairs per step. Total loss + demo_weight * L_demo.
  double demo_weight = 0;
  int demo_goals = 16;
  int demo_points = 500;
  int demo_batch = 64;

  // --- Sphere world (off: today's single ball, bit for bit).
  SphereWorldOptions sphere_world;

  // --- Data and coordinates (recorded in the model; used by MakeTrainingData).
  std::string safe_set = "corridor";  // "corridor" or a WKT / GeoJSON file
  std::string data_file;              // if set: labelled data file (.mat / .csv) instead of generating
  // A disk robot's radius rho (world units): the data are generated in the
  // safe set eroded by rho (geometry/erosion.h, the inset certify uses), and
  // the model records it ("robot_radius" in its metadata), so that certify
  // erodes by the same rho by default. 0: a point robot.
  double robot_radius = 0;
  // Label source, sample counts, extra unsafe samples, seed. Default: exact
  // geodesic labels, 5000 safe + 5000 boundary samples as the reference data,
  // plus 2000 uniform outside and 2000 within 0.3 m outside the walls.
  DataGenerationOptions data = DefaultTrainingData();
  Eigen::Vector2d goal_world{0.0, 6.0};
  Normalization normalization{Eigen::Vector2d::Constant(1.0 / 16.0), Eigen::Vector2d::Constant(0.5)};

  // --- Monitoring: the log keeps every `log_every`-th epoch (and the last);
  // `progress` sees the same entries.
  int log_every = 1;
  // Every `coverage_every` epochs (0: only at the end) the log reports the
  // coverage estimate and the sampled local constants (see EstimateCoverage)
  // if Train got a set.
  int coverage_every = 0;
  int coverage_boundary_samples = 20000;
  double coverage_grid_step = 0.05;  // world metres

  // Throws Error(kUsage) "train config: <field>: <what>" for a value out of range.
  void Validate() const;
};

// JSON (one object; every field above, nested "data" object). Unknown keys
// and wrong types throw Error(kDataError) "<source>: <key>: <what>".
std::string TrainConfigToJson(const TrainConfig& config, int indent = 2);
// The configuration a model and a checkpoint record: every field that decides
// the weights, compact. The thread count is left out: the loss sums in chunks
// fixed by the batch, not by the threads, so 1 and 2 threads write the same
// model, byte for byte, and a run may resume on another thread count.
std::string RecordedTrainConfigJson(const TrainConfig& config);
TrainConfig TrainConfigFromJson(const std::string& text, const std::string& source);
TrainConfig ReadTrainConfig(const std::string& path);

// Overrides fields of `config` from a JSON object text (e.g. a sweep's
// setting), with the same checks as TrainConfigFromJson; nested objects
// ("data", "normalization") are merged key by key.
TrainConfig MergeTrainConfig(const TrainConfig& config, const std::string& overrides, const std::string& source);

// The largest float32 value <= log(kappa_cap) / depth: the per-layer logtau
// bound (kept in float32 so the saved model meets the cap exactly).
double LogTauUpperBound(const TrainConfig& config);

}  // namespace diffeocert::train
