// Certificates built by hand for the renderer tests, and a small structural
// XML/HTML checker (balanced tags, quoted attributes, only known entities).
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace diffeocert::reports::testing {

// The corridor as the CLI's SafeSet::ToWkt writes it: one ring, 16 vertices
// (the closing vertex repeated).
inline const char* kCorridorWkt =
    "POLYGON ((-8 -8, -2 -8, -2 0, -4 0, -4 -4, -6 -4, -6 4, 6 4, 6 -4, 4 -4, 4 0, 2 0, 2 -8, 8 -8, 8 8, "
    "-8 8, -8 -8))";
inline const char* kSquareWithHoleWkt = "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (4 4, 4 6, 6 6, 6 4, 4 4))";

inline constexpr double kLower = 0.5175166364225193;
inline constexpr double kUpper = 0.5175166364787085;
inline constexpr double kWitnessValue = 0.5175166364506141;

// A certified certificate shaped like `certify --scenario corridor` output.
inline nlohmann::json CertifiedCertificate() {
  return nlohmann::json::parse(R"JSON({
    "schema": "diffeocert.certificate/1",
    "verdict": "certified",
    "explanation": "every boundary point maps at distance >= 0.517517",
    "radius": 0.5175166364225193,
    "radius_mode": "max (open ball of radius lower_bound)",
    "center": [-0.8384107997939232, -0.8308498393783652],
    "center_point": [0.0, 6.0],
    "model": {"path": "../shared/testvectors/tv_uneven.safetensors",
              "sha256": "63b56638cdf4267a3eed262ca881564648afe1186316a3c80ab77ac633f1ac47",
              "architecture": {"kind": "bilipnet", "depth": 4, "dim": 2, "units": [16, 32, 8],
                               "parameters": 9187, "variant": "logmu-logtau"}},
    "safe_set": {"source": "scenario:corridor",
                 "sha256": "01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc",
                 "area": 160.0},
    "normalization": {"scale": [0.0625, 0.0625], "offset": [0.5, 0.5]},
    "tool": {"name": "diffeocert", "version": "0.1.0"},
    "properties": {
      "boundary_clearance": {
        "status": "certified",
        "statement": "min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding",
        "lower_bound": 0.5175166364225193, "upper_bound": 0.5175166364787085,
        "relative_gap": 1.085746050884842e-10, "proved": true,
        "witness": {"x_world": [-0.5771090553732456, 8.0], "x_model": [0.46393068403917215, 1.0],
                    "value": 0.5175166364506141, "edge": 14, "t": 0.5360693159608279},
        "method": "exact-relu-sweep", "worst_case_found_by": "nlopt-direct-l (confirmed by exact-relu-sweep)",
        "edges": 16, "pieces": 656, "splits": 580, "relaxed_units": 1160,
        "max_piece_rounding_bound": 3.687075281392253e-11, "evaluations": 5322, "seconds": 0.17456364
      },
      "center_preimage": {
        "status": "certified", "statement": "g^{-1}(c) lies in the interior of X_safe",
        "preimage_world": [0.0, 6.0], "preimage_model": [0.5, 0.875],
        "enclosure_radius_world": 4.469966610161071e-09,
        "detail": "preimage of the centre lies in the interior of the safe set"
      }
    }
  })JSON");
}

// The same at r = 0.6: the clearance is violated.
inline nlohmann::json ViolatedCertificate() {
  nlohmann::json c = CertifiedCertificate();
  c["verdict"] = "violated";
  c["radius"] = 0.6;
  c["radius_mode"] = "given";
  c["explanation"] = "boundary point (-0.577109, 8) maps at distance <= 0.517517 <= r = 0.6";
  c["properties"]["boundary_clearance"]["status"] = "violated";
  return c;
}

// Two more properties of the kinds the lead will add.
inline nlohmann::json WithExtraProperties(nlohmann::json c) {
  c["properties"]["coverage"] = {{"status", "measured"},
                                 {"statement", "share of D_safe points inside X'"},
                                 {"value", 0.9375},
                                 {"inside", 4687},
                                 {"total", 5000}};
  c["properties"]["local_lipschitz"] = {{"status", "inconclusive"},     {"statement", "sup sigma_max(G) over X'"},
                                        {"lower_bound", 3.25},          {"upper_bound", 4.5},
                                        {"method", "branch-and-bound"}, {"seconds", 2.5},
                                        {"detail", "budget exhausted"}};
  return c;
}

