#include <diffeocert/src/directed_decimal.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace diffeocert {

namespace {

// |x| = d0.d1d2... x 10^exponent; digits without trailing zeros; empty for zero.
struct Decimal {
  bool negative = false;
  std::string digits;
  int exponent = 0;
};

// A double's decimal expansion has at most 767 significant digits, so 800
// digits after the point are exact (std::to_chars with a precision is exact,
// not limited to 17 digits).
Decimal Exact(double x) {
  Decimal d;
  d.negative = std::signbit(x);
  const double a = std::fabs(x);
  if (a == 0) return d;
  char buf[900];
  const auto res = std::to_chars(buf, buf + sizeof buf, a, std::chars_format::scientific, 800);
  const std::string s(buf, res.ptr);
  const std::size_t e = s.find('e');
  d.digits = s.substr(0, 1) + s.substr(2, e - 2);
  d.exponent = std::stoi(s.substr(e + 1));
  while (!d.digits.empty() && d.digits.back() == '0') d.digits.pop_back();
  return d;
}

// Keeps the first `keep` digits (keep <= 0: none, the value lies below the
// rounding position) and rounds the rest off in the given direction.
Decimal RoundAt(const Decimal& d, int keep, Rounding rounding) {
  if (d.digits.empty() || keep >= static_cast<int>(d.digits.size())) return d;
  const std::string rest = keep > 0 ? d.digits.substr(keep) : d.digits;  // non-zero: no trailing zeros
  bool away = false;                                                     // away from zero
  switch (rounding) {
    case Rounding::kUp:
      away = !d.negative;
      break;
    case Rounding::kDown:
      away = d.negative;
      break;
    case Rounding::kNearest:
      if (keep < 0)
        away = false;  // below half a unit
      else if (rest[0] != '5')
        away = rest[0] > '5';
      else if (rest.size() > 1)
        away = true;  // above the tie
      else
        away = keep > 0 && (d.digits[keep - 1] - '0') % 2 == 1;  // the tie, to even
      break;
  }
  // The value is now kept * 10^unit.
  const int unit = d.exponent - keep + 1;
  std::string kept = keep > 0 ? d.digits.substr(0, keep) : std::string();
  if (away) {
    int i = static_cast<int>(kept.size()) - 1;
    while (i >= 0 && kept[i] == '9') kept[i--] = '0';
    if (i >= 0)
      ++kept[i];
    else
      kept.insert(kept.begin(), '1');  // 999 -> 1000, or one unit where nothing was kept
  }
  Decimal out;
  out.negative = d.negative;
  out.exponent = unit + static_cast<int>(kept.size()) - 1;
  while (!kept.empty() && kept.back() == '0') kept.pop_back();
  out.digits = kept;  // empty: rounded to zero
  return out;
}

std::string Plain(const Decimal& d, int min_decimals = 0) {
  std::string s;
  if (d.exponent >= 0) {
    for (int i = 0; i <= d.exponent; ++i) s += i < static_cast<int>(d.digits.size()) ? d.digits[i] : '0';
    std::string frac = static_cast<int>(d.digits.size()) > d.exponent + 1 ? d.digits.substr(d.exponent + 1) : "";
    if (static_cast<int>(frac.size()) < min_decimals) frac.append(min_decimals - frac.size(), '0');
    if (!frac.empty()) s += "." + frac;
  } else {
    std::string frac = std::string(-d.exponent - 1, '0') + d.digits;
    if (static_cast<int>(frac.size()) < min_decimals) frac.append(min_decimals - frac.size(), '0');
    s = "0." + frac;
  }
  return s;
}

std::string Scientific(const Decimal& d) {
  std::string s = d.digits.substr(0, 1);
  if (d.digits.size() > 1) s += "." + d.digits.substr(1);
  const int e = std::abs(d.exponent);
  return s + (d.exponent < 0 ? "e-" : "e+") + (e < 10 ? "0" : "") + std::to_string(e);
}

std::string Render(const Decimal& d, int plain_from, int plain_to) {
  if (d.digits.empty()) return "0";
  const std::string body = d.exponent >= plain_from && d.exponent < plain_to ? Plain(d) : Scientific(d);
  return d.negative ? "-" + body : body;
}

std::string NonFinite(double x) { return std::isnan(x) ? "nan" : x > 0 ? "inf" : "-inf"; }

}  // namespace

std::string FormatRounded(double x, Rounding rounding, int significant) {
  if (!std::isfinite(x)) return NonFinite(x);
  return Render(RoundAt(Exact(x), std::clamp(significant, 1, 40), rounding), -3, 5);
}

std::string FormatRoundedFixed(double x, Rounding rounding, int decimals, int shift) {
  if (!std::isfinite(x)) return NonFinite(x);
  decimals = std::clamp(decimals, 0, 40);
  Decimal d = Exact(x);
  d.exponent += shift;
  // Keep the digits of weight >= 10^-decimals.
  const Decimal r = RoundAt(d, d.digits.empty() ? 0 : d.exponent + decimals + 1, rounding);
  if (r.digits.empty()) return decimals > 0 ? "0." + std::string(decimals, '0') : "0";
  return (r.negative ? "-" : "") + Plain(r, decimals);
}

std::string FormatRoundedWithin(double x, Rounding side, double limit, int significant) {
  auto format = [&](Rounding r) {
    return significant > 0 ? FormatRounded(x, r, significant) : FormatRoundedExact(x, r);
  };
  const std::string nearest = format(Rounding::kNearest);
  if (side == Rounding::kNearest || !std::isfinite(x)) return nearest;
  // The decimal read back is below limit only if the decimal is (rounding is monotone).
  double back = 0;
  const auto [end, ec] = std::from_chars(nearest.data(), nearest.data() + nearest.size(), back);
  const bool parsed = ec == std::errc() && end == nearest.data() + nearest.size();
  if (parsed && (side == Rounding::kDown ? back < limit : back > limit)) return nearest;
  return format(side);
}

std::string FormatRoundedExact(double x, Rounding rounding) {
  if (!std::isfinite(x)) return NonFinite(x);
  const Decimal exact = Exact(x);
  for (int n = 1; n <= 40; ++n) {
    const std::string s = Render(RoundAt(exact, n, rounding), -5, 15);
    double back = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), back);
    if (ec == std::errc() && end == s.data() + s.size() && back == x) return s;
  }
  return Render(exact, -5, 15);  // unreachable: 40 digits always read back
}

}  // namespace diffeocert
