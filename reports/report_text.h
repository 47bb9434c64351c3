// The words the HTML and Markdown reports share: what was proved in one
// sentence, the key numbers rounded for reading (with their exact values), a
// one-line result per property, and what to do next after a violated or
// inconclusive run. Reads the certificate JSON only and tolerates absent keys
// (the lead's lipschitz / velocity / stability entries are used when present).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace diffeocert::reports::internal {

// The model's name for headings: its file name ("corridor.safetensors"), or the path as given.
std::string ModelName(const nlohmann::json& certificate);
// "m" or "world units".
std::string WorldUnit(const nlohmann::json& certificate);

// The safe set in words: "the built-in corridor scenario (160 m^2)", "rooms/a.geojson (42 m^2)";
// empty without a source.
std::string SafeSetWords(const nlohmann::json& certificate);

// One or two sentences in plain words: what was proved (or refuted), at which radius.
std::string Headline(const nlohmann::json& certificate);

struct Fact {
  std::string label;     // "coverage"
  std::string readable;  // "98.16% of the safe set (157.05 of 160 m^2)"
  std::string exact;     // "stability.kappa.upper_bound = 1059.4522862534157" (a title attribute), may be empty
  std::string note;      // "certified", "measured", "sampled, not proved"
};
// Radius, coverage, certified velocity, kappa and sigma_min (or their sampled values), gates.
std::vector<Fact> KeyFacts(const nlohmann::json& certificate);

// A property's result rounded for reading ("r* = 2.4583 (relative gap 3.4e-11)"), and
// the same numbers with every digit for a tooltip ("boundary_clearance.lower_bound = 2.4432950845938394";
// bounds on their safe side, report_util.h).
std::string ResultText(const std::string& name, const nlohmann::json& property, const nlohmann::json& certificate);
std::string ExactText(const std::string& name, const nlohmann::json& property);
// The method column: the "method" string, cut to its first clause (with "...") past 40 characters.
std::string MethodText(const nlohmann::json& property);

// The properties table's rows, in key order: one per property, except S9
// (gradient_flow), which is two claims of opposite outcome and gets a row for
// each: the natural gradient flow (the planner's, proved invariant) and the
// plain gradient flow (a comparison that leaves X', outside the verdict).
struct PropertyRow {
  std::string name;       // "lipschitz", "gradient_flow.natural_gradient"
  std::string status;     // its own status
  std::string statement;  // what the row claims
  std::string result;     // ResultText, or the sub-claim's result
  std::string exact;      // ExactText (tooltip), may be empty
  std::string method;     // MethodText
  std::optional<double> seconds;
  const nlohmann::json* property = nullptr;  // the certificate's entry (witness, details)
};
std::vector<PropertyRow> PropertyRows(const nlohmann::json& certificate);

// After a violated or inconclusive run: what to try next (empty when certified).
std::string NextStep(const nlohmann::json& certificate);

}  // namespace diffeocert::reports::internal
