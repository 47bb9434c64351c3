#include <diffeocert/src/bilipnet_params.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>

#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert {

const char* VariantName(BiLipVariant v) { return v == BiLipVariant::kLogMuLogTau ? "logmu-logtau" : "lognu-tau"; }

int64_t BiLipNetParams::ParameterCount() const {
  int64_t count = 0;
  for (const auto& u : uni) count += u.W.size() + 1 + u.b.size();
  for (const auto& m : mon) {
    count += m.by.size() + m.Fq.size() + 1;
    for (size_t j = 0; j < m.Fab.size(); ++j) count += m.Fab[j].size() + 1 + m.b[j].size();
    count += variant == BiLipVariant::kLogMuLogTau ? 2 : 1;
  }
  return count;
}

double BiLipNetParams::LayerMu(int k) const {
  const MonLayerParams& m = mon.at(k);
  if (variant == BiLipVariant::kLogMuLogTau) return std::exp(m.logmu);
  return std::exp(m.lognu) / std::pow(tau, 1.0 / depth());
}

double BiLipNetParams::LayerNu(int k) const {
  const MonLayerParams& m = mon.at(k);
  if (variant == BiLipVariant::kLogMuLogTau) return std::exp(m.logmu) * std::exp(m.logtau);
  return std::exp(m.lognu);
}

namespace {

struct LayerTensors {
  std::map<std::string, const Tensor*> by_name;
  std::map<std::string, std::string> full_name;  // for messages
};

// Splits "params.BiLipBlock.mon_3.Fab1" or "mon_3/Fab1" into ("mon_3", "Fab1").
bool SplitName(const std::string& name, std::string* layer, std::string* param) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : name) {
    if (c == '.' || c == '/') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  parts.push_back(cur);
  size_t i = 0;
  if (i < parts.size() && parts[i] == "params") ++i;
  if (i < parts.size() && parts[i] == "BiLipBlock") ++i;
  if (parts.size() - i != 2) return false;
  *layer = parts[i];
  *param = parts[i + 1];
  return true;
}

// The parameters a layer of each kind may hold (Fab<j>, fab<j>, b<j> for every sublayer j).
bool KnownParameter(const std::string& kind, const std::string& param) {
  static const std::regex kUni("W|a|b");
  static const std::regex kMon("by|Fq|fq|logmu|logtau|lognu|(Fab|fab|b)[0-9]+");
  return std::regex_match(param, kind == "uni" ? kUni : kMon);
}

}  // namespace

void BiLipNetParams::CheckTensorName(const std::string& name, const std::string& source) {
  static const std::regex kLayer("(uni|mon)_([0-9]+)");
  std::string layer, param;
  std::smatch m;
  if (!SplitName(name, &layer, &param) || !std::regex_match(layer, m, kLayer))
    ThrowDataError(source + ": tensor " + name +
                   ": unexpected tensor name (expected [params.][BiLipBlock.](uni_k|mon_k).<param>)");
  if (!KnownParameter(m[1], param))
    ThrowDataError(source + ": tensor " + name + ": unexpected parameter " + param + " in layer " + layer);
}

namespace {

class Loader {
 public:
  Loader(const TensorFile& file, const std::string& source) : file_(file), source_(source) {}

