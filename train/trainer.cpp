#include "train/trainer.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "src/error.h"
#include "src/safetensors.h"
#include "train/bilipnet_gradient.h"

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using json = nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Columns per work item: fixed (not derived from the thread count) so the
// floating-point summation order, and hence the result, never depends on it.
constexpr int kChunk = 128;

// ---------------------------------------------------------------------------
// Portable random numbers: the standard distributions are not specified
// bit-for-bit, so draws are built from raw mt19937_64 output.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double StandardNormal(std::mt19937_64& rng) {
  // Box-Muller; u1 in (0, 1].
  const double u1 = 1.0 - Uniform01(rng), u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

uint64_t UniformIndex(std::mt19937_64& rng, uint64_t n) {
  // Rejection-free multiply-shift would need 128-bit; modulo bias at n ~ 1e4
  // is ~1e-15 and irrelevant for shuffling.
  return rng() % n;
}

// jax.nn.initializers.glorot_normal for a (rows, cols) kernel: variance
// scaling 1/fan_avg with a normal truncated to +-2 std, std corrected by the
// truncation factor (as Flax/JAX do).
MatrixXd GlorotNormal(int rows, int cols, std::mt19937_64& rng) {
  const double fan_avg = 0.5 * (rows + cols);
  const double stddev = std::sqrt(1.0 / fan_avg) / 0.87962566103423978;
  MatrixXd m(rows, cols);
  // Row-major draw order, like the C-order arrays of the reference.
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double v;
      do v = StandardNormal(rng);
      while (std::abs(v) > 2.0);
      m(r, c) = stddev * v;
    }
  return m;
}

// optax.cosine_onecycle_schedule.
double OneCycleRate(const TrainConfig& c, int64_t step, int64_t total) {
  const double peak = c.peak_learning_rate;
  const double init = peak / c.initial_div_factor;
  const double final = init / c.final_div_factor;
  const double warm = std::max<double>(1.0, c.warmup_fraction * static_cast<double>(total));
  const double t = static_cast<double>(step);
  auto cosine = [](double from, double to, double frac) {
    frac = std::clamp(frac, 0.0, 1.0);
    return to + (from - to) * 0.5 * (1.0 + std::cos(M_PI * frac));
  };
  if (t < warm) return cosine(init, peak, t / warm);
  const double rest = std::max(1.0, static_cast<double>(total) - warm);
  return cosine(peak, final, (t - warm) / rest);
}

// ---------------------------------------------------------------------------
// Training data in model coordinates with normalised labels and the per-sample
// weights that make a batch mean an unbiased estimate of
// safe_weight * mean_safe + unsafe_weight * mean_unsafe.
struct Prepared {
  MatrixXd x;          // 2 x N model coordinates
  VectorXd c;          // labels
  VectorXd w;          // weights
  std::vector<char> safe;
  VectorXd goal;       // model coordinates
  LabelScaling scaling;
  int n_safe = 0, n_unsafe = 0;
};

Prepared Prepare(const TrainConfig& config, const LabelledData& data) {
  data.CheckConsistent();
  const std::string& src = data.source.empty() ? std::string("training data") : data.source;
  Prepared p;
  const int n = data.size();
  p.n_safe = data.CountSafe();
  p.n_unsafe = n - p.n_safe;
  if (p.n_safe == 0) ThrowDataError(src + ": no safe samples (label 0)");
  if (p.n_unsafe == 0) ThrowDataError(src + ": no unsafe samples (label 1)");
  double cmin = kInf, cmax = -kInf;
  for (int i = 0; i < n; ++i) {
    if (!data.points.col(i).allFinite())
      ThrowDataError(src + ": point " + std::to_string(i) + " has non-finite coordinates");
    if (data.label[i] != LabelledData::kSafe) continue;
    if (!std::isfinite(data.cost[i]))
      ThrowDataError(src + ": safe sample " + std::to_string(i) + " has no finite cost-to-go");
    cmin = std::min(cmin, data.cost[i]);
    cmax = std::max(cmax, data.cost[i]);
  }
  p.scaling.cost_min = cmin;
  p.scaling.cost_max = cmax;
  p.scaling.unsafe_label = 1.0 + config.unsafe_delta;
  const double span = cmax > cmin ? cmax - cmin : 1.0;
  p.x = config.normalization.ToModel(MatrixXd(data.points));
  p.goal = config.normalization.ToModel(VectorXd(config.goal_world));
  p.c.resize(n);
  p.w.resize(n);
  p.safe.resize(n);
  const double ws = config.safe_weight * n / p.n_safe, wu = config.unsafe_weight * n / p.n_unsafe;
  for (int i = 0; i < n; ++i) {
    p.safe[i] = data.label[i] == LabelledData::kSafe;
    p.c[i] = p.safe[i] ? std::pow((data.cost[i] - cmin) / span, config.label_power)
                       : p.scaling.unsafe_label;
    p.w[i] = p.safe[i] ? ws : wu;
  }
  return p;
}

