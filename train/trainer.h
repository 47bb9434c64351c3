// Training a BiLipNet g so that a sublevel set of V(x) = |g(x) - g(x*)|^2 / (2n)
// separates the safe samples from the unsafe ones (paper, "Learning" section):
//
//   L = mean_safe max(V_i - c_i, 0)^2 + mean_unsafe max(c_j - V_j, 0)^2
//
// with c_i the safe samples' cost-to-go mapped from [min, max] to [0, 1] and
// c_j = 1 + delta for unsafe samples (c_bar = 1 after normalisation).
// Model coordinates are x_model = scale .* x_world + offset. The optimiser is
// Adam with a one-cycle (cosine) learning-rate schedule over mini-batches;
// a run is a pure function of (config, data): same seed, same bits,
// whatever the number of threads.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "geometry/safe_set.h"
#include "src/bilipnet_params.h"
#include "src/labelled_data.h"
#include "src/normalization.h"
#include "train/data_generation.h"

namespace diffeocert::train {

DataGenerationOptions DefaultTrainingData();

// The defaults are the recipe of the shipped models/corridor.safetensors
// (see models/corridor.train.json): ~4 minutes on 2 cores.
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
  double warmup_fraction = 0.3;       // share of the steps spent rising to the peak
  double initial_div_factor = 25.0;   // start at peak / initial_div_factor
  double final_div_factor = 1e4;      // end at start / final_div_factor
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
  uint64_t seed = 0;
  // TBB threads (chunks of a batch, layers of the weights); Train caps TBB's
  // process-wide parallelism to this while it runs (tbb::global_control).
  int threads = 2;

  // --- Loss.
  double unsafe_delta = 1.0;   // unsafe label = c_bar + delta with c_bar = 1
  // Safe labels are ((c - min) / (max - min))^label_power: 1 is the paper's
  // linear normalisation; < 1 relaxes the bound near the goal (only the
  // separation from the unsafe level matters for the certificate).
  double label_power = 1.0;
  double safe_weight = 1.0;    // L = safe_weight * L_safe + unsafe_weight * L_unsafe
  double unsafe_weight = 1.0;

  // --- Data and coordinates (recorded in the model; used by MakeTrainingData).
  std::string safe_set = "corridor";  // "corridor" or a WKT / GeoJSON file
  std::string data_file;              // if set: labelled data file (.mat / .csv) instead of generating
  // Label source, sample counts, extra unsafe samples, seed. Default: exact
  // geodesic labels, 5000 safe + 5000 boundary samples as the reference data,
  // plus 2000 uniform outside and 2000 within 0.3 m outside the walls.
  DataGenerationOptions data = DefaultTrainingData();
  Eigen::Vector2d goal_world{0.0, 6.0};
  Normalization normalization{Eigen::Vector2d::Constant(1.0 / 16.0),
                              Eigen::Vector2d::Constant(0.5)};

  // --- Monitoring: the log keeps every `log_every`-th epoch (and the last);
  // `progress` sees the same entries.
  int log_every = 1;
  // Every `coverage_every` epochs (0: only at the end) the
  // log reports the coverage estimate (see EstimateCoverage) if Train got a set.
  int coverage_every = 0;
  int coverage_boundary_samples = 20000;
  double coverage_grid_step = 0.05;  // world metres

  // Throws Error(kUsage) naming the field when a value is out of range.
  void Validate() const;
};

// JSON (one object; every field above, nested "data" object). Unknown keys
// and wrong types throw Error(kDataError) "<source>: <key>: <what>".
std::string TrainConfigToJson(const TrainConfig& config, int indent = 2);
TrainConfig TrainConfigFromJson(const std::string& text, const std::string& source);
TrainConfig ReadTrainConfig(const std::string& path);

