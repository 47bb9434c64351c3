#include <diffeocert/src/parse_number.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

namespace diffeocert {

namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

}  // namespace

NumberStatus ParseDouble(std::string_view text, double* value) {
  size_t a = 0, b = text.size();
  while (a < b && IsBlank(text[a])) ++a;
  while (b > a && IsBlank(text[b - 1])) --b;
  if (a == b) return NumberStatus::kEmpty;
  const std::string field(text.substr(a, b - a));  // strtod needs a terminator
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size()) return NumberStatus::kNotANumber;
  if (errno == ERANGE && std::isinf(v)) return NumberStatus::kOutOfRange;
  *value = v;
  return NumberStatus::kOk;
}

bool ParseFiniteDouble(std::string_view text, double* value) {
  double v = 0;
  if (ParseDouble(text, &v) != NumberStatus::kOk || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

std::string FormatDouble(double value) {
  char buffer[64];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, r.ptr);
}

std::string FormatNumber(double value, int significant) {
  std::ostringstream s;
  s.precision(significant);
  s << value;
  return s.str();
}

}  // namespace diffeocert
