#include <diffeocert/reports/report_util.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/src/error.h>

namespace diffeocert::reports::internal {

namespace {

const nlohmann::json& EmptyObject() {
  static const nlohmann::json empty = nlohmann::json::object();
  return empty;
}

bool IsVerdict(const std::string& s) { return s == "certified" || s == "violated" || s == "inconclusive"; }

}  // namespace

void ValidateCertificate(const nlohmann::json& c) {
  if (!c.is_object()) ThrowDataError("certificate: expected a JSON object");
  const auto schema = StringAt(c, "schema");
  if (!schema) ThrowDataError("certificate: missing \"schema\"");
  if (*schema != kCertificateSchema)
    ThrowDataError("certificate: schema \"" + *schema + "\" is not " + kCertificateSchema);
  const auto verdict = StringAt(c, "verdict");
  if (!verdict || !IsVerdict(*verdict))
    ThrowDataError("certificate: \"verdict\" must be one of certified, violated, inconclusive");
  if (const auto* p = Find(c, "properties")) {
    if (!p->is_object()) ThrowDataError("certificate: \"properties\" must be an object");
    for (const auto& [name, value] : p->items())
      if (!value.is_object()) ThrowDataError("certificate: properties." + name + " must be an object");
  } else if (c.contains("properties")) {
    ThrowDataError("certificate: \"properties\" must be an object");
  }
}

const nlohmann::json& Properties(const nlohmann::json& c) {
  const auto* p = Find(c, "properties");
  return p && p->is_object() ? *p : EmptyObject();
}

std::string StatusOf(const nlohmann::json& property) { return StringAt(property, "status").value_or("unknown"); }

bool IsKnownStatus(const std::string& s) { return IsVerdict(s) || s == "measured" || s == "skipped"; }

const nlohmann::json* Find(const nlohmann::json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return nullptr;
  return &*it;
}

const nlohmann::json* FindPath(const nlohmann::json& j, std::initializer_list<const char*> keys) {
  const nlohmann::json* at = &j;
  for (const char* k : keys) {
    at = Find(*at, k);
    if (!at) return nullptr;
  }
  return at;
}

std::optional<double> NumberAt(const nlohmann::json& j, const char* key) {
  const auto* v = Find(j, key);
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::optional<std::string> StringAt(const nlohmann::json& j, const char* key) {
  const auto* v = Find(j, key);
  if (!v || !v->is_string()) return std::nullopt;
  return v->get<std::string>();
}

std::optional<std::array<double, 2>> PointOf(const nlohmann::json* j) {
  if (!j || !j->is_array() || j->size() < 2 || !(*j)[0].is_number() || !(*j)[1].is_number()) return std::nullopt;
  const std::array<double, 2> p{(*j)[0].get<double>(), (*j)[1].get<double>()};
  if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return std::nullopt;
  return p;
}

std::string SanitizeUtf8(const std::string& s) {
  static const char kReplacement[] = "\xEF\xBF\xBD";
  std::string out;
  out.reserve(s.size());
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = b[i];
    if (c < 0x80) {
      if (c < 0x20 && c != '\t' && c != '\n' && c != '\r')
        out += kReplacement;
      else
        out += static_cast<char>(c);
      ++i;
      continue;
    }
    int len = 0;
    uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF)
      len = 2, cp = c & 0x1F;
    else if (c >= 0xE0 && c <= 0xEF)
      len = 3, cp = c & 0x0F;
    else if (c >= 0xF0 && c <= 0xF4)
      len = 4, cp = c & 0x07;
    bool ok = len > 0 && i + len <= n;
    for (int k = 1; ok && k < len; ++k) {
      if ((b[i + k] & 0xC0) != 0x80)
        ok = false;
      else
        cp = (cp << 6) | (b[i + k] & 0x3F);
    }
    if (ok) {
      const uint32_t min = len == 2 ? 0x80 : len == 3 ? 0x800 : 0x10000;
      ok = cp >= min && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF) && cp != 0xFFFE && cp != 0xFFFF;
    }
    if (ok) {
      out.append(s, i, len);
      i += len;
    } else {
      out += kReplacement;
      ++i;
    }
  }
  return out;
}

