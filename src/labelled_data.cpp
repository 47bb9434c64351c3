#include <diffeocert/src/labelled_data.h>

#include <matio.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "diffeocert/runtime_libraries.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/mat_v5_index.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/runtime_library.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert {

int LabelledData::CountSafe() const {
  int n = 0;
  for (int i = 0; i < label.size(); ++i) n += label[i] == kSafe;
  return n;
}

int LabelledData::CountFiniteCost() const {
  int n = 0;
  for (int i = 0; i < label.size(); ++i) n += label[i] == kSafe && std::isfinite(cost[i]);
  return n;
}

void LabelledData::CheckConsistent() const {
  const int n = size();
  DC_THROW_UNLESS(label.size() == n && cost.size() == n && raw_label.size() == n);
  for (int i = 0; i < n; ++i) DC_THROW_UNLESS(label[i] == kSafe || label[i] == kUnsafe);
}

void LabelledData::Append(const LabelledData& other) {
  CheckConsistent();
  other.CheckConsistent();
  const int n = size(), m = other.size();
  Eigen::Matrix2Xd p(2, n + m);
  p << points, other.points;
  Eigen::VectorXi l(n + m), r(n + m);
  l << label, other.label;
  r << raw_label, other.raw_label;
  Eigen::VectorXd c(n + m);
  c << cost, other.cost;
  points = std::move(p);
  label = std::move(l);
  raw_label = std::move(r);
  cost = std::move(c);
  source = source.empty() ? other.source : (other.source.empty() ? source : source + " + " + other.source);
  sha256 = n == 0 ? other.sha256 : "";  // one hash names one file
}

namespace {

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      fields.push_back(Trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  fields.push_back(Trim(cur));
  return fields;
}

// A whole field as a number; subnormals are numbers, "1e400" is not.
bool ParseNumber(const std::string& s, double* value) { return ParseDouble(s, value) == NumberStatus::kOk; }

bool IsName(const std::string& cell) {
  if (cell.empty() || !(std::isalpha(static_cast<unsigned char>(cell[0])) || cell[0] == '_')) return false;
  for (char c : cell)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '"')) return false;
  double ignored;
  return !ParseNumber(cell, &ignored);
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// 0 or "safe" -> kSafe, 1 or "unsafe" -> kUnsafe (case-insensitive); -1 otherwise.
int ParseLabel(const std::string& field) {
  const std::string w = Lower(field);
  if (w == "safe") return LabelledData::kSafe;
  if (w == "unsafe") return LabelledData::kUnsafe;
  double l = 0;
  if (ParseNumber(field, &l) && (l == 0 || l == 1)) return static_cast<int>(l);
  return -1;
}

}  // namespace