struct BatchLoss {
  double loss = 0, safe = 0, unsafe = 0;
  int safe_violations = 0, unsafe_violations = 0;
};

// Loss of the columns `idx` (weights w_i / scale) and, if grad is not null,
// its gradient w.r.t. the weights of `net` (goal included).
BatchLoss LossAndGradient(const DifferentiableBiLipNet& net, const Prepared& p, const int* idx,
                          int count, double scale, WeightGradient* grad, bool parallel) {
  const int n = net.dim();
  Tape goal_tape;
  MatrixXd goal_y;
  net.Forward(p.goal, &goal_y, grad ? &goal_tape : nullptr);
  const VectorXd ys = goal_y.col(0);
  const int chunks = (count + kChunk - 1) / kChunk;
  std::vector<BatchLoss> part(chunks);
  std::vector<WeightGradient> part_grad(grad ? chunks : 0);
  std::vector<VectorXd> part_dgoal(grad ? chunks : 0);
  auto run = [&](int c) {
    const int begin = c * kChunk, len = std::min(kChunk, count - begin);
    MatrixXd x(n, len);
    for (int i = 0; i < len; ++i) x.col(i) = p.x.col(idx[begin + i]);
    Tape tape;
    MatrixXd y;
    net.Forward(x, &y, grad ? &tape : nullptr);
    y.colwise() -= ys;
    const VectorXd v = y.colwise().squaredNorm().transpose() / (2.0 * n);
    VectorXd dv(len);
    BatchLoss& b = part[c];
    for (int i = 0; i < len; ++i) {
      const int k = idx[begin + i];
      const double w = p.w[k] * scale;
      double h;
      if (p.safe[k]) {
        h = std::max(v[i] - p.c[k], 0.0);
        b.safe += w * h * h;
        b.safe_violations += h > 0;
        dv[i] = 2.0 * w * h;
      } else {
        h = std::max(p.c[k] - v[i], 0.0);
        b.unsafe += w * h * h;
        b.unsafe_violations += v[i] < 1.0;
        dv[i] = -2.0 * w * h;
      }
    }
    b.loss = b.safe + b.unsafe;
    if (!grad) return;
    // V = |y - y*|^2 / (2n): dV/dy = (y - y*) / n; y* gets minus the sum.
    const MatrixXd dy = y.array().rowwise() * (dv.transpose().array() / n);
    part_dgoal[c] = -dy.rowwise().sum();
    part_grad[c] = net.ZeroWeightGradient();
    net.Backward(tape, dy, &part_grad[c]);
  };
  if (parallel && chunks > 1) {
    tbb::parallel_for(0, chunks, run);
  } else {
    for (int c = 0; c < chunks; ++c) run(c);
  }
  BatchLoss total;
  VectorXd dgoal = VectorXd::Zero(n);
  for (int c = 0; c < chunks; ++c) {
    total.loss += part[c].loss;
    total.safe += part[c].safe;
    total.unsafe += part[c].unsafe;
    total.safe_violations += part[c].safe_violations;
    total.unsafe_violations += part[c].unsafe_violations;
    if (grad) {
      *grad += part_grad[c];
      dgoal += part_dgoal[c];
    }
  }
  if (grad) net.Backward(goal_tape, dgoal, grad);
  return total;
}

