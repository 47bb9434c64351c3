// Text formats of safe sets: a hand-written WKT reader (errors name the line
// and column), a GeoJSON reader on nlohmann::json (errors name the JSON path),
// the canonical WKT writer, and file reading. The readers only check syntax and
// ring closure; SafeSet's constructor validates the geometry.

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include <diffeocert/geometry/occupancy_map.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/geometry/safe_set_internal.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::geometry {
namespace internal {

std::string PolygonLabel(int polygon) { return "polygon " + std::to_string(polygon); }

std::string RingName(int ring) { return ring == 0 ? "outer ring" : "hole " + std::to_string(ring - 1); }

std::string FormatNumber(double value) {
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string FormatPoint(const Point2& p) { return "(" + FormatNumber(p.x()) + ", " + FormatNumber(p.y()) + ")"; }

}  // namespace internal

namespace {

using internal::FormatPoint;
using internal::ParsedPolygons;
using internal::PolygonLabel;
using internal::RingName;

constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

// Text rings repeat their first vertex at the end; drops it. False if the ring
// is not closed. Rings too short to tell are left to the validator.
bool DropClosingVertex(Ring& ring) {
  if (ring.vertices.size() < 2) return true;
  if (ring.vertices.front() != ring.vertices.back()) return false;
  ring.vertices.pop_back();
  return true;
}

std::string NotClosedMessage(const Ring& ring, const char* format) {
  return std::string("ring is not closed: its last vertex ") + FormatPoint(ring.vertices.back()) +
         " differs from its first " + FormatPoint(ring.vertices.front()) + " (" + format +
         " rings repeat the first vertex at the end)";
}

// ---------------------------------------------------------------------------
// WKT: POLYGON ((x y, ...), (hole ...)) and MULTIPOLYGON (((...)), ((...))).

class WktReader {
 public:
  WktReader(const std::string& text, const std::string& source) : text_(text), source_(source) {
    if (std::string_view(text_).substr(0, kUtf8Bom.size()) == kUtf8Bom) pos_ = kUtf8Bom.size();
  }

  ParsedPolygons Read() {
    SkipSpace();
    const std::size_t type_pos = pos_;
    const std::string type = Upper(ReadWord());
    if (type.empty()) FailSyntax(type_pos, "expected POLYGON or MULTIPOLYGON, found " + Found());
    if (type != "POLYGON" && type != "MULTIPOLYGON") {
      FailSyntax(type_pos, "unsupported geometry type '" + type + "' (expected POLYGON or MULTIPOLYGON)");
    }
    RejectModifier();
    ParsedPolygons out;
    if (type == "POLYGON") {
      ReadPolygon(out);
    } else {
      ReadList("the MULTIPOLYGON", [&](int) { ReadPolygon(out); });
    }
    SkipSpace();
    if (pos_ < text_.size()) FailSyntax(pos_, "unexpected text after the geometry: " + Found());
    return out;
  }

 private:
  // After the type: EMPTY and the Z / M / ZM dimension tags are not supported.
  void RejectModifier() {
    SkipSpace();
    const std::size_t at = pos_;
    const std::string word = Upper(ReadWord());
    if (word.empty()) return;
    if (word == "EMPTY") FailSyntax(at, "empty geometry; a safe set needs at least one polygon");
    if (word == "Z" || word == "M" || word == "ZM") {
      FailSyntax(at, "'" + word + "' coordinates are not supported (safe sets are 2D: x y)");
    }
    FailSyntax(at, "unexpected '" + word + "' after the geometry type");
  }

  void ReadPolygon(ParsedPolygons& out) {
    const int index = static_cast<int>(out.polygons.size());
    const std::string label = PolygonLabel(index);
    PolygonWithHoles polygon;
    ReadList(label, [&](int r) {
      Ring ring = ReadRing(label + ", " + RingName(r));
      if (r == 0) {
        polygon.outer = std::move(ring);
      } else {
        polygon.holes.push_back(std::move(ring));
      }
    });
    out.polygons.push_back(std::move(polygon));
    out.labels.push_back(label);
  }

  Ring ReadRing(const std::string& where) {
    SkipSpace();
    const std::size_t start = pos_;
    Ring ring;
    ReadList(
        where,
        [&](int k) {
          const std::string vertex = where + ", vertex " + std::to_string(k);
          const double x = ReadCoordinate(vertex);
          const double y = ReadCoordinate(vertex);
          ring.vertices.emplace_back(x, y);
        },
        " (vertices are 'x y' pairs separated by commas)");
    if (!DropClosingVertex(ring)) FailAt(where, start, NotClosedMessage(ring, "WKT"));
    return ring;
  }

  // "( item, item, ... )", calling read_item(k) for the k-th item. `hint`
  // follows the message when an item is followed by something unexpected.
  template <typename ReadItem>
  void ReadList(const std::string& what, const ReadItem& read_item, const char* hint = "") {
    SkipSpace();
    if (!Accept('(')) FailSyntax(pos_, "expected '(' to start " + what + ", found " + Found());
    for (int k = 0;; ++k) {
      read_item(k);
      SkipSpace();
      if (Accept(',')) continue;
      if (Accept(')')) return;
      FailSyntax(pos_, "expected ',' or ')' in " + what + ", found " + Found() + hint);
    }
  }

  double ReadCoordinate(const std::string& vertex) {
    SkipSpace();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && IsNumberChar(text_[pos_])) ++pos_;
    const std::string token = text_.substr(start, pos_ - start);
    if (token.empty()) FailSyntax(start, "expected a coordinate of " + vertex + ", found " + Found());
    // from_chars is locale-independent but does not take a leading '+'.
    const char* first = token.data() + (token[0] == '+' && token.size() > 1 ? 1 : 0);
    const char* last = token.data() + token.size();
    double value = 0.0;
    const std::from_chars_result result = std::from_chars(first, last, value);
    if (result.ec == std::errc::result_out_of_range) {
      FailAt(vertex, start, "coordinate '" + token + "' is outside the range of double");
    }
    if (result.ec != std::errc() || result.ptr != last) {
      FailAt(vertex, start, "'" + token + "' is not a number");
    }
    if (!std::isfinite(value)) FailAt(vertex, start, "non-finite coordinate '" + token + "'");
    return value;
  }

  static bool IsNumberChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-';
  }

  std::string ReadWord() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  static std::string Upper(std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
  }

  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }

  bool Accept(char c) {
    if (pos_ >= text_.size() || text_[pos_] != c) return false;
    ++pos_;
    return true;
  }

  std::string Found() const {
    if (pos_ >= text_.size()) return "end of input";
    const unsigned char c = static_cast<unsigned char>(text_[pos_]);
    if (std::isprint(c)) return std::string("'") + text_[pos_] + "'";
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", c);
    return std::string("byte ") + hex;
  }

  std::string LineColumn(std::size_t pos) const {
    const std::size_t end = std::min(pos, text_.size());
    std::size_t line = 1;
    std::size_t line_start = 0;
    for (std::size_t i = 0; i < end; ++i) {
      if (text_[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    return "line " + std::to_string(line) + ", column " + std::to_string(end - line_start + 1);
  }

  // "safe.wkt: line 1, column 9: what".
  [[noreturn]] void FailSyntax(std::size_t pos, const std::string& what) const {
    ThrowDataError(source_ + ": " + LineColumn(pos) + ": " + what);
  }
  // "safe.wkt: polygon 0, hole 1, vertex 2 (line 1, column 9): what".
  [[noreturn]] void FailAt(const std::string& where, std::size_t pos, const std::string& what) const {
    ThrowDataError(source_ + ": " + where + " (" + LineColumn(pos) + "): " + what);
  }

  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

// ---------------------------------------------------------------------------
// GeoJSON (RFC 7946): Polygon, MultiPolygon, a Feature of one, or a
// FeatureCollection of such Features. Paths in messages are JSONPath-like:
// "$.features[1].geometry.coordinates[0][3]".

using nlohmann::json;

std::string Index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string Describe(const json& j) {
  if (j.is_array()) return "an array of " + std::to_string(j.size()) + " elements";
  return std::string(j.is_object() ? "an " : "a ") + j.type_name();
}

class GeoJsonReader {
 public:
  explicit GeoJsonReader(const std::string& source) : source_(source) {}

  ParsedPolygons Read(const std::string& text) {
    const json document = Parse(text);
    ReadObject(document, "$", Level::kRoot);
    if (out_.polygons.empty()) Fail("$", "no polygons; a safe set needs at least one");
    return std::move(out_);
  }

 private:
  // What a GeoJSON object may be at its place in the document.
  enum class Level { kRoot, kFeatureOfCollection, kGeometryOfFeature };

  json Parse(const std::string& text) const {
    try {
      return json::parse(text);
    } catch (const json::parse_error& e) {
      ThrowDataError(source_ + ": invalid JSON: " + WithoutTag(e) + NonFiniteHint(text, e.byte));
    } catch (const json::out_of_range& e) {
      // A literal such as 1e999 that overflows double.
      ThrowDataError(source_ + ": invalid JSON: " + WithoutTag(e) + " (coordinates must be finite)");
    }
  }

  // nlohmann's message without its "[json.exception.parse_error.101] " tag.
  static std::string WithoutTag(const json::exception& e) {
    std::string what = e.what();
    const std::size_t tag_end = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && tag_end != std::string::npos) {
      what.erase(0, tag_end + 2);
    }
    return what;
  }

  // Python's json.dump writes NaN and Infinity, which JSON does not allow.
  static std::string NonFiniteHint(const std::string& text, std::size_t byte) {
    std::size_t start = std::min(byte > 0 ? byte - 1 : 0, text.size());
    while (start > 0 && std::isalpha(static_cast<unsigned char>(text[start - 1]))) --start;
    std::size_t end = start;
    while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;
    std::string word = text.substr(start, end - start);
    for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (word == "nan" || word == "infinity" || word == "inf") {
      return " (non-finite number '" + text.substr(start, end - start) + "': coordinates must be finite)";
    }
    return "";
  }

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    ThrowDataError(source_ + ": " + path + ": " + what);
  }

  const json& Member(const json& object, const std::string& path, const char* name) const {
    const auto it = object.find(name);
    if (it == object.end()) Fail(path, std::string("missing member \"") + name + "\"");
    return *it;
  }

  const json& ArrayMember(const json& object, const std::string& path, const char* name) const {
    const json& member = Member(object, path, name);
    if (!member.is_array()) {
      Fail(path + "." + name, "expected an array, found " + Describe(member));
    }
    return member;
  }

  void ReadObject(const json& object, const std::string& path, Level level) {
    if (!object.is_object()) Fail(path, "expected a GeoJSON object, found " + Describe(object));
    const json& type_member = Member(object, path, "type");
    if (!type_member.is_string()) {
      Fail(path + ".type", "expected a string, found " + Describe(type_member));
    }
    const std::string type = type_member.get<std::string>();
    const bool geometry_allowed = level != Level::kFeatureOfCollection;
    if (geometry_allowed && type == "Polygon") {
      ReadPolygon(ArrayMember(object, path, "coordinates"), path + ".coordinates");
    } else if (geometry_allowed && type == "MultiPolygon") {
      const json& polygons = ArrayMember(object, path, "coordinates");
      for (std::size_t i = 0; i < polygons.size(); ++i) {
        ReadPolygon(polygons[i], Index(path + ".coordinates", i));
      }
    } else if (level != Level::kGeometryOfFeature && type == "Feature") {
      const json& geometry = Member(object, path, "geometry");
      if (geometry.is_null()) Fail(path + ".geometry", "the feature has no geometry (null)");
      ReadObject(geometry, path + ".geometry", Level::kGeometryOfFeature);
    } else if (level == Level::kRoot && type == "FeatureCollection") {
      const json& features = ArrayMember(object, path, "features");
      for (std::size_t i = 0; i < features.size(); ++i) {
        ReadObject(features[i], Index(path + ".features", i), Level::kFeatureOfCollection);
      }
    } else {
      Fail(path + ".type", "unsupported GeoJSON type \"" + Printable(type) + "\" (expected " + Expected(level) + ")");
    }
  }

  static const char* Expected(Level level) {
    switch (level) {
      case Level::kRoot:
        return "Polygon, MultiPolygon, Feature or FeatureCollection";
      case Level::kFeatureOfCollection:
        return "Feature";
      case Level::kGeometryOfFeature:
        return "Polygon or MultiPolygon";
    }
    return "";
  }

  // `path` names the polygon's array of rings.
  void ReadPolygon(const json& rings, const std::string& path) {
    if (!rings.is_array()) Fail(path, "expected an array of rings, found " + Describe(rings));
    if (rings.empty()) Fail(path, "the polygon has no rings");
    const std::string label = PolygonLabel(static_cast<int>(out_.polygons.size())) + " (" + path + ")";
    PolygonWithHoles polygon;
    for (std::size_t r = 0; r < rings.size(); ++r) {
      Ring ring = ReadRing(rings[r], Index(path, r), label + ", " + RingName(static_cast<int>(r)));
      if (r == 0) {
        polygon.outer = std::move(ring);
      } else {
        polygon.holes.push_back(std::move(ring));
      }
    }
    out_.polygons.push_back(std::move(polygon));
    out_.labels.push_back(label);
  }

  Ring ReadRing(const json& positions, const std::string& path, const std::string& where) {
    if (!positions.is_array()) {
      Fail(path, "expected an array of positions, found " + Describe(positions));
    }
    Ring ring;
    ring.vertices.reserve(positions.size());
    for (std::size_t v = 0; v < positions.size(); ++v) {
      ring.vertices.push_back(ReadPosition(positions[v], Index(path, v)));
    }
    if (!DropClosingVertex(ring)) Fail(path + " (" + where + ")", NotClosedMessage(ring, "GeoJSON"));
    return ring;
  }

  // [x, y] or [x, y, altitude]; RFC 7946 allows the altitude, which a planar
  // safe set ignores.
  Point2 ReadPosition(const json& position, const std::string& path) const {
    if (!position.is_array() || position.size() < 2 || position.size() > 3) {
      Fail(path, "expected a position [x, y], found " + Describe(position));
    }
    double xy[2];
    for (std::size_t c = 0; c < position.size(); ++c) {
      if (!position[c].is_number()) {
        Fail(Index(path, c), "expected a number, found " + Describe(position[c]));
      }
      // The parser rejects NaN and overflowing literals, so x and y are finite.
      if (c < 2) xy[c] = position[c].get<double>();
    }
    return Point2(xy[0], xy[1]);
  }

  const std::string& source_;
  ParsedPolygons out_;
};

// ---------------------------------------------------------------------------
// Canonical WKT.

// 17 significant digits: reads back to the same double. -0 prints as 0 so
// that equal sets print equally.
void AppendNumber(std::string& out, double value) {
  if (value == 0.0) value = 0.0;
  char buffer[64];
  const std::to_chars_result result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  out.append(buffer, result.ptr);
}

void AppendRing(std::string& out, const Ring& ring) {
  out += '(';
  const std::vector<Point2>& v = ring.vertices;
  for (std::size_t k = 0; k <= v.size(); ++k) {  // k == size repeats vertex 0
    if (k > 0) out += ", ";
    AppendNumber(out, v[k % v.size()].x());
    out += ' ';
    AppendNumber(out, v[k % v.size()].y());
  }
  out += ')';
}

void AppendPolygon(std::string& out, const PolygonWithHoles& polygon) {
  out += '(';
  AppendRing(out, polygon.outer);
  for (const Ring& hole : polygon.holes) {
    out += ", ";
    AppendRing(out, hole);
  }
  out += ')';
}

// Regular files only (a FIFO would block, /dev/zero never end): src/file_io.h.
std::string ReadTextFile(const std::string& path) { return ReadFileToString(path); }

}  // namespace

namespace internal {

ParsedPolygons ParseWktPolygons(const std::string& text, const std::string& source) {
  return WktReader(text, source).Read();
}

ParsedPolygons ParseGeoJsonPolygons(const std::string& text, const std::string& source) {
  return GeoJsonReader(source).Read(text);
}

}  // namespace internal

SafeSet SafeSet::ReadFile(const std::string& path) {
  // ROS map_server occupancy maps by extension (the YAML names the image).
  auto ends_with = [&](const char* ext) {
    const std::size_t n = std::strlen(ext);
    return path.size() >= n && path.compare(path.size() - n, n, ext) == 0;
  };
  if (ends_with(".yaml") || ends_with(".yml")) return ReadOccupancyMap(path);
  const std::string text = ReadTextFile(path);
  std::size_t first = text.compare(0, kUtf8Bom.size(), kUtf8Bom) == 0 ? kUtf8Bom.size() : 0;
  first = text.find_first_not_of(" \t\r\n\f\v", first);
  if (first == std::string::npos) ThrowDataError(path + ": the file is empty");
  return text[first] == '{' ? ParseGeoJson(text, path) : ParseWkt(text, path);
}

std::string SafeSet::ToWkt() const {
  const std::vector<PolygonWithHoles>& all = polygons();
  std::string out = all.size() == 1 ? "POLYGON " : "MULTIPOLYGON (";
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i > 0) out += ", ";
    AppendPolygon(out, all[i]);
  }
  if (all.size() != 1) out += ')';
  return out;
}

}  // namespace diffeocert::geometry