LabelledData ParseLabelledCsv(const std::string& text, const std::string& source) {
  std::vector<double> xs, ys, costs;
  std::vector<int> labels;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool first = true;
  auto fail = [&](const std::string& what) {
    ThrowDataError(source + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = SplitCsv(t);
    // Only the first row may be a header, and only one of column names
    // (x,y,label[,cost]): anything else that is not data is an error.
    const bool header = first && (f.size() == 3 || f.size() == 4) && std::all_of(f.begin(), f.end(), IsName);
    first = false;
    if (header) continue;
    if (f.size() < 3 || f.size() > 4)
      fail("expected 3 or 4 comma-separated fields x,y,label[,cost], got " + std::to_string(f.size()));
    double x = 0, y = 0;
    if (!ParseNumber(f[0], &x) || !ParseNumber(f[1], &y)) fail("fields x,y must be numbers");
    if (!std::isfinite(x) || !std::isfinite(y)) fail("coordinates x,y must be finite");
    const int l = ParseLabel(f[2]);
    if (l < 0) fail("label must be 0 or safe, 1 or unsafe; got \"" + f[2] + "\"");
    double c = std::numeric_limits<double>::quiet_NaN();
    if (f.size() == 4 && !f[3].empty()) {
      if (!ParseNumber(f[3], &c)) fail("field cost \"" + f[3] + "\" is not a number");
      if (std::isfinite(c) && c < 0) fail("cost must be >= 0, got " + f[3]);
    }
    xs.push_back(x);
    ys.push_back(y);
    labels.push_back(l);
    costs.push_back(c);
  }
  if (xs.empty()) ThrowDataError(source + ": no data rows (expected x,y,label[,cost])");
  LabelledData d;
  const int n = static_cast<int>(xs.size());
  d.points.resize(2, n);
  d.label.resize(n);
  d.cost.resize(n);
  for (int i = 0; i < n; ++i) {
    d.points(0, i) = xs[i];
    d.points(1, i) = ys[i];
    d.label[i] = labels[i];
    d.cost[i] = costs[i];
  }
  d.raw_label = d.label;
  d.source = source;
  return d;
}

LabelledData ReadLabelledCsv(const std::string& path) {
  const std::string text = ReadFileToString(path);
  LabelledData d = ParseLabelledCsv(text, path);
  d.sha256 = Sha256Hex(text);
  return d;
}

namespace {

// libmatio (and the HDF5, curl, GnuTLS stack behind it: ~30 ms of dynamic
// loading) is opened on the first .mat file, not at every process start.
struct Matio {
  decltype(&Mat_Open) open;
  decltype(&Mat_Close) close;
  decltype(&Mat_VarRead) read;
  decltype(&Mat_VarFree) free;
  static const Matio& Get() {
    static const Matio api = [] {
      const RuntimeLibrary& lib = RuntimeLibrary::Open(DIFFEOCERT_MATIO_SONAME, "reading .mat files");
      return Matio{lib.Function<decltype(Mat_Open)>("Mat_Open"), lib.Function<decltype(Mat_Close)>("Mat_Close"),
                   lib.Function<decltype(Mat_VarRead)>("Mat_VarRead"),
                   lib.Function<decltype(Mat_VarFree)>("Mat_VarFree")};
    }();
    return api;
  }
};

struct MatCloser {
  void operator()(mat_t* m) const { Matio::Get().close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Matio::Get().free(v); }
};

template <typename T>
std::vector<double> Widen(const void* data, size_t n) {
  const T* p = static_cast<const T*>(data);
  return std::vector<double>(p, p + n);
}

// Reads a real numeric vector (1 x N or N x 1) of any class as doubles.
std::vector<double> ReadVector(mat_t* mat, const std::string& path, const char* name) {
  std::unique_ptr<matvar_t, VarFreer> v(Matio::Get().read(mat, name));
  if (!v) ThrowDataError(path + ": variable " + name + " missing");
  if (v->isComplex) ThrowDataError(path + ": variable " + std::string(name) + " is complex");
  if (v->rank != 2 || (v->dims[0] != 1 && v->dims[1] != 1))
    ThrowDataError(path + ": variable " + std::string(name) + " must be a row or column vector");
  const size_t n = v->dims[0] * v->dims[1];
  if (n > 0 && v->data == nullptr) ThrowDataError(path + ": variable " + std::string(name) + " has no data");
  switch (v->class_type) {
    case MAT_C_DOUBLE:
      return Widen<double>(v->data, n);
    case MAT_C_SINGLE:
      return Widen<float>(v->data, n);
    case MAT_C_INT8:
      return Widen<int8_t>(v->data, n);
    case MAT_C_UINT8:
      return Widen<uint8_t>(v->data, n);
    case MAT_C_INT16:
      return Widen<int16_t>(v->data, n);
    case MAT_C_UINT16:
      return Widen<uint16_t>(v->data, n);
    case MAT_C_INT32:
      return Widen<int32_t>(v->data, n);
    case MAT_C_UINT32:
      return Widen<uint32_t>(v->data, n);
    case MAT_C_INT64:
      return Widen<int64_t>(v->data, n);
    case MAT_C_UINT64:
      return Widen<uint64_t>(v->data, n);
    default:
      ThrowDataError(path + ": variable " + std::string(name) + " is not a numeric array");
  }
}

// The variable libmatio will read as `name` (the first of that name): it must
// be there once, a real numeric row or column vector. Checked on the index,
// before libmatio allocates what the variable declares.
void CheckVectorVariable(const std::vector<MatVariable>& vars, const std::string& path, const std::string& name) {
  const MatVariable* found = nullptr;
  int count = 0;
  for (const MatVariable& v : vars) {
    if (v.name != name) continue;
    if (!found) found = &v;
    ++count;
  }
  if (!found) ThrowDataError(path + ": variable " + name + " missing");
  if (count > 1) ThrowDataError(path + ": variable " + name + " appears " + std::to_string(count) + " times");
  if (!found->IsNumeric()) ThrowDataError(path + ": variable " + name + " is not a numeric array");
  if (found->complex) ThrowDataError(path + ": variable " + name + " is complex");
  if (found->dims.size() != 2 || (found->dims[0] != 1 && found->dims[1] != 1))
    ThrowDataError(path + ": variable " + name + " must be a row or column vector");
}

// The checked bytes, for libmatio to open by name: an anonymous in-memory
// file (/proc/self/fd/N), so that libmatio reads exactly what was checked
// even if the file on disk changes; the path itself where that is not
// available.
class CheckedCopy {
 public:
  CheckedCopy(const std::string& bytes, const std::string& path) : name_(path) {
    fd_ = ::memfd_create("diffeocert-mat", MFD_CLOEXEC);
    if (fd_ < 0) return;
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) ThrowInternal(path + ": cannot copy the file to memory for libmatio (" + std::strerror(errno) + ")");
      done += static_cast<size_t>(n);
    }
    const std::string proc = "/proc/self/fd/" + std::to_string(fd_);
    if (::access(proc.c_str(), R_OK) == 0) name_ = proc;
  }
  ~CheckedCopy() {
    if (fd_ >= 0) ::close(fd_);
  }
  CheckedCopy(const CheckedCopy&) = delete;
  CheckedCopy& operator=(const CheckedCopy&) = delete;
  const std::string& name() const { return name_; }

 private:
  int fd_ = -1;
  std::string name_;
};

}  // namespace

