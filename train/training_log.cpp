#include <diffeocert/train/training_log.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::train {

using json = nlohmann::json;

namespace {

// The log's fields, listed once for writing and reading.
template <typename E, typename V>
void LogFields(E& e, V&& v) {
  v("epoch", e.epoch);
  v("steps", e.steps);
  v("loss", e.loss);
  v("loss_safe", e.loss_safe);
  v("loss_unsafe", e.loss_unsafe);
  v("distortion", e.distortion);
  v("demo", e.demo);
  v("learning_rate", e.learning_rate);
  v("seconds", e.seconds);
  v("mu", e.mu);
  v("nu", e.nu);
  v("r_star_estimate", e.r_star);
  v("coverage_estimate", e.coverage);
  v("sigma_min_sampled", e.sigma_min);
  v("sigma_max_sampled", e.sigma_max);
  v("kappa_local_sampled", e.kappa_local);
  v("velocity_bound_world_sampled", e.velocity_bound_world);
  v("loss_disks", e.loss_disks);
  v("disk_min_gap", e.disk_min_gap);
  v("disk_ball_room", e.disk_ball_room);
}

}  // namespace

std::string EpochLogJson(const EpochLog& e) {
  json j = json::object();
  LogFields(e, [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) return;
    }
    j[name] = value;
  });
  return j.dump();
}

EpochLog EpochLogFromJson(const std::string& line, const std::string& source) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& ex) {
    ThrowDataError(source + ": training log: not valid JSON (" + std::string(ex.what()) + ")");
  }
  if (!j.is_object()) ThrowDataError(source + ": training log: expected one object per line");
  EpochLog e;
  LogFields(e, [&](const char* name, auto& value) {
    if (!j.contains(name)) return;
    if (!j[name].is_number()) ThrowDataError(source + ": training log: " + name + ": expected a number");
    value = j[name].get<std::decay_t<decltype(value)>>();
  });
  return e;
}

std::string TrainingLogJsonLines(const std::vector<EpochLog>& log) {
  std::string out;
  for (const EpochLog& e : log) out += EpochLogJson(e) + "\n";
  return out;
}

std::vector<EpochLog> ParseTrainingLog(const std::string& text, const std::string& source) {
  std::vector<EpochLog> log;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) log.push_back(EpochLogFromJson(line, source));
  return log;
}

void WriteTrainingLog(const std::string& path, const std::vector<EpochLog>& log) {
  WriteFileAtomically(path, TrainingLogJsonLines(log));
}

}  // namespace diffeocert::train