// Dense boundary samples and an interior grid, evaluated on demand.
class CoverageProbe {
 public:
  CoverageProbe(const geometry::SafeSet& set, const Eigen::Vector2d& goal_world,
                const Normalization& normalization, int boundary_samples, double grid_step)
      : goal_(normalization.ToModel(VectorXd(goal_world))) {
    DC_THROW_UNLESS(boundary_samples >= 1 && grid_step > 0);
    const std::vector<geometry::Point2> b = set.SampleBoundary(boundary_samples);
    boundary_world_.resize(2, b.size());
    for (size_t i = 0; i < b.size(); ++i) boundary_world_.col(i) = b[i];
    boundary_ = normalization.ToModel(boundary_world_);
    const geometry::Box box = set.BoundingBox();
    std::vector<geometry::Point2> g;
    for (double x = box.lo.x() + 0.5 * grid_step; x < box.hi.x(); x += grid_step)
      for (double y = box.lo.y() + 0.5 * grid_step; y < box.hi.y(); y += grid_step) {
        const geometry::Point2 q(x, y);
        if (set.Locate(q) == geometry::Location::kInside) g.push_back(q);
      }
    MatrixXd gw(2, g.size());
    for (size_t i = 0; i < g.size(); ++i) gw.col(i) = g[i];
    grid_ = normalization.ToModel(gw);
  }

  CoverageEstimate Estimate(const DifferentiableBiLipNet& net, bool parallel) const {
    CoverageEstimate e;
    const VectorXd ys = net.Evaluate(goal_).col(0);
    const VectorXd rb = Distances(net, boundary_, ys, parallel);
    Eigen::Index at = 0;
    e.r_star = rb.size() ? rb.minCoeff(&at) : kInf;
    if (rb.size()) e.r_star_witness = boundary_world_.col(at);
    const VectorXd rg = Distances(net, grid_, ys, parallel);
    e.grid_points = static_cast<int>(rg.size());
    e.covered = static_cast<int>((rg.array() < e.r_star).count());
    e.coverage = e.grid_points ? static_cast<double>(e.covered) / e.grid_points : 0.0;
    return e;
  }

 private:
  static VectorXd Distances(const DifferentiableBiLipNet& net, const MatrixXd& x, const VectorXd& ys,
                            bool parallel) {
    const int n = static_cast<int>(x.cols());
    VectorXd out(n);
    const int chunk = 1024, chunks = (n + chunk - 1) / chunk;
    auto run = [&](int c) {
      const int b = c * chunk, len = std::min(chunk, n - b);
      MatrixXd y = net.Evaluate(x.middleCols(b, len));
      y.colwise() -= ys;
      out.segment(b, len) = y.colwise().norm().transpose();
    };
    if (parallel) tbb::parallel_for(0, chunks, run);
    else
      for (int c = 0; c < chunks; ++c) run(c);
    return out;
  }

  VectorXd goal_;
  MatrixXd boundary_world_, boundary_, grid_;
};

// ---------------------------------------------------------------------------
// JSON helpers: strict (unknown keys and wrong types are errors).
[[noreturn]] void JsonFail(const std::string& source, const std::string& key, const std::string& what) {
  ThrowDataError(source + ": " + key + ": " + what);
}

double GetNumber(const json& j, const std::string& src, const std::string& key) {
  if (!j.is_number()) JsonFail(src, key, "expected a number");
  return j.get<double>();
}
int64_t GetInt(const json& j, const std::string& src, const std::string& key) {
  if (!j.is_number_integer()) JsonFail(src, key, "expected an integer");
  return j.get<int64_t>();
}
std::string GetString(const json& j, const std::string& src, const std::string& key) {
  if (!j.is_string()) JsonFail(src, key, "expected a string");
  return j.get<std::string>();
}
std::vector<double> GetNumbers(const json& j, const std::string& src, const std::string& key) {
  if (!j.is_array()) JsonFail(src, key, "expected an array of numbers");
  std::vector<double> v;
  for (const auto& e : j) v.push_back(GetNumber(e, src, key));
  return v;
}
Eigen::Vector2d GetPoint(const json& j, const std::string& src, const std::string& key) {
  const std::vector<double> v = GetNumbers(j, src, key);
  if (v.size() != 2) JsonFail(src, key, "expected [x, y]");
  return Eigen::Vector2d(v[0], v[1]);
}

json BoxJson(const Box& b) { return json{{"lo", {b.lo.x(), b.lo.y()}}, {"hi", {b.hi.x(), b.hi.y()}}}; }

json DataJson(const DataGenerationOptions& d) {
  json j;
  j["labels"] = LabelSourceName(d.labels);
  j["safe_samples"] = d.safe_samples;
  j["boundary_samples"] = d.boundary_samples;
  j["outside_samples"] = d.outside_samples;
  j["near_boundary_samples"] = d.near_boundary_samples;
  j["near_boundary_band"] = d.near_boundary_band;
  j["box"] = d.box ? BoxJson(*d.box) : json(nullptr);
  j["rrt_step"] = d.rrt_step;
  j["rrt_max_iterations"] = d.rrt_max_iterations;
  j["seed"] = d.seed;
  return j;
}

