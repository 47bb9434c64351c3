// The certificate as a short Markdown summary for CI (GitHub step summary
// style): the verdict in words (no emoji), a table with one row per property,
// the witnesses and the input hashes. Generic over "properties".
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace diffeocert::reports {

// Throws Error(kDataError) if `certificate` is not a diffeocert.certificate/1 object.
std::string RenderMarkdown(const nlohmann::json& certificate);

// Escapes text for a Markdown table cell or paragraph: backslash-escapes the
// punctuation Markdown or GitHub would interpret (including '|' and '<'),
// turns line breaks into spaces and replaces invalid UTF-8.
std::string EscapeMarkdown(const std::string& text);

}  // namespace diffeocert::reports
