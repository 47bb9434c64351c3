// Strict number parsing for flags and text inputs: the whole field must be
// one number (blanks around it allowed), in the C locale.
#pragma once

#include <string>
#include <string_view>

namespace diffeocert {

enum class NumberStatus {
  kOk,          // a number (possibly inf or nan: check finiteness where it matters)
  kEmpty,       // nothing but blanks
  kNotANumber,  // junk, or a number followed by junk
  kOutOfRange,  // beyond the double range (1e400); subnormals and underflow to 0 are kOk
};

// Decimal or hexadecimal floating point, "inf", "nan". Subnormal numbers
// (4e-320) are numbers: strtod's ERANGE on underflow is not an error.
NumberStatus ParseDouble(std::string_view text, double* value);

// True if `text` is a finite number; `value` receives it.
bool ParseFiniteDouble(std::string_view text, double* value);

// The shortest text that reads back as exactly `value` ("0.1", "2.4583233305480423",
// "1e-200"), for messages that must tell nearby numbers apart.
std::string FormatDouble(double value);

// `value` as a C++ stream prints it with `significant` digits (printf's %g:
// "0.25", "1e-06", "2.4583"), for messages and labels meant to be read.
std::string FormatNumber(double value, int significant = 6);

}  // namespace diffeocert