DataGenerationOptions DataFromJson(const json& j, const std::string& src) {
  if (!j.is_object()) JsonFail(src, "data", "expected an object");
  DataGenerationOptions d = DefaultTrainingData();
  for (const auto& [key, v] : j.items()) {
    const std::string k = "data." + key;
    if (key == "labels") {
      const std::string s = GetString(v, src, k);
      if (s != "rrt" && s != "geodesic") JsonFail(src, k, "expected \"rrt\" or \"geodesic\"");
      d.labels = ParseLabelSource(s);
    } else if (key == "safe_samples") {
      d.safe_samples = static_cast<int>(GetInt(v, src, k));
    } else if (key == "boundary_samples") {
      d.boundary_samples = static_cast<int>(GetInt(v, src, k));
    } else if (key == "outside_samples") {
      d.outside_samples = static_cast<int>(GetInt(v, src, k));
    } else if (key == "near_boundary_samples") {
      d.near_boundary_samples = static_cast<int>(GetInt(v, src, k));
    } else if (key == "near_boundary_band") {
      d.near_boundary_band = GetNumber(v, src, k);
    } else if (key == "box") {
      if (v.is_null()) continue;
      if (!v.is_object() || !v.contains("lo") || !v.contains("hi") || v.size() != 2)
        JsonFail(src, k, "expected {\"lo\": [x, y], \"hi\": [x, y]} or null");
      d.box = Box{GetPoint(v["lo"], src, k + ".lo"), GetPoint(v["hi"], src, k + ".hi")};
    } else if (key == "rrt_step") {
      d.rrt_step = GetNumber(v, src, k);
    } else if (key == "rrt_max_iterations") {
      d.rrt_max_iterations = GetInt(v, src, k);
    } else if (key == "seed") {
      if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
        JsonFail(src, k, "expected a non-negative integer");
      d.seed = v.get<uint64_t>();
    } else {
      JsonFail(src, k, "unknown key");
    }
  }
  return d;
}

json LogJson(const EpochLog& e) {
  json j;
  j["epoch"] = e.epoch;
  j["steps"] = e.steps;
  j["loss"] = e.loss;
  j["loss_safe"] = e.loss_safe;
  j["loss_unsafe"] = e.loss_unsafe;
  j["learning_rate"] = e.learning_rate;
  j["seconds"] = e.seconds;
  j["mu"] = e.mu;
  j["nu"] = e.nu;
  if (std::isfinite(e.r_star)) j["r_star_estimate"] = e.r_star;
  if (std::isfinite(e.coverage)) j["coverage_estimate"] = e.coverage;
  return j;
}

}  // namespace

// ---------------------------------------------------------------------------
DataGenerationOptions DefaultTrainingData() {
  DataGenerationOptions d;
  d.labels = LabelSource::kGeodesic;
  d.safe_samples = 5000;
  d.boundary_samples = 5000;
  d.outside_samples = 2000;
  d.near_boundary_samples = 2000;
  d.near_boundary_band = 0.3;
  d.seed = 1;
  return d;
}

