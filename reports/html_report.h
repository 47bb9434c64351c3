// The certificate as a self-contained HTML page: inline CSS and SVG, no
// scripts, no external assets. Generic over "properties": every entry is shown.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace diffeocert::reports {

// Throws Error(kDataError) if `certificate` is not a diffeocert.certificate/1
// object (see docs/certificate-schema.md). A malformed safe_set.wkt does not
// throw: the page shows the parse error in place of the figure.
std::string RenderHtml(const nlohmann::json& certificate);

}  // namespace diffeocert::reports