std::string EscapeXml(const std::string& raw) {
  const std::string s = SanitizeUtf8(raw);
  std::string out;
  out.reserve(s.size() + 16);
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string FormatNumber(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return nlohmann::json(x).dump();  // shortest round-trip representation
}

std::string FormatValue(const nlohmann::json& v) {
  if (v.is_number_float()) return FormatNumber(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "null";
  if (v.is_array() && !v.empty()) {
    bool scalars = true;
    for (const auto& e : v) scalars = scalars && (e.is_number() || e.is_string() || e.is_boolean());
    if (scalars) {
      std::string out = "[";
      const std::size_t shown = v.size() <= 16 ? v.size() : 8;
      for (std::size_t k = 0; k < shown; ++k) out += (k ? ", " : "") + FormatValue(v[k]);
      if (shown < v.size()) out += ", ... (" + std::to_string(v.size()) + " values)";
      return out + "]";
    }
  }
  return DumpJson(v);
}

std::string FormatReadable(double x, int significant) { return FormatRounded(x, Rounding::kNearest, significant); }

std::string FormatPercent(double share) {
  if (!std::isfinite(share)) return FormatNumber(share);
  return FormatRoundedFixed(share, Rounding::kNearest, 2, 2) + "%";
}

std::string FormatBound(double x, Rounding rounding, int significant) {
  return FormatRounded(x, rounding, significant);
}
std::string FormatUpper(double x, int significant) { return FormatRounded(x, Rounding::kUp, significant); }
std::string FormatLower(double x, int significant) { return FormatRounded(x, Rounding::kDown, significant); }
std::string FormatBoundExact(double x, Rounding rounding) { return FormatRoundedExact(x, rounding); }
std::string FormatUpperExact(double x) { return FormatRoundedExact(x, Rounding::kUp); }
std::string FormatLowerExact(double x) { return FormatRoundedExact(x, Rounding::kDown); }

std::string FormatPercentLower(double share) {
  if (!std::isfinite(share)) return FormatNumber(share);
  return FormatRoundedFixed(share, Rounding::kDown, 2, 2) + "%";
}

std::string FormatPercentUpper(double share) {
  if (!std::isfinite(share)) return FormatNumber(share);
  return FormatRoundedFixed(share, Rounding::kUp, 2, 2) + "%";
}

std::string FormatCount(double n) {
  if (std::isfinite(n) && n == std::floor(n) && std::fabs(n) < 9007199254740992.0)
    return std::to_string(static_cast<long long>(n));
  return FormatNumber(n);
}

std::string FormatRadius(const nlohmann::json& c, double r, int significant) {
  const std::string safety = StringAt(c, "safety_verdict").value_or(StringAt(c, "verdict").value_or(""));
  const nlohmann::json* bc = FindPath(c, {"properties", "boundary_clearance"});
  const auto lo = bc ? NumberAt(*bc, "lower_bound") : std::nullopt;
  const auto hi = bc ? NumberAt(*bc, "upper_bound") : std::nullopt;
  if (safety == "certified" && lo) return FormatRoundedWithin(r, Rounding::kDown, *lo, significant);
  if (safety == "violated" && hi && bc && StatusOf(*bc) == "violated")
    return FormatRoundedWithin(r, Rounding::kUp, *hi, significant);
  return significant > 0 ? FormatRounded(r, Rounding::kNearest, significant)
                         : FormatRoundedExact(r, Rounding::kNearest);
}

std::string FormatSeconds(double s) {
  if (!std::isfinite(s)) return FormatNumber(s) + " s";
  char buf[64];
  if (std::fabs(s) >= 1)
    std::snprintf(buf, sizeof buf, "%.2f s", s);
  else
    std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

std::string DumpJson(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

// ---------------------------------------------------------------- WKT

namespace {

class WktReader {
 public:
  explicit WktReader(const std::string& text) : s_(text) {}

  std::vector<WktPolygon> Read() {
    SkipSrid();
    const std::string tag = Word();
    std::vector<WktPolygon> out;
    if (tag == "POLYGON") {
      SkipDimension();
      if (!TryWord("EMPTY")) out.push_back(Polygon());
    } else if (tag == "MULTIPOLYGON") {
      SkipDimension();
      if (!TryWord("EMPTY")) {
        Expect('(');
        do {
          if (TryWord("EMPTY")) continue;
          out.push_back(Polygon());
        } while (TryChar(','));
        Expect(')');
      }
    } else {
      Fail(tag.empty() ? "expected POLYGON or MULTIPOLYGON" : "unsupported geometry " + tag);
    }
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == ';') ++pos_;
    SkipSpace();
    if (pos_ != s_.size()) Fail("unexpected text after the geometry");
    return out;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    ThrowDataError("safe_set.wkt: " + what + " at character " + std::to_string(pos_));
  }

  void SkipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }

  std::string Word() {
    SkipSpace();
    std::string w;
    while (pos_ < s_.size() && std::isalpha(static_cast<unsigned char>(s_[pos_])))
      w += static_cast<char>(std::toupper(static_cast<unsigned char>(s_[pos_++])));
    return w;
  }

  bool TryWord(const char* word) {
    const std::size_t save = pos_;
    if (Word() == word) return true;
    pos_ = save;
    return false;
  }

  void SkipSrid() {
    SkipSpace();
    const std::size_t save = pos_;
    if (Word() == "SRID") {
      const std::size_t semi = s_.find(';', pos_);
      if (semi == std::string::npos) Fail("SRID without ';'");
      pos_ = semi + 1;
    } else {
      pos_ = save;
    }
  }

  void SkipDimension() {
    if (!TryWord("ZM") && !TryWord("Z")) TryWord("M");
  }

  bool TryChar(char c) {
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  void Expect(char c) {
    if (!TryChar(c)) Fail(std::string("expected '") + c + "'");
  }

  bool AtNumber() {
    SkipSpace();
    if (pos_ >= s_.size()) return false;
    const char c = s_[pos_];
    return std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
  }

  double Number() {
    SkipSpace();
    std::size_t start = pos_;
    if (start < s_.size() && s_[start] == '+') ++start;  // from_chars rejects a leading '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(s_.data() + start, s_.data() + s_.size(), v);
    if (ec != std::errc() || end == s_.data() + start) Fail("expected a number");
    pos_ = static_cast<std::size_t>(end - s_.data());
    if (!std::isfinite(v)) Fail("non-finite coordinate");
    return v;
  }

  std::vector<Point> RingText() {
    Expect('(');
    std::vector<Point> ring;
    do {
      Point p{Number(), Number()};
      while (AtNumber()) Number();  // Z and/or M
      ring.push_back(p);
    } while (TryChar(','));
    Expect(')');
    if (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();
    if (ring.size() < 3) Fail("a ring needs at least 3 distinct vertices");
    return ring;
  }

  WktPolygon Polygon() {
    WktPolygon p;
    Expect('(');
    do p.rings.push_back(RingText());
    while (TryChar(','));
    Expect(')');
    return p;
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

}  // namespace

std::vector<WktPolygon> ParseWkt(const std::string& text) { return WktReader(text).Read(); }

std::string VerdictHeading(const nlohmann::json& c) {
  std::string upper = *StringAt(c, "verdict");
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char ch) { return std::toupper(ch); });
  return upper;
}

}  // namespace diffeocert::reports::internal