void TrainConfig::Validate() const {
  auto bad = [](const std::string& field, const std::string& what) {
    ThrowUsageError("train config: " + field + ": " + what);
  };
  if (depth < 1) bad("depth", "must be >= 1");
  if (units.empty()) bad("units", "needs at least one sublayer");
  for (int u : units)
    if (u < 1) bad("units", "every entry must be >= 1");
  if (!(init_mu > 0) || !std::isfinite(init_mu)) bad("init_mu", "must be finite and > 0");
  if (!(init_nu > init_mu) || !std::isfinite(init_nu)) bad("init_nu", "must be finite and > init_mu");
  if (epochs < 1) bad("epochs", "must be >= 1");
  if (batch_size < 1) bad("batch_size", "must be >= 1");
  if (!(peak_learning_rate > 0) || !std::isfinite(peak_learning_rate))
    bad("peak_learning_rate", "must be finite and > 0");
  if (!(warmup_fraction >= 0 && warmup_fraction <= 1)) bad("warmup_fraction", "must be in [0, 1]");
  if (!(initial_div_factor >= 1)) bad("initial_div_factor", "must be >= 1");
  if (!(final_div_factor >= 1)) bad("final_div_factor", "must be >= 1");
  if (!(adam_beta1 >= 0 && adam_beta1 < 1)) bad("adam_beta1", "must be in [0, 1)");
  if (!(adam_beta2 >= 0 && adam_beta2 < 1)) bad("adam_beta2", "must be in [0, 1)");
  if (!(adam_epsilon > 0)) bad("adam_epsilon", "must be > 0");
  if (threads < 1) bad("threads", "must be >= 1");
  if (!(unsafe_delta > 0) || !std::isfinite(unsafe_delta)) bad("unsafe_delta", "must be finite and > 0");
  if (!(label_power > 0) || !std::isfinite(label_power)) bad("label_power", "must be finite and > 0");
  if (!(safe_weight >= 0) || !(unsafe_weight >= 0) || !std::isfinite(safe_weight + unsafe_weight))
    bad("safe_weight/unsafe_weight", "must be finite and >= 0");
  if (!goal_world.allFinite()) bad("goal_world", "must be finite");
  if (normalization.scale.size() != 2 || normalization.offset.size() != 2)
    bad("normalization", "needs 2 scales and 2 offsets");
  if (!normalization.scale.allFinite() || !normalization.offset.allFinite() ||
      (normalization.scale.array() == 0).any())
    bad("normalization", "scales must be finite and non-zero, offsets finite");
  if (data.safe_samples < 1) bad("data.safe_samples", "must be >= 1");
  if (data.boundary_samples < 0 || data.outside_samples < 0 || data.near_boundary_samples < 0)
    bad("data", "sample counts must be >= 0");
  if (!(data.near_boundary_band > 0)) bad("data.near_boundary_band", "must be > 0");
  if (!(data.rrt_step > 0)) bad("data.rrt_step", "must be > 0");
  if (log_every < 1) bad("log_every", "must be >= 1");
  if (coverage_every < 0) bad("coverage_every", "must be >= 0");
  if (coverage_boundary_samples < 1) bad("coverage_boundary_samples", "must be >= 1");
  if (!(coverage_grid_step > 0)) bad("coverage_grid_step", "must be > 0");
}

std::string TrainConfigToJson(const TrainConfig& c, int indent) {
  json j;
  j["model"] = "bilipnet";
  j["variant"] = "logmu-logtau";
  j["activation"] = "relu";
  j["depth"] = c.depth;
  j["units"] = c.units;
  j["init_mu"] = c.init_mu;
  j["init_nu"] = c.init_nu;
  j["epochs"] = c.epochs;
  j["batch_size"] = c.batch_size;
  j["peak_learning_rate"] = c.peak_learning_rate;
  j["warmup_fraction"] = c.warmup_fraction;
  j["initial_div_factor"] = c.initial_div_factor;
  j["final_div_factor"] = c.final_div_factor;
  j["adam_beta1"] = c.adam_beta1;
  j["adam_beta2"] = c.adam_beta2;
  j["adam_epsilon"] = c.adam_epsilon;
  j["seed"] = c.seed;
  j["threads"] = c.threads;
  j["unsafe_delta"] = c.unsafe_delta;
  j["label_power"] = c.label_power;
  j["safe_weight"] = c.safe_weight;
  j["unsafe_weight"] = c.unsafe_weight;
  j["safe_set"] = c.safe_set;
  j["data_file"] = c.data_file;
  j["data"] = DataJson(c.data);
  j["goal_world"] = {c.goal_world.x(), c.goal_world.y()};
  j["normalization"] = {
      {"scale", {c.normalization.scale(0), c.normalization.scale(1)}},
      {"offset", {c.normalization.offset(0), c.normalization.offset(1)}}};
  j["log_every"] = c.log_every;
  j["coverage_every"] = c.coverage_every;
  j["coverage_boundary_samples"] = c.coverage_boundary_samples;
  j["coverage_grid_step"] = c.coverage_grid_step;
  return j.dump(indent);
}

