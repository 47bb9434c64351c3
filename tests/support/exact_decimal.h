// Exact comparison of a printed decimal with a double (Boost's cpp_int): the
// oracle for the tests of rounded bounds. Every double and every finite
// decimal is num * 10^e10 * 2^e2 with integers.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <boost/multiprecision/cpp_int.hpp>
#include <cmath>
#include <string>

namespace diffeocert::testing {

using boost::multiprecision::cpp_int;

// An exact fraction num / 2^a / 10^b, kept as num * 10^e10 * 2^e2.
struct Exact {
  cpp_int num;  // signed
  int e10 = 0, e2 = 0;
};

inline cpp_int Pow(int base, int e) {
  cpp_int p = 1;
  for (int i = 0; i < e; ++i) p *= base;
  return p;
}

// -1, 0, 1 as a <, =, > b, exactly.
inline int Compare(const Exact& a, const Exact& b) {
  cpp_int x = a.num, y = b.num;
  const int e10 = std::min(a.e10, b.e10), e2 = std::min(a.e2, b.e2);
  x *= Pow(10, a.e10 - e10) * Pow(2, a.e2 - e2);
  y *= Pow(10, b.e10 - e10) * Pow(2, b.e2 - e2);
  return x < y ? -1 : x > y ? 1 : 0;
}

inline Exact OfDouble(double v) {
  int e = 0;
  const double m = std::frexp(v, &e);  // v = m 2^e, 0.5 <= |m| < 1
  Exact x;
  x.num = static_cast<long long>(std::ldexp(m, 53));  // exact: 53 bits
  x.e2 = e - 53;
  return x;
}

// "-1.25e-03", "1060", "0.296": as an exact fraction.
inline Exact OfDecimal(const std::string& s) {
  Exact x;
  std::size_t i = 0;
  const bool negative = s[0] == '-';
  if (negative) ++i;
  std::string digits;
  int point = -1;
  for (; i < s.size() && s[i] != 'e'; ++i) {
    if (s[i] == '.')
      point = static_cast<int>(digits.size());
    else
      digits += s[i];
  }
  EXPECT_FALSE(digits.empty()) << s;
  const std::size_t first = std::min(digits.find_first_not_of('0'), digits.size() - 1);
  x.num = cpp_int(digits.substr(first));  // no leading 0: cpp_int would read octal
  if (negative) x.num = -x.num;
  x.e10 = point < 0 ? 0 : point - static_cast<int>(digits.size());
  if (i < s.size()) x.e10 += std::stoi(s.substr(i + 1));
  return x;
}

}  // namespace diffeocert::testing