// The lead's planned keys (board: issue 7) as a hand-written fixture: certified
// local constants, velocity, stability, barrier and the sigma_min raster.
inline nlohmann::json WithPlannedConstants(nlohmann::json c) {
  c["world_unit"] = "m";
  c["lambda"] = 1.0;
  c["properties"]["lipschitz"] = nlohmann::json::parse(R"JSON({
    "status": "certified", "statement": "sigma(G(x)) over X', certified region by region",
    "method": "region enumeration", "seconds": 3.25,
    "sigma_min": {"status": "certified", "statement": "min over X' of sigma_min(G(x))",
                  "lower_bound": 0.0012712345678, "upper_bound": 0.0013098765432,
                  "witness": {"x_world": [-2.05, -0.25], "x_model": [0.371875, 0.484375], "value": 0.0013098765432},
                  "method": "region enumeration"},
    "sigma_max": {"status": "certified", "statement": "max over X' of sigma_max(G(x))",
                  "lower_bound": 360.51234567, "upper_bound": 368.23456789,
                  "witness": {"x_world": [3.9, -0.1], "x_model": [0.74375, 0.49375], "value": 360.51234567}},
    "sigma_max_hull": {"status": "certified", "statement": "max over the hull", "lower_bound": 360.5, "upper_bound": 371.75},
    "structural_mu": 5.2e-05, "structural_nu": 16384.5, "regions": 48211, "regions_hull": 51234})JSON");
  c["properties"]["velocity"] = nlohmann::json::parse(R"JSON({
    "status": "certified", "statement": "max over x, x* in X' of |f(x, x*)| at lambda",
    "upper_bound": 1713.0987654321, "upper_bound_world": 27409.580246913,
    "attained": {"x_world": [-2.05, -0.2], "goal_world": [3.0, -1.0], "value": 1650.2, "value_world": 26403.2},
    "paper_bound": 94540.123, "paper_bound_world": 1512641.968, "lambda": 1.0,
    "finite_time": {"lower_bound": 1.5, "upper_bound": 2.5, "lower_bound_world": 24.0, "upper_bound_world": 40.0},
    "seconds": 0.5})JSON");
  c["properties"]["stability"] = nlohmann::json::parse(R"JSON({
    "status": "certified", "statement": "|x(t) - x*| <= kappa e^{-lambda t} |x(0) - x*| on X'",
    "kappa": {"lower_bound": 271234.5, "upper_bound": 289654.25}, "kappa_structural": 315076923.1, "lambda": 1.0})JSON");
  c["properties"]["barrier"] = nlohmann::json::parse(R"JSON({
    "status": "certified", "statement": "dh/dt + 2 lambda h >= 0 on X'",
    "max_pushforward_residual": 1.25e-12, "min_barrier_margin": 0.0})JSON");
  // 4 x 4 cells over [-8, 8]^2, null outside X'.
  c["figures"]["sigma_min_raster"] = nlohmann::json::parse(R"JSON({
    "x0": -8, "y0": -8, "dx": 4, "dy": 4, "nx": 4, "ny": 4,
    "log10_values": [-2.9, null, null, -1.5, -2.0, null, null, -0.5, 0.1, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 2.5]})JSON");
  return c;
}

// Figure data as `certify` computes it (reports/figure_data.h), small.
inline nlohmann::json WithFigureData(nlohmann::json c) {
  c["safe_set"]["wkt"] = kCorridorWkt;
  c["world_unit"] = "m";
  c["figures"]["x_prime_boundary_world"] = {{-7, -7}, {7, -7}, {7, 7}, {-7, 7}, {-7, 6}, {6, 6}, {6, 5}, {-7, 5}};
  c["figures"]["boundary_image_z"] = {{{-2.0, -2.0}, {0.5, -2.1}, {0.6, 0.4}, {-2.0, 0.5}, {-2.0, -2.0}}};
  c["figures"]["witness_z"] = {-0.3, -1.35};
  c["figures"]["clearance_profile"] = {{"arc_length", {0, 4, 8, 12, 16, 20}},
                                       {"distance", {1.2, 0.9, 0.5175, 0.8, 1.5, 1.2}},
                                       {"ring_start", {0}},
                                       {"perimeter", 20},
                                       {"radius", 0.5175166364225193},
                                       {"witness", {{"arc_length", 8}, {"distance", 0.5175}}}};
  c["figures"]["trajectories"] = nlohmann::json::array();
  for (const char* goal : {"training goal", "unseen goal", "training goal"}) {
    const bool unseen = std::string(goal) == "unseen goal";
    c["figures"]["trajectories"].push_back(
        {{"goal", goal},
         {"goal_world", unseen ? nlohmann::json{3.0, -1.0} : nlohmann::json{0.0, 6.0}},
         {"goal_z", unseen ? nlohmann::json{-0.6, -0.7} : nlohmann::json{-0.84, -0.83}},
         {"goal_inside_ball", true},
         {"start_world", {-7, -7}},
         {"x_world", {{-7, -7}, {-7, 0}, {-5, 6}, {0, 6}}},
         {"z", {{-1.2, -1.2}, {-0.84, -0.83}}}});
  }
  return c;
}