TrainConfig TrainConfigFromJson(const std::string& text, const std::string& src) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    ThrowDataError(src + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) ThrowDataError(src + ": expected a JSON object");
  TrainConfig c;
  for (const auto& [key, v] : j.items()) {
    if (key == "model") {
      if (GetString(v, src, key) != "bilipnet") JsonFail(src, key, "only \"bilipnet\" is supported");
    } else if (key == "variant") {
      if (GetString(v, src, key) != "logmu-logtau")
        JsonFail(src, key, "only \"logmu-logtau\" is trained");
    } else if (key == "activation") {
      if (GetString(v, src, key) != "relu") JsonFail(src, key, "only \"relu\" is supported");
    } else if (key == "depth") {
      c.depth = static_cast<int>(GetInt(v, src, key));
    } else if (key == "units") {
      if (!v.is_array()) JsonFail(src, key, "expected an array of integers");
      c.units.clear();
      for (const auto& e : v) c.units.push_back(static_cast<int>(GetInt(e, src, key)));
    } else if (key == "init_mu") {
      c.init_mu = GetNumber(v, src, key);
    } else if (key == "init_nu") {
      c.init_nu = GetNumber(v, src, key);
    } else if (key == "epochs") {
      c.epochs = static_cast<int>(GetInt(v, src, key));
    } else if (key == "batch_size") {
      c.batch_size = static_cast<int>(GetInt(v, src, key));
    } else if (key == "peak_learning_rate") {
      c.peak_learning_rate = GetNumber(v, src, key);
    } else if (key == "warmup_fraction") {
      c.warmup_fraction = GetNumber(v, src, key);
    } else if (key == "initial_div_factor") {
      c.initial_div_factor = GetNumber(v, src, key);
    } else if (key == "final_div_factor") {
      c.final_div_factor = GetNumber(v, src, key);
    } else if (key == "adam_beta1") {
      c.adam_beta1 = GetNumber(v, src, key);
    } else if (key == "adam_beta2") {
      c.adam_beta2 = GetNumber(v, src, key);
    } else if (key == "adam_epsilon") {
      c.adam_epsilon = GetNumber(v, src, key);
    } else if (key == "seed") {
      if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
        JsonFail(src, key, "expected a non-negative integer");
      c.seed = v.get<uint64_t>();
    } else if (key == "threads") {
      c.threads = static_cast<int>(GetInt(v, src, key));
    } else if (key == "unsafe_delta") {
      c.unsafe_delta = GetNumber(v, src, key);
    } else if (key == "label_power") {
      c.label_power = GetNumber(v, src, key);
    } else if (key == "safe_weight") {
      c.safe_weight = GetNumber(v, src, key);
    } else if (key == "unsafe_weight") {
      c.unsafe_weight = GetNumber(v, src, key);
    } else if (key == "safe_set") {
      c.safe_set = GetString(v, src, key);
    } else if (key == "data_file") {
      c.data_file = GetString(v, src, key);
    } else if (key == "data") {
      c.data = DataFromJson(v, src);
    } else if (key == "goal_world") {
      c.goal_world = GetPoint(v, src, key);
    } else if (key == "normalization") {
      if (!v.is_object()) JsonFail(src, key, "expected {\"scale\": [..], \"offset\": [..]}");
      for (const auto& [nk, nv] : v.items())
        if (nk != "scale" && nk != "offset") JsonFail(src, key + "." + nk, "unknown key");
      std::vector<double> scale = {1.0 / 16.0}, offset = {0.5};
      if (v.contains("scale")) scale = GetNumbers(v["scale"], src, key + ".scale");
      if (v.contains("offset")) offset = GetNumbers(v["offset"], src, key + ".offset");
      try {
        c.normalization = Normalization::FromLists(scale, offset, 2);
      } catch (const Error& e) {
        JsonFail(src, key, e.what());
      }
    } else if (key == "log_every") {
      c.log_every = static_cast<int>(GetInt(v, src, key));
    } else if (key == "coverage_every") {
      c.coverage_every = static_cast<int>(GetInt(v, src, key));
    } else if (key == "coverage_boundary_samples") {
      c.coverage_boundary_samples = static_cast<int>(GetInt(v, src, key));
    } else if (key == "coverage_grid_step") {
      c.coverage_grid_step = GetNumber(v, src, key);
    } else {
      JsonFail(src, key, "unknown key");
    }
  }
  try {
    c.Validate();
  } catch (const Error& e) {
    ThrowDataError(src + ": " + e.what());
  }
  return c;
}

TrainConfig ReadTrainConfig(const std::string& path) {
  return TrainConfigFromJson(ReadFileToString(path), path);
}

