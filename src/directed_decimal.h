// Decimal text of a double rounded in a chosen direction, exactly: the digits
// come from the double's exact decimal expansion (every double is a finite
// decimal), so an upper bound printed with kUp is >= the double's value and a
// lower bound printed with kDown is <= it, whatever the digit count. printf's
// round-to-nearest would put a bound on the wrong side about half the time.
// The reports' displayed bounds (reports/report_util.h) and the one-line
// explanations of verify/ and api/ use it; the JSON keeps the doubles.
#pragma once

#include <string>

namespace diffeocert {

enum class Rounding {
  kNearest,  // ties to even, on the exact expansion (for values that bound nothing)
  kUp,       // toward +infinity: for upper bounds
  kDown,     // toward -infinity: for lower bounds
};

// `significant` digits (clamped to 1..40), trailing zeros dropped; plain
// notation when the rounded value lies in [1e-3, 1e5) in magnitude ("0.296",
// "1060", "61500"), else "1.14e-12" / "1.51e+06"; never "-0"; "nan", "inf", "-inf".
std::string FormatRounded(double x, Rounding rounding, int significant);

// x * 10^shift (exact, no floating-point product) with exactly `decimals`
// digits after the point: (0.95037708, kDown, 2, 2) -> "95.03" (a percentage).
std::string FormatRoundedFixed(double x, Rounding rounding, int decimals, int shift = 0);

// The shortest decimal on the chosen side of x that still reads back to x
// (plain from 1e-5 to 1e15, else scientific). kNearest gives the usual
// shortest round-trip text; kUp of 0.1 + 0.2 is "0.30000000000000005".
std::string FormatRoundedExact(double x, Rounding rounding);

// A value that claims something only on one side of `limit` (a certified
// radius must not exceed the proved clearance, a violated one must reach the
// witness's distance): its nearest text (`significant` digits; 0: the shortest
// round-trip) when that lies strictly on the `side` of limit (kDown: below),
// else x rounded toward that side. `x` itself lies on that side of limit.
std::string FormatRoundedWithin(double x, Rounding side, double limit, int significant);

}  // namespace diffeocert
