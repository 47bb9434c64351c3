// Training a BiLipNet g so that a sublevel set of V(x) = |g(x) - g(x*)|^2 / (2n)
// separates the safe samples from the unsafe ones (paper, "Learning" section),
// optionally with distortion control and demonstrations (train/loss.h).
// The pieces: train/config.h (configuration and its field table),
// train/loss.h (loss and gradient), train/adam.h (optimiser and schedule),
// train/training_log.h (log), train/checkpoint.h (interrupt and resume),
// train/coverage_probe.h (sampled coverage and local constants); this file
// is the loop.
//
// A run is a pure function of (config, data): same seed, same bits, whatever
// the number of threads, and an interrupted run resumed from its checkpoint
// ends with the same bits as an uninterrupted one. Every random draw goes
// through src/portable_random.h, so the bits do not depend on the standard
// library either.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/checkpoint.h>
#include <diffeocert/train/config.h>
#include <diffeocert/train/coverage_probe.h>
#include <diffeocert/train/data_generation.h>
#include <diffeocert/train/loss.h>
#include <diffeocert/train/sphere_world_training.h>
#include <diffeocert/train/training_log.h>

namespace diffeocert::train {

struct TrainResult {
  BiLipNetParams params;  // metadata holds the config (see ModelTensorFile)
  std::vector<EpochLog> log;
  LabelScaling labels;
  int safe_samples = 0, unsafe_samples = 0, demonstrations = 0;
  int epochs_done = 0;
  bool interrupted = false;  // stopped by TrainOptions::stop before the last epoch
  int64_t steps = 0;
  double seconds = 0;      // training wall time (resumed runs add up)
  double cpu_seconds = 0;  // process CPU time over the same span (all threads; less sensitive to a shared machine)
  // Loss of the final parameters over the whole data set (hinge terms).
  double final_loss = 0, final_loss_safe = 0, final_loss_unsafe = 0;
  int safe_violations = 0;    // safe samples with V > c_i
  int unsafe_violations = 0;  // unsafe samples with V < 1 (inside the c_bar level)
  std::string config_json;
  // config.sphere_world: the disks the model records (metadata "sphere_world").
  SphereWorld sphere_world;
};

// Per-epoch progress (every epoch, for a progress display).
struct EpochProgress {
  int epoch = 0, epochs = 0;
  double loss = 0;
  double seconds = 0, seconds_left = 0;
};

// How to run (nothing here changes the result).
struct TrainOptions {
  std::function<void(const EpochLog&)> on_log;         // every logged epoch (config.log_every)
  std::function<void(const EpochProgress&)> on_epoch;  // every epoch
  // The safe set: coverage estimates in the log (config.coverage_every) and
  // the demonstrations (required when config.demo_weight > 0).
  const geometry::SafeSet* set = nullptr;
  // Checked after every epoch: when set, Train stops, hands the checkpoint to
  // on_checkpoint and returns with result.interrupted.
  const std::atomic<bool>* stop = nullptr;
  int checkpoint_every = 0;  // epochs; 0: only on stop
  std::function<void(const TrainCheckpoint&)> on_checkpoint;
  // Continue from here (same config and data, else Error(kDataError)).
  const TrainCheckpoint* resume = nullptr;
};

// The paper's initialisation with Flax's default inits: truncated-normal
// Glorot matrices, Cayley scalars equal to the Frobenius norms, zero biases,
// per-layer bounds init_mu^(1/depth), init_nu^(1/depth) (logtau clamped to
// the kappa cap's bound when one is set).
BiLipNetParams InitialParams(const TrainConfig& config, uint64_t seed);

// Builds the training set the config describes: reads data_file (world
// coordinates) or generates from `set` with config.data, then (for a file)
// adds config.data.outside_samples / near_boundary_samples unsafe samples.
LabelledData MakeTrainingData(const TrainConfig& config, const geometry::SafeSet& set);

// Trains. `data_world` must have finite costs for its safe samples and at
// least one safe and one unsafe sample (else Error(kDataError)).
TrainResult Train(const TrainConfig& config, const LabelledData& data_world, const TrainOptions& options);
// Convenience: `progress` for every logged epoch, coverage estimates with `coverage_set`.
TrainResult Train(const TrainConfig& config, const LabelledData& data_world,
                  std::function<void(const EpochLog&)> progress = {}, const geometry::SafeSet* coverage_set = nullptr);

// Loss of `params` over a whole data set (the hinge terms; model coordinates
// from config.normalization), for evaluation; with `gradient`, also dL/dparams
// (same layout as params).
struct LossBreakdown {
  double loss = 0, safe = 0, unsafe = 0;
  int safe_violations = 0;    // safe samples with V > c_i
  int unsafe_violations = 0;  // unsafe samples with V < 1 (inside the c_bar level)
};
// config.sphere_world needs `set`.
LossBreakdown EvaluateLoss(const TrainConfig& config, const BiLipNetParams& params, const LabelledData& data_world,
                           BiLipNetParams* gradient = nullptr, const geometry::SafeSet* set = nullptr);

// The users' safetensors layout (BiLipNetParams::ToTensorFile) with
// __metadata__ "format": "bilipnet", "diffeocert_train_config": <config JSON>,
// and with config.sphere_world "sphere_world": SphereWorldToJson(disks).
// and "robot_radius": "<rho>" when the config's robot_radius is > 0.
TensorFile ModelTensorFile(const TrainResult& result);
void WriteModel(const std::string& path, const TrainResult& result);

}  // namespace diffeocert::train