// ---------------------------------------------------------------------------
BiLipNetParams InitialParams(const TrainConfig& config, uint64_t seed) {
  config.Validate();
  std::mt19937_64 rng(seed);
  const int n = 2, D = config.depth;
  BiLipNetParams p;
  p.dim = n;
  p.units = config.units;
  p.variant = BiLipVariant::kLogMuLogTau;
  const double mu = std::pow(config.init_mu, 1.0 / D), nu = std::pow(config.init_nu, 1.0 / D);
  int sum_units = 0;
  for (int u : config.units) sum_units += u;
  // Same order as the reference's parameter creation: uni_k, then mon_k.
  for (int k = 0; k <= D; ++k) {
    UniLayerParams u;
    u.W = GlorotNormal(n, n, rng);
    u.a = u.W.norm();
    u.b = VectorXd::Zero(n);
    p.uni.push_back(std::move(u));
    if (k == D) break;
    MonLayerParams m;
    m.logtau = std::log(nu / mu);
    m.logmu = std::log(mu);
    m.by = VectorXd::Zero(n);
    m.Fq = GlorotNormal(n, sum_units, rng);
    m.fq = m.Fq.norm();
    for (size_t j = 0; j < config.units.size(); ++j) {
      const int nj = config.units[j], np = j == 0 ? 0 : config.units[j - 1];
      m.Fab.push_back(GlorotNormal(nj + np, nj, rng));
      m.fab.push_back(m.Fab.back().norm());
      m.b.push_back(VectorXd::Zero(nj));
    }
    p.mon.push_back(std::move(m));
  }
  return p;
}

LabelledData MakeTrainingData(const TrainConfig& config, const geometry::SafeSet& set) {
  config.Validate();
  if (config.data_file.empty()) return GenerateLabelledData(set, config.goal_world, config.data);
  LabelledData d = ReadLabelledData(config.data_file);
  if (config.data.outside_samples > 0 || config.data.near_boundary_samples > 0) {
    std::mt19937_64 rng(config.data.seed);
    const Box box = config.data.box ? *config.data.box : set.BoundingBox();
    d.Append(SampleUnsafe(set, config.data.outside_samples, config.data.near_boundary_samples,
                          config.data.near_boundary_band, box, rng));
  }
  return d;
}

LossBreakdown EvaluateLoss(const TrainConfig& config, const BiLipNetParams& params,
                           const LabelledData& data_world, BiLipNetParams* gradient) {
  const Prepared p = Prepare(config, data_world);
  const DifferentiableBiLipNet net(params);
  std::vector<int> idx(p.x.cols());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  WeightGradient wg;
  if (gradient) wg = net.ZeroWeightGradient();
  const BatchLoss b = LossAndGradient(net, p, idx.data(), static_cast<int>(idx.size()),
                                      1.0 / static_cast<double>(idx.size()),
                                      gradient ? &wg : nullptr, false);
  if (gradient) *gradient = net.ParamGradient(wg);
  return LossBreakdown{b.loss, b.safe, b.unsafe, b.safe_violations, b.unsafe_violations};
}

CoverageEstimate EstimateCoverage(const BiLipNetParams& params, const geometry::SafeSet& set,
                                  const Eigen::Vector2d& goal_world, const Normalization& normalization,
                                  int boundary_samples, double grid_step) {
  const CoverageProbe probe(set, goal_world, normalization, boundary_samples, grid_step);
  return probe.Estimate(DifferentiableBiLipNet(params), true);
}

