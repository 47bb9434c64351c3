// The words the HTML and Markdown reports share: what was proved in one
// sentence, the key numbers rounded for reading (with their exact values), a
// one-line result per property, and what to do next after a violated or
// inconclusive run. Reads the certificate JSON only and tolerates absent keys
// (the lead's lipschitz / velocity / stability entries are used when present).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace diffeocert::reports::internal {

// The model's name for headings: its file name ("corridor.safetensors"), or the path as given.
std::string ModelName(const nlohmann::json& certificate);
// "m" or "world units".
std::string WorldUnit(const nlohmann::json& certificate);

// One or two sentences in plain words: what was proved (or refuted), at which radius.
std::string Headline(const nlohmann::json& certificate);

struct Fact {
  std::string label;     // "coverage"
  std::string readable;  // "98.16% of the safe set (157.05 of 160 m^2)"
  std::string exact;     // "0.9815999..." (for a title attribute / details), may be empty
  std::string note;      // "certified", "measured", "sampled, not proved"
};
// Radius, coverage, certified velocity, kappa and sigma_min (or their sampled values), gates.
std::vector<Fact> KeyFacts(const nlohmann::json& certificate);

// A property's result rounded for reading ("r* = 2.4583 (relative gap 3.4e-11)"), and
// the same numbers exactly (shortest round-trip) for a tooltip.
std::string ResultText(const std::string& name, const nlohmann::json& property, const nlohmann::json& certificate);
std::string ExactText(const std::string& name, const nlohmann::json& property);

// After a violated or inconclusive run: what to try next (empty when certified).
std::string NextStep(const nlohmann::json& certificate);

}  // namespace diffeocert::reports::internal