// A violated run's leak: 3 cells outside the corridor and one boundary stretch inside the ball.
inline nlohmann::json WithLeak(nlohmann::json c) {
  c["figures"]["leak"] = {{"x0", -8.5},
                          {"y0", -8.5},
                          {"dx", 0.5},
                          {"dy", 0.5},
                          {"nx", 34},
                          {"ny", 34},
                          {"cells", {{14, 30}, {15, 30}, {16, 30}}},
                          {"cells_total", 3},
                          {"area_estimate", 0.75},
                          {"boundary_inside_ball_world", {{{-1, 8}, {0, 8}, {1, 8}}}},
                          {"ball_preimage_world", {{-2, 5}, {2, 5}, {2, 9}, {-2, 9}}}};
  return c;
}

inline int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

// Structural check of XML (or of our HTML, with its void elements): every
// tag is closed in order, attribute values are quoted, '&' only starts one of
// the five entities or a numeric reference, and no raw '<' in text.
inline ::testing::AssertionResult WellFormed(const std::string& doc, bool html = false) {
  static const std::set<std::string> kVoid = {"meta", "br", "hr", "img", "link", "input"};
  static const std::regex kEntity("^&(amp|lt|gt|quot|apos|#[0-9]+|#x[0-9a-fA-F]+);");
  std::vector<std::string> stack;
  auto bad = [&](std::size_t at, const std::string& what) {
    return ::testing::AssertionFailure() << what << " at offset " << at << ": "
                                         << doc.substr(at > 40 ? at - 40 : 0, 100);
  };
  auto entity_ok = [&](std::size_t at) { return std::regex_search(doc.substr(at, 12), kEntity); };
  std::size_t i = 0;
  while (i < doc.size()) {
    const char ch = doc[i];
    if (ch == '&') {
      if (!entity_ok(i)) return bad(i, "bare '&'");
      ++i;
      continue;
    }
    if (ch != '<') {
      ++i;
      continue;
    }
    if (doc.compare(i, 2, "<?") == 0 || doc.compare(i, 2, "<!") == 0) {
      const std::size_t end = doc.find('>', i);
      if (end == std::string::npos) return bad(i, "unterminated declaration");
      i = end + 1;
      continue;
    }
    const bool closing = doc.compare(i, 2, "</") == 0;
    std::size_t j = i + (closing ? 2 : 1);
    std::string name;
    while (j < doc.size() && (std::isalnum(static_cast<unsigned char>(doc[j])) || doc[j] == '-' || doc[j] == ':'))
      name += doc[j++];
    if (name.empty()) return bad(i, "raw '<'");
    bool self_closing = false;
    // Attributes.
    while (true) {
      while (j < doc.size() && std::isspace(static_cast<unsigned char>(doc[j]))) ++j;
      if (j >= doc.size()) return bad(i, "unterminated tag");
      if (doc[j] == '>') {
        ++j;
        break;
      }
      if (doc.compare(j, 2, "/>") == 0) {
        self_closing = true;
        j += 2;
        break;
      }
      if (closing) return bad(j, "attribute in a closing tag");
      std::size_t k = j;
      while (k < doc.size() && doc[k] != '=' && doc[k] != '>' && !std::isspace(static_cast<unsigned char>(doc[k]))) ++k;
      if (k == j || k >= doc.size() || doc[k] != '=') return bad(j, "attribute without a value");
      const char quote = doc[k + 1];
      if (quote != '"' && quote != '\'') return bad(k, "unquoted attribute");
      const std::size_t end = doc.find(quote, k + 2);
      if (end == std::string::npos) return bad(k, "unterminated attribute");
      for (std::size_t m = k + 2; m < end; ++m) {
        if (doc[m] == '<') return bad(m, "'<' in an attribute");
        if (doc[m] == '&' && !entity_ok(m)) return bad(m, "bare '&' in an attribute");
      }
      j = end + 1;
    }
    if (closing) {
      if (stack.empty() || stack.back() != name) return bad(i, "</" + name + "> does not close the open element");
      stack.pop_back();
    } else if (!self_closing && !(html && kVoid.count(name))) {
      if (name == "style") {  // raw text element: skip to its end
        const std::size_t end = doc.find("</style>", j);
        if (end == std::string::npos) return bad(i, "unterminated <style>");
        j = end;
      }
      stack.push_back(name);
    }
    i = j;
  }
  if (!stack.empty()) return ::testing::AssertionFailure() << "unclosed <" << stack.back() << ">";
  return ::testing::AssertionSuccess();
}

// The values of attribute `attr` of every <tag ...> element.
inline std::vector<std::string> Attributes(const std::string& doc, const std::string& tag, const std::string& attr) {
  std::vector<std::string> out;
  const std::regex element("<" + tag + "\\b[^>]*>");
  const std::regex value("\\b" + attr + "=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), element); it != std::sregex_iterator(); ++it) {
    const std::string e = it->str();
    std::smatch m;
    if (std::regex_search(e, m, value)) out.push_back(m[1]);
  }
  return out;
}

}  // namespace diffeocert::reports::testing