TrainResult Train(const TrainConfig& config, const LabelledData& data_world,
                  std::function<void(const EpochLog&)> progress,
                  const geometry::SafeSet* coverage_set) {
  config.Validate();
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(config.threads));
  const bool parallel = config.threads > 1;
  const Prepared prep = Prepare(config, data_world);
  std::unique_ptr<CoverageProbe> probe;
  if (coverage_set)
    probe = std::make_unique<CoverageProbe>(*coverage_set, config.goal_world, config.normalization,
                                            config.coverage_boundary_samples,
                                            config.coverage_grid_step);

  TrainResult result;
  result.config_json = TrainConfigToJson(config, -1);
  result.labels = prep.scaling;
  result.safe_samples = prep.n_safe;
  result.unsafe_samples = prep.n_unsafe;

  // Independent streams for initialisation and shuffling.
  std::mt19937_64 shuffle_rng(config.seed * 0x9E3779B97F4A7C15ull + 1);
  BiLipNetParams params = InitialParams(config, config.seed);
  VectorXd theta = FlattenParams(params);
  VectorXd m1 = VectorXd::Zero(theta.size()), m2 = VectorXd::Zero(theta.size());

  const int N = static_cast<int>(prep.x.cols());
  const int B = std::min(config.batch_size, N);
  const int steps_per_epoch = (N + B - 1) / B;
  const int64_t total_steps = static_cast<int64_t>(steps_per_epoch) * config.epochs;
  std::vector<int> perm(N);
  for (int i = 0; i < N; ++i) perm[i] = i;
  int64_t step = 0;
  double lr = 0;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    for (int i = N - 1; i > 0; --i)
      std::swap(perm[i], perm[UniformIndex(shuffle_rng, static_cast<uint64_t>(i) + 1)]);
    double sum_loss = 0, sum_safe = 0, sum_unsafe = 0;
    for (int s = 0; s < steps_per_epoch; ++s) {
      const int begin = s * B, count = std::min(B, N - begin);
      const DifferentiableBiLipNet net(params, parallel);
      WeightGradient wg = net.ZeroWeightGradient();
      const BatchLoss bl = LossAndGradient(net, prep, perm.data() + begin, count, 1.0 / count, &wg,
                                           parallel);
      if (!std::isfinite(bl.loss))
        ThrowInternal("training diverged at epoch " + std::to_string(epoch) +
                      " (loss is not finite); lower peak_learning_rate");
      sum_loss += bl.loss * count;
      sum_safe += bl.safe * count;
      sum_unsafe += bl.unsafe * count;
      const VectorXd grad = FlattenParams(net.ParamGradient(wg, parallel));
      // Adam (bias-corrected, eps outside the square root as in optax).
      ++step;
      lr = OneCycleRate(config, step - 1, total_steps);
      const double b1 = config.adam_beta1, b2 = config.adam_beta2;
      m1 = b1 * m1 + (1 - b1) * grad;
      m2 = b2 * m2 + (1 - b2) * grad.cwiseAbs2();
      const double c1 = 1 - std::pow(b1, static_cast<double>(step));
      const double c2 = 1 - std::pow(b2, static_cast<double>(step));
      theta.array() -= lr * (m1.array() / c1) / ((m2.array() / c2).sqrt() + config.adam_epsilon);
      UnflattenParams(theta, &params);
    }
    const bool last = epoch == config.epochs;
    if (!last && epoch % config.log_every != 0) continue;
    EpochLog e;
    e.epoch = epoch;
    e.steps = step;
    e.loss = sum_loss / N;
    e.loss_safe = sum_safe / N;
    e.loss_unsafe = sum_unsafe / N;
    e.learning_rate = lr;
    e.mu = StructuralMu(params);
    e.nu = StructuralNu(params);
    if (probe && (last || (config.coverage_every > 0 && epoch % config.coverage_every == 0))) {
      const CoverageEstimate c = probe->Estimate(DifferentiableBiLipNet(params, parallel), parallel);
      e.r_star = c.r_star;
      e.coverage = c.coverage;
    }
    e.seconds = elapsed();
    result.log.push_back(e);
    if (progress) progress(e);
  }
  result.steps = step;
  // Exact loss of the final parameters over all data.
  {
    const DifferentiableBiLipNet net(params, parallel);
    std::vector<int> idx(N);
    for (int i = 0; i < N; ++i) idx[i] = i;
    const BatchLoss b = LossAndGradient(net, prep, idx.data(), N, 1.0 / N, nullptr, parallel);
    result.final_loss = b.loss;
    result.final_loss_safe = b.safe;
    result.final_loss_unsafe = b.unsafe;
    result.safe_violations = b.safe_violations;
    result.unsafe_violations = b.unsafe_violations;
  }
  params.metadata.clear();
  params.metadata["format"] = "bilipnet";
  params.metadata["diffeocert_train_config"] = result.config_json;
  result.params = std::move(params);
  result.seconds = elapsed();
  return result;
}

TensorFile ModelTensorFile(const TrainResult& result) {
  BiLipNetParams p = result.params;
  p.metadata["format"] = "bilipnet";
  p.metadata["diffeocert_train_config"] = result.config_json;
  return p.ToTensorFile();
}

void WriteModel(const std::string& path, const TrainResult& result) {
  WriteSafetensors(path, ModelTensorFile(result));
}

std::string TrainingLogJsonLines(const std::vector<EpochLog>& log) {
  std::string out;
  for (const EpochLog& e : log) out += LogJson(e).dump() + "\n";
  return out;
}

void WriteTrainingLog(const std::string& path, const std::vector<EpochLog>& log) {
  WriteFileAtomically(path, TrainingLogJsonLines(log));
}

}  // namespace diffeocert::train
