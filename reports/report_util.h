// Helpers shared by the HTML, JUnit and Markdown renderers: validating the
// certificate JSON, reading optional fields without throwing, escaping, number
// formatting and a small WKT reader for the figures. Internal to reports/.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/src/directed_decimal.h>

namespace diffeocert::reports::internal {

// Throws Error(kDataError) unless `certificate` is an object with
// schema "diffeocert.certificate/1", a verdict in {certified, violated,
// inconclusive}, and (when present) "properties" is an object of objects.
void ValidateCertificate(const nlohmann::json& certificate);
// The verdict in capitals, for headings ("CERTIFIED").
std::string VerdictHeading(const nlohmann::json& certificate);

// The properties object (empty when absent), in key order.
const nlohmann::json& Properties(const nlohmann::json& certificate);

// A property's "status" ("unknown" if missing or not a string).
std::string StatusOf(const nlohmann::json& property);
bool IsKnownStatus(const std::string& status);  // certified, violated, inconclusive, measured

// Field access that never throws: nullptr/nullopt when absent or of another type.
const nlohmann::json* Find(const nlohmann::json& j, const char* key);
const nlohmann::json* FindPath(const nlohmann::json& j, std::initializer_list<const char*> keys);
std::optional<double> NumberAt(const nlohmann::json& j, const char* key);
std::optional<std::string> StringAt(const nlohmann::json& j, const char* key);
// [x, y] with two finite numbers (extra elements ignored).
std::optional<std::array<double, 2>> PointOf(const nlohmann::json* j);

// Replaces invalid UTF-8 and the C0 control characters other than tab/LF/CR
// (not allowed in XML 1.0) by U+FFFD.
std::string SanitizeUtf8(const std::string& s);
// Escapes & < > " ' for HTML/XML text and attribute values (after SanitizeUtf8).
std::string EscapeXml(const std::string& s);

// A JSON number as the shortest text that reads back to the same double
// (so a bound is never rounded in the wrong direction); strings as-is;
// other values as compact JSON. Non-finite numbers print as "nan"/"inf".
std::string FormatValue(const nlohmann::json& v);
std::string FormatNumber(double x);
// A number rounded for reading: `significant` digits, plain notation from
// 1e-3 to 1e5, else "1.3e-05"; never "-0". The exact value belongs beside it
// (the reports put it in a title attribute and in the details).
std::string FormatReadable(double x, int significant = 4);
// A share as a percentage for reading: 0.98164 -> "98.16%".
std::string FormatPercent(double share);

// Displayed bounds: an upper bound rounds up, a lower bound down, exactly (the
// printed decimal is >= resp. <= the double's exact value; src/directed_decimal.h),
// in FormatReadable's notation. A bound rounded to the nearest would state
// something false about half the time ("kappa <= 1059" for 1059.45).
std::string FormatUpper(double x, int significant = 4);
std::string FormatLower(double x, int significant = 4);
std::string FormatBound(double x, Rounding rounding, int significant = 4);
// Every digit a bound needs: the shortest decimal on its safe side that reads
// back to the same double (0.1 + 0.2 as an upper bound: "0.30000000000000005").
std::string FormatUpperExact(double x);
std::string FormatLowerExact(double x);
std::string FormatBoundExact(double x, Rounding rounding);
// A proved share as a percentage with two decimals, on its safe side.
std::string FormatPercentLower(double share);
std::string FormatPercentUpper(double share);
// A count (regions, points) as the exact integer: 26036, not "26040".
std::string FormatCount(double n);
// A certificate's radius r for display (`significant` digits, 0: every digit):
// certified, it must not exceed the proved clearance (boundary_clearance's
// lower bound; r = 2.44329508459 in max mode shows as 2.4432, not 2.4433);
// violated, it must reach the witness's distance (the upper bound); each is
// the nearest decimal when that is on the safe side, else rounded toward it.
std::string FormatRadius(const nlohmann::json& certificate, double r, int significant);
// A short, human formatted duration: "0.175 s", "12.3 ms".
std::string FormatSeconds(double seconds);
// Compact JSON (invalid UTF-8 replaced), for report bodies.
std::string DumpJson(const nlohmann::json& j, int indent = -1);

// The safe set's rings from WKT: POLYGON, MULTIPOLYGON (case-insensitive,
// Z/M coordinates accepted, extra ordinates ignored, "EMPTY" allowed). The
// repeated closing vertex is dropped. Throws Error(kDataError) on malformed text.
using Point = std::array<double, 2>;
struct WktPolygon {
  std::vector<std::vector<Point>> rings;  // rings[0] outer, rings[1..] holes
};
std::vector<WktPolygon> ParseWkt(const std::string& text);

}  // namespace diffeocert::reports::internal
