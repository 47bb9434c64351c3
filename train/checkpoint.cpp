#include <diffeocert/train/checkpoint.h>

#include <cstring>

#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert::train {

namespace {

constexpr const char* kFormat = "diffeocert-train-checkpoint";

Tensor VectorTensor(const Eigen::VectorXd& v) {
  Tensor t;
  t.shape = {static_cast<int64_t>(v.size())};
  t.values.assign(v.data(), v.data() + v.size());
  t.dtype = "F64";
  return t;
}

Eigen::VectorXd TensorVector(const TensorFile& f, const std::string& name, const std::string& path) {
  const auto it = f.tensors.find(name);
  if (it == f.tensors.end()) ThrowDataError(path + ": checkpoint: missing tensor " + name);
  if (it->second.shape.size() != 1 || it->second.dtype != "F64")
    ThrowDataError(path + ": checkpoint: tensor " + name + ": expected a 1-D F64 tensor");
  return Eigen::Map<const Eigen::VectorXd>(it->second.values.data(),
                                           static_cast<Eigen::Index>(it->second.values.size()));
}

const std::string& Meta(const TensorFile& f, const std::string& key, const std::string& path) {
  const auto it = f.metadata.find(key);
  if (it == f.metadata.end()) ThrowDataError(path + ": checkpoint: missing metadata " + key);
  return it->second;
}

int64_t MetaInteger(const TensorFile& f, const std::string& key, const std::string& path) {
  const std::string& s = Meta(f, key, path);
  size_t used = 0;
  int64_t v = 0;
  try {
    v = std::stoll(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size() || v < 0)
    ThrowDataError(path + ": checkpoint: metadata " + key + ": expected a count");
  return v;
}

// Doubles are kept exactly as their bit patterns (hex), not as decimal text.
std::string DoubleBits(double x) {
  uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(u));
  return buf;
}

double BitsDouble(const std::string& s, const std::string& what) {
  if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
    ThrowDataError(what + ": expected 16 hex digits");
  const uint64_t u = std::stoull(s, nullptr, 16);
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

}  // namespace

std::string TrainingDataHash(const LabelledData& data) {
  std::string bytes;
  auto add = [&](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const int64_t n = data.size();
  add(&n, sizeof n);
  add(data.points.data(), sizeof(double) * static_cast<size_t>(data.points.size()));
  add(data.label.data(), sizeof(int) * static_cast<size_t>(data.label.size()));
  add(data.cost.data(), sizeof(double) * static_cast<size_t>(data.cost.size()));
  return Sha256Hex(bytes);
}

void WriteCheckpoint(const std::string& path, const TrainCheckpoint& c) {
  TensorFile f;
  f.tensors["theta"] = VectorTensor(c.theta);
  f.tensors["adam_m1"] = VectorTensor(c.adam.m1);
  f.tensors["adam_m2"] = VectorTensor(c.adam.m2);
  f.metadata["format"] = kFormat;
  f.metadata["config"] = c.config_json;
  f.metadata["data_sha256"] = c.data_sha256;
  f.metadata["epoch"] = std::to_string(c.epoch);
  f.metadata["adam_step"] = std::to_string(c.adam.step);
  f.metadata["seconds"] = DoubleBits(c.seconds);
  f.metadata["cpu_seconds"] = DoubleBits(c.cpu_seconds);
  f.metadata["log"] = TrainingLogJsonLines(c.log);
  WriteSafetensors(path, f, "F64");
}

TrainCheckpoint ReadCheckpoint(const std::string& path) {
  const TensorFile f = ReadSafetensors(path);
  const auto fmt = f.metadata.find("format");
  if (fmt == f.metadata.end() || fmt->second != kFormat)
    ThrowDataError(path + ": not a training checkpoint (metadata format is not \"" + std::string(kFormat) + "\")");
  TrainCheckpoint c;
  c.config_json = Meta(f, "config", path);
  c.data_sha256 = Meta(f, "data_sha256", path);
  c.epoch = static_cast<int>(MetaInteger(f, "epoch", path));
  c.adam.step = MetaInteger(f, "adam_step", path);
  c.seconds = BitsDouble(Meta(f, "seconds", path), path + ": checkpoint: metadata seconds");
  c.cpu_seconds = BitsDouble(Meta(f, "cpu_seconds", path), path + ": checkpoint: metadata cpu_seconds");
  c.log = ParseTrainingLog(Meta(f, "log", path), path);
  c.theta = TensorVector(f, "theta", path);
  c.adam.m1 = TensorVector(f, "adam_m1", path);
  c.adam.m2 = TensorVector(f, "adam_m2", path);
  if (c.adam.m1.size() != c.theta.size() || c.adam.m2.size() != c.theta.size())
    ThrowDataError(path + ": checkpoint: adam_m1, adam_m2 and theta differ in size");
  return c;
}

}  // namespace diffeocert::train