  BiLipNetParams Load() {
    static const std::regex kLayer("(uni|mon)_([0-9]+)");
    for (const auto& [name, tensor] : file_.tensors) {
      std::string layer, param;
      std::smatch m;
      BiLipNetParams::CheckTensorName(name, source_);
      SplitName(name, &layer, &param);
      std::regex_match(layer, m, kLayer);
      auto& group = (m[1] == "uni" ? uni_ : mon_)[std::stoi(m[2])];
      if (group.by_name.count(param)) Fail(name, "duplicate tensor (same layer and parameter)");
      group.by_name[param] = &tensor;
      group.full_name[param] = name;
    }
    if (mon_.empty()) ThrowDataError(source_ + ": no mon_k tensors found (not a BiLipNet file?)");
    BiLipNetParams p;
    const int depth = static_cast<int>(mon_.size());
    for (int k = 0; k < depth; ++k)
      if (!mon_.count(k)) ThrowDataError(source_ + ": layer mon_" + std::to_string(k) + " missing");
    for (int k = 0; k <= depth; ++k)
      if (!uni_.count(k))
        ThrowDataError(source_ + ": layer uni_" + std::to_string(k) + " missing (depth " + std::to_string(depth) +
                       " needs uni_0..uni_" + std::to_string(depth) + ")");
    if (static_cast<int>(uni_.size()) != depth + 1)
      ThrowDataError(source_ + ": " + std::to_string(uni_.size()) + " uni layers for depth " + std::to_string(depth) +
                     " (expected depth + 1)");

    const Tensor& w0 = Get(uni_[0], "uni_0", "W");
    if (w0.shape.size() != 2 || w0.shape[0] != w0.shape[1] || w0.shape[0] < 1)
      Fail(uni_[0].full_name["W"], "expected a square (n, n) matrix, got " + ShapeText(w0));
    p.dim = static_cast<int>(w0.shape[0]);

    // Variant from names.
    const auto& m0 = mon_[0].by_name;
    const bool has_logmu = m0.count("logmu") > 0, has_lognu = m0.count("lognu") > 0;
    if (has_logmu == has_lognu) ThrowDataError(source_ + ": layer mon_0 needs either logmu+logtau or lognu");
    p.variant = has_logmu ? BiLipVariant::kLogMuLogTau : BiLipVariant::kLogNuTau;
    p.metadata = file_.metadata;
    if (p.variant == BiLipVariant::kLogNuTau) {
      auto it = file_.metadata.find("tau");
      if (it == file_.metadata.end()) ThrowDataError(source_ + ": variant lognu-tau needs __metadata__ key \"tau\"");
      if (ParseDouble(it->second, &p.tau) != NumberStatus::kOk)
        ThrowDataError(source_ + ": __metadata__ tau \"" + it->second + "\" is not a number");
      if (!(p.tau >= 1.0) || !std::isfinite(p.tau))
        ThrowDataError(source_ + ": __metadata__ tau = " + it->second + " must be finite and >= 1");
    }

    // Units from mon_0's Fab{j}.
    for (int j = 0;; ++j) {
      auto it = m0.find("Fab" + std::to_string(j));
      if (it == m0.end()) break;
      if (it->second->shape.size() != 2) Fail(mon_[0].full_name["Fab" + std::to_string(j)], "expected a matrix");
      p.units.push_back(static_cast<int>(it->second->shape[1]));
    }
    if (p.units.empty()) ThrowDataError(source_ + ": layer mon_0 has no Fab0 tensor");

    const int n = p.dim;
    for (int k = 0; k <= depth; ++k) {
      const std::string layer = "uni_" + std::to_string(k);
      UniLayerParams u;
      u.W = CayleyMatrix(uni_[k], layer, "W", n, n);
      u.a = Scalar(uni_[k], layer, "a");
      u.b = Vector(uni_[k], layer, "b", n);
      CheckNoExtra(uni_[k], layer, {"W", "a", "b"});
      p.uni.push_back(std::move(u));
    }
    int sum_units = 0;
    for (int u : p.units) sum_units += u;
    for (int k = 0; k < depth; ++k) {
      const std::string layer = "mon_" + std::to_string(k);
      LayerTensors& g = mon_[k];
      MonLayerParams m;
      m.by = Vector(g, layer, "by", n);
      m.Fq = CayleyMatrix(g, layer, "Fq", n, sum_units);
      m.fq = Scalar(g, layer, "fq");
      std::set<std::string> expected = {"by", "Fq", "fq"};
      for (size_t j = 0; j < p.units.size(); ++j) {
        const std::string sj = std::to_string(j);
        const int prev = j == 0 ? 0 : p.units[j - 1];
        m.Fab.push_back(CayleyMatrix(g, layer, "Fab" + sj, p.units[j] + prev, p.units[j]));
        m.fab.push_back(Scalar(g, layer, "fab" + sj));
        m.b.push_back(Vector(g, layer, "b" + sj, p.units[j]));
        expected.insert({"Fab" + sj, "fab" + sj, "b" + sj});
      }
      if (p.variant == BiLipVariant::kLogMuLogTau) {
        m.logmu = Scalar(g, layer, "logmu");
        m.logtau = Scalar(g, layer, "logtau");
        expected.insert({"logmu", "logtau"});
      } else {
        m.lognu = Scalar(g, layer, "lognu");
        expected.insert("lognu");
      }
      CheckNoExtra(g, layer, expected);
      p.mon.push_back(std::move(m));
    }
    // exp() of the log-bounds must stay finite and nu >= mu (tau >= 1).
    for (int k = 0; k < depth; ++k) {
      const double mu = p.LayerMu(k), nu = p.LayerNu(k);
      if (!(mu > 0) || !std::isfinite(nu) || !(nu >= mu))
        ThrowDataError(source_ + ": layer mon_" + std::to_string(k) + ": bounds mu=" + FormatDouble(mu) +
                       ", nu=" + FormatDouble(nu) + " are not 0 < mu <= nu < inf");
    }
    return p;
  }

