// The certificate as JUnit XML for CI: one testsuite "diffeocert", one
// testcase per property (classname "diffeocert.<property>").
//   certified, measured -> passing testcase; <system-out> gives the bounds
//   violated            -> <failure message="violated: ... witness ...">
//   inconclusive        -> <error message="inconclusive: ...">, so a CI gate
//                          that only passes green test reports stops on it
//   any other status    -> <error message="unknown status ...">
// If the top-level verdict is violated or inconclusive but no property says
// so (e.g. no properties at all), an extra testcase "verdict" (classname
// "diffeocert.verdict") fails or errors so the report never passes a
// certificate whose verdict is not "certified".
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace diffeocert::reports {

// Throws Error(kDataError) if `certificate` is not a diffeocert.certificate/1 object.
std::string RenderJunit(const nlohmann::json& certificate);

}  // namespace diffeocert::reports
