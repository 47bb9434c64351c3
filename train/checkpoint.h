// Training checkpoints: everything a run needs to continue bit-for-bit (the
// flat parameters, Adam's moments and step, the epoch, the log so far), plus
// the configuration and a hash of the training data to refuse a mismatched
// resume. Stored as safetensors (F64 tensors "theta", "adam_m1", "adam_m2";
// the rest in __metadata__, "format": "diffeocert-train-checkpoint").
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <diffeocert/src/labelled_data.h>
#include <diffeocert/train/adam.h>
#include <diffeocert/train/training_log.h>

namespace diffeocert::train {

struct TrainCheckpoint {
  std::string config_json;  // RecordedTrainConfigJson(config) of the run
  std::string data_sha256;  // TrainingDataHash of its data
  int epoch = 0;            // epochs completed
  Eigen::VectorXd theta;    // FlattenParams order
  AdamState adam;
  std::vector<EpochLog> log;
  double seconds = 0;      // training wall time so far
  double cpu_seconds = 0;  // process CPU time so far
};

// SHA-256 over the points, labels and costs (exact bytes).
std::string TrainingDataHash(const LabelledData& data);

void WriteCheckpoint(const std::string& path, const TrainCheckpoint& checkpoint);  // atomically
// Error(kNoInput) if missing, Error(kDataError) "<path>: <what>" if it is not a checkpoint.
TrainCheckpoint ReadCheckpoint(const std::string& path);

}  // namespace diffeocert::train