 private:
  [[noreturn]] void Fail(const std::string& tensor, const std::string& what) const {
    ThrowDataError(source_ + ": tensor " + tensor + ": " + what);
  }
  static std::string ShapeText(const Tensor& t) {
    std::string s = "(";
    for (size_t i = 0; i < t.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(t.shape[i]);
    return s + ")";
  }
  const Tensor& Get(LayerTensors& g, const std::string& layer, const std::string& param) const {
    auto it = g.by_name.find(param);
    if (it == g.by_name.end()) ThrowDataError(source_ + ": missing tensor " + layer + "." + param);
    return *it->second;
  }
  Eigen::MatrixXd Matrix(LayerTensors& g, const std::string& layer, const std::string& param, int rows,
                         int cols) const {
    const Tensor& t = Get(g, layer, param);
    if (t.shape.size() != 2 || t.shape[0] != rows || t.shape[1] != cols)
      Fail(g.full_name[param],
           "expected shape (" + std::to_string(rows) + ", " + std::to_string(cols) + "), got " + ShapeText(t));
    // Row-major (the file) to column-major in 16 x 16 tiles: an element-wise
    // transposing copy strides a whole column per write and cost 10x more.
    Eigen::MatrixXd m(rows, cols);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> src(t.values.data(),
                                                                                                       rows, cols);
    constexpr int kTile = 16;
    for (int c0 = 0; c0 < cols; c0 += kTile)
      for (int r0 = 0; r0 < rows; r0 += kTile) {
        const int nr = std::min(kTile, rows - r0), nc = std::min(kTile, cols - c0);
        m.block(r0, c0, nr, nc) = src.block(r0, c0, nr, nc);
      }
    return m;
  }
  // A matrix F that enters the model as cayley((s / ||F||) F): ||F|| must be
  // defined, so F is not all zero (the reference's scaling would give NaN),
  // and its non-zero entries lie where squares neither underflow nor
  // overflow (always true of float32 values), so that ||F|| is accurate.
  Eigen::MatrixXd CayleyMatrix(LayerTensors& g, const std::string& layer, const std::string& param, int rows,
                               int cols) const {
    Eigen::MatrixXd m = Matrix(g, layer, param, rows, cols);
    // One vectorized pass; the entry to name only if it finds one.
    const auto a = m.array().abs();
    if (!(a != 0.0).any())
      Fail(g.full_name[param], "all-zero matrix: its norm is 0, so the Cayley scaling s F / ||F|| is undefined");
    const bool any_bad = ((a != 0.0) && (a < 0x1p-500 || a > 0x1p500 || a != a)).any();  // a != a: NaN
    if (any_bad)
      for (Eigen::Index i = 0; i < m.size(); ++i) {
        const double v = std::abs(m.data()[i]);
        if (v != 0 && !(v >= 0x1p-500 && v <= 0x1p500))
          Fail(g.full_name[param],
               "entry " + FormatDouble(m.data()[i]) +
                   " outside [2^-500, 2^500] in magnitude, where ||F|| cannot be formed accurately");
      }
    return m;
  }
  Eigen::VectorXd Vector(LayerTensors& g, const std::string& layer, const std::string& param, int size) const {
    const Tensor& t = Get(g, layer, param);
    if (t.shape.size() != 1 || t.shape[0] != size)
      Fail(g.full_name[param], "expected shape (" + std::to_string(size) + "), got " + ShapeText(t));
    return Eigen::Map<const Eigen::VectorXd>(t.values.data(), size);
  }
  double Scalar(LayerTensors& g, const std::string& layer, const std::string& param) const {
    const Tensor& t = Get(g, layer, param);
    if (t.size() != 1 || t.shape.size() > 1) Fail(g.full_name[param], "expected shape (1), got " + ShapeText(t));
    return t.values[0];
  }
  void CheckNoExtra(const LayerTensors& g, const std::string& layer, const std::set<std::string>& expected) const {
    for (const auto& [param, tensor] : g.by_name)
      if (!expected.count(param))
        ThrowDataError(source_ + ": tensor " + g.full_name.at(param) + ": unexpected parameter " + param +
                       " in layer " + layer);
  }

  const TensorFile& file_;
  const std::string& source_;
  std::map<int, LayerTensors> uni_, mon_;
};

Tensor MakeTensor(const Eigen::MatrixXd& m) {
  Tensor t;
  t.shape = {m.rows(), m.cols()};
  t.values.resize(m.size());
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) t.values[static_cast<size_t>(r) * m.cols() + c] = m(r, c);
  return t;
}
Tensor MakeTensor(const Eigen::VectorXd& v) {
  Tensor t;
  t.shape = {v.size()};
  t.values.assign(v.data(), v.data() + v.size());
  return t;
}
Tensor MakeScalar(double s) {
  Tensor t;
  t.shape = {1};
  t.values = {s};
  return t;
}

}  // namespace