struct EpochLog {
  static constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();
  int epoch = 0;             // 1-based
  int64_t steps = 0;         // optimiser steps so far
  double loss = 0;           // mean of the epoch's batch losses
  double loss_safe = 0;
  double loss_unsafe = 0;
  double learning_rate = 0;  // at the epoch's last step
  double seconds = 0;        // wall time since the start of training
  double mu = 0, nu = 0;     // structural bounds of g
  double r_star = kNotComputed;    // coverage estimate (when computed)
  double coverage = kNotComputed;
};

struct LabelScaling {
  double cost_min = 0, cost_max = 1;  // finite safe costs (world units) mapped to [0, 1]
  double unsafe_label = 2;            // 1 + delta
};

struct TrainResult {
  BiLipNetParams params;          // metadata holds the config (see ModelTensorFile)
  std::vector<EpochLog> log;
  LabelScaling labels;
  int safe_samples = 0, unsafe_samples = 0;
  int64_t steps = 0;
  double seconds = 0;
  // Loss of the final parameters over the whole data set.
  double final_loss = 0, final_loss_safe = 0, final_loss_unsafe = 0;
  int safe_violations = 0;    // safe samples with V > c_i
  int unsafe_violations = 0;  // unsafe samples with V < 1 (inside the c_bar level)
  std::string config_json;
};

// The paper's initialisation with Flax's default inits: truncated-normal
// Glorot matrices, Cayley scalars equal to the Frobenius norms, zero biases,
// per-layer bounds init_mu^(1/depth), init_nu^(1/depth).
BiLipNetParams InitialParams(const TrainConfig& config, uint64_t seed);

// Builds the training set the config describes: reads data_file (world
// coordinates) or generates from `set` with config.data, then (for a file)
// adds config.data.outside_samples / near_boundary_samples unsafe samples.
LabelledData MakeTrainingData(const TrainConfig& config, const geometry::SafeSet& set);

// Trains. `data_world` must have finite costs for its safe samples and at
// least one safe and one unsafe sample (else Error(kDataError)). `progress`
// is called for every logged epoch (see log_every). With `coverage_set`, the log carries coverage
// estimates (see coverage_every) and the last entry always has one.
TrainResult Train(const TrainConfig& config, const LabelledData& data_world,
                  std::function<void(const EpochLog&)> progress = {},
                  const geometry::SafeSet* coverage_set = nullptr);

// Loss of `params` over a whole data set (model coordinates are derived
// from config.normalization), for evaluation; with `gradient`, also dL/dparams
// (same layout as params).
struct LossBreakdown {
  double loss = 0, safe = 0, unsafe = 0;
  int safe_violations = 0;    // safe samples with V > c_i
  int unsafe_violations = 0;  // unsafe samples with V < 1 (inside the c_bar level)
};
LossBreakdown EvaluateLoss(const TrainConfig& config, const BiLipNetParams& params,
                           const LabelledData& data_world, BiLipNetParams* gradient = nullptr);

// Quick, sampled (not certified) estimate of what the certificate measures:
// r* = min over dense boundary samples of |g(x) - g(goal)| and the share of a
// grid over the set's interior with |g(x) - g(goal)| < r*.
struct CoverageEstimate {
  double r_star = 0;
  Eigen::Vector2d r_star_witness = Eigen::Vector2d::Zero();  // world
  double coverage = 0;  // covered / grid_points
  int grid_points = 0, covered = 0;
};
CoverageEstimate EstimateCoverage(const BiLipNetParams& params, const geometry::SafeSet& set,
                                  const Eigen::Vector2d& goal_world, const Normalization& normalization,
                                  int boundary_samples = 20000, double grid_step = 0.05);

// The users' safetensors layout (BiLipNetParams::ToTensorFile) with
// __metadata__ "format": "bilipnet", "diffeocert_train_config": <config JSON>.
TensorFile ModelTensorFile(const TrainResult& result);
void WriteModel(const std::string& path, const TrainResult& result);
// One JSON object per line and epoch.
std::string TrainingLogJsonLines(const std::vector<EpochLog>& log);
void WriteTrainingLog(const std::string& path, const std::vector<EpochLog>& log);

}  // namespace diffeocert::train