LabelledData ReadLabelledMat(const std::string& path) {
  // A regular file only (libmatio would block on a FIFO, read /dev/zero forever); hashed for certificates.
  const std::string bytes = ReadFileToString(path);
  const std::string sha256 = Sha256Hex(bytes);
  // Every declared size bounded by the bytes that hold it before libmatio
  // allocates it (src/mat_v5_index.h).
  const std::vector<MatVariable> vars = IndexMatV5(bytes, path);
  for (const char* name : {"x_1", "x_2", "y_1", "labels"}) CheckVectorVariable(vars, path, name);
  const CheckedCopy copy(bytes, path);
  std::unique_ptr<mat_t, MatCloser> mat(Matio::Get().open(copy.name().c_str(), MAT_ACC_RDONLY));
  if (!mat) ThrowDataError(path + ": not a MATLAB .mat file (libmatio cannot open it)");
  const std::vector<double> x = ReadVector(mat.get(), path, "x_1");
  const std::vector<double> y = ReadVector(mat.get(), path, "x_2");
  const std::vector<double> c = ReadVector(mat.get(), path, "y_1");
  const std::vector<double> l = ReadVector(mat.get(), path, "labels");
  const size_t n = x.size();
  auto check_len = [&](const std::vector<double>& v, const char* name) {
    if (v.size() != n)
      ThrowDataError(path + ": variable " + std::string(name) + " has " + std::to_string(v.size()) +
                     " entries, x_1 has " + std::to_string(n));
  };
  check_len(y, "x_2");
  check_len(c, "y_1");
  check_len(l, "labels");
  if (n == 0) ThrowDataError(path + ": variable x_1 is empty");
  LabelledData d;
  d.points.resize(2, static_cast<int>(n));
  d.label.resize(n);
  d.raw_label.resize(n);
  d.cost.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const std::string at = " at index " + std::to_string(i);
    if (!std::isfinite(x[i])) ThrowDataError(path + ": variable x_1: non-finite coordinate" + at);
    if (!std::isfinite(y[i])) ThrowDataError(path + ": variable x_2: non-finite coordinate" + at);
    if (!(l[i] >= 0 && l[i] <= 4 && l[i] == std::floor(l[i])))
      ThrowDataError(path + ": variable labels: expected 0..4" + at);
    const int raw = static_cast<int>(l[i]);
    d.points(0, i) = x[i];
    d.points(1, i) = y[i];
    d.raw_label[i] = raw;
    d.label[i] = raw == 0 ? LabelledData::kSafe : LabelledData::kUnsafe;
    if (raw == 0) {
      if (!std::isfinite(c[i]) || c[i] < 0)
        ThrowDataError(path + ": variable y_1: safe point (labels 0) needs a finite cost >= 0" + at);
      d.cost[i] = c[i];
    } else {
      d.cost[i] = std::numeric_limits<double>::infinity();
    }
  }
  d.source = path;
  d.sha256 = sha256;
  return d;
}

LabelledData ReadLabelledData(const std::string& path) {
  const bool mat = path.size() >= 4 && path.compare(path.size() - 4, 4, ".mat") == 0;
  return mat ? ReadLabelledMat(path) : ReadLabelledCsv(path);
}

void WriteLabelledCsv(const std::string& path, const LabelledData& data) {
  data.CheckConsistent();
  std::ostringstream out;
  out << std::setprecision(17) << "x,y,label,cost\n";
  for (int i = 0; i < data.size(); ++i) {
    out << data.points(0, i) << ',' << data.points(1, i) << ',' << data.label[i] << ',';
    if (std::isfinite(data.cost[i]))
      out << data.cost[i];
    else
      out << "inf";
    out << '\n';
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace diffeocert