BiLipNetParams BiLipNetParams::FromTensorFile(const TensorFile& file, const std::string& source) {
  return Loader(file, source).Load();
}

TensorFile BiLipNetParams::ToTensorFile() const {
  TensorFile f;
  f.metadata = metadata;
  f.metadata["format"] = "bilipnet";
  if (variant == BiLipVariant::kLogNuTau) f.metadata["tau"] = std::to_string(tau);
  const std::string prefix = "params.BiLipBlock.";
  for (size_t k = 0; k < uni.size(); ++k) {
    const std::string l = prefix + "uni_" + std::to_string(k) + ".";
    f.tensors[l + "W"] = MakeTensor(uni[k].W);
    f.tensors[l + "a"] = MakeScalar(uni[k].a);
    f.tensors[l + "b"] = MakeTensor(uni[k].b);
  }
  for (size_t k = 0; k < mon.size(); ++k) {
    const std::string l = prefix + "mon_" + std::to_string(k) + ".";
    const MonLayerParams& m = mon[k];
    f.tensors[l + "by"] = MakeTensor(m.by);
    f.tensors[l + "Fq"] = MakeTensor(m.Fq);
    f.tensors[l + "fq"] = MakeScalar(m.fq);
    for (size_t j = 0; j < m.Fab.size(); ++j) {
      const std::string sj = std::to_string(j);
      f.tensors[l + "Fab" + sj] = MakeTensor(m.Fab[j]);
      f.tensors[l + "fab" + sj] = MakeScalar(m.fab[j]);
      f.tensors[l + "b" + sj] = MakeTensor(m.b[j]);
    }
    if (variant == BiLipVariant::kLogMuLogTau) {
      f.tensors[l + "logmu"] = MakeScalar(m.logmu);
      f.tensors[l + "logtau"] = MakeScalar(m.logtau);
    } else {
      f.tensors[l + "lognu"] = MakeScalar(m.lognu);
    }
  }
  return f;
}

}  // namespace diffeocert
