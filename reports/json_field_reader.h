// Reads back, field by field, a JSON document diffeocert wrote (a partial
// certificate, a partial plan): every error is one line naming the file and
// the field's path, e.g. "part-2.json: clearance.sweep.refined[3].lower:
// expected a number" (exit 65).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include <diffeocert/src/error.h>

namespace diffeocert::reports {

class JsonFieldReader {
 public:
  // Spellings of the non-finite numbers JSON has no literal for: "inf" and
  // "-inf" always; a NaN as "nan" (NumberOrNan), and as null where the
  // document's schema says so (`null_is_nan`: the partial plan's optional
  // values; carried to every field read through this one).
  JsonFieldReader(const nlohmann::json& j, std::string source, std::string path = "", bool null_is_nan = false)
      : j_(j), source_(std::move(source)), path_(std::move(path)), null_is_nan_(null_is_nan) {}

  JsonFieldReader operator[](const char* key) const {
    const std::string p = path_.empty() ? key : path_ + "." + key;
    if (!j_.is_object() || !j_.contains(key)) Fail(p, "missing");
    return Child(j_.at(key), p);
  }
  bool Has(const char* key) const { return j_.is_object() && j_.contains(key); }
  JsonFieldReader At(std::size_t i) const {
    const std::string p = path_ + "[" + std::to_string(i) + "]";
    if (!j_.is_array() || i >= j_.size()) Fail(p, "missing");
    return Child(j_.at(i), p);
  }
  std::size_t size() const {
    if (!j_.is_array()) Fail(path_, "expected an array");
    return j_.size();
  }

  double Number() const {
    if (null_is_nan_ && j_.is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (j_.is_string()) {
      const std::string& s = j_.get_ref<const std::string&>();
      if (s == "inf") return std::numeric_limits<double>::infinity();
      if (s == "-inf") return -std::numeric_limits<double>::infinity();
    }
    if (!j_.is_number()) Fail(path_, "expected a number");
    return j_.get<double>();
  }
  // A number, or the string "nan".
  double NumberOrNan() const {
    if (j_.is_string() && j_.get_ref<const std::string&>() == "nan") return std::numeric_limits<double>::quiet_NaN();
    return Number();
  }
  // null: no value.
  std::optional<double> OptionalNumber() const { return j_.is_null() ? std::nullopt : std::optional<double>(Number()); }
  int64_t Integer() const {
    if (!j_.is_number_integer()) Fail(path_, "expected an integer");
    return j_.get<int64_t>();
  }
  int Int() const {
    const int64_t v = Integer();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) Fail(path_, "out of range");
    return static_cast<int>(v);
  }
  bool Bool() const {
    if (!j_.is_boolean()) Fail(path_, "expected true or false");
    return j_.get<bool>();
  }
  std::string String() const {
    if (!j_.is_string()) Fail(path_, "expected a string");
    return j_.get<std::string>();
  }
  Eigen::Vector2d Point() const {
    if (!j_.is_array() || j_.size() != 2) Fail(path_, "expected [x, y]");
    return {At(0).Number(), At(1).Number()};
  }
  Eigen::Matrix2Xd PointList() const {
    if (!j_.is_array()) Fail(path_, "expected a list of points");
    Eigen::Matrix2Xd m(2, static_cast<Eigen::Index>(j_.size()));
    for (std::size_t k = 0; k < j_.size(); ++k) m.col(static_cast<Eigen::Index>(k)) = At(k).Point();
    return m;
  }

  const nlohmann::json& raw() const { return j_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    ThrowDataError(source_ + ": " + path + ": " + what);
  }

 private:
  JsonFieldReader Child(const nlohmann::json& j, std::string path) const {
    return JsonFieldReader(j, source_, std::move(path), null_is_nan_);
  }

  const nlohmann::json& j_;
  std::string source_, path_;
  bool null_is_nan_;
};

}  // namespace diffeocert::reports
