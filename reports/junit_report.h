// The certificate as JUnit XML for CI: one testsuite named
// "diffeocert <model path> [<property name>]" (several gated models in one
// pipeline do not collide), one testcase per property with classname
// "diffeocert.<model path as a name>[.<property name>].<property>".
//   certified, measured -> passing testcase; <system-out> gives the bounds
//   violated            -> <failure message="violated: ... witness ...">
//   inconclusive        -> <error message="inconclusive: ...">, so a CI gate
//                          that only passes green test reports stops on it
//   skipped             -> <skipped message="not run: ...">; the core properties
//                          (boundary_clearance, center_preimage, coverage,
//                          lipschitz, velocity, stability, barrier,
//                          gradient_flow) appear as skipped when absent
//   any other status    -> <error message="unknown status ...">
// If the top-level verdict is violated or inconclusive but no property says
// so (e.g. no properties at all), an extra testcase "verdict" fails or errors
// so the report never passes a certificate whose verdict is not "certified".
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace diffeocert::reports {

// Throws Error(kDataError) if `certificate` is not a diffeocert.certificate/1 object.
std::string RenderJunit(const nlohmann::json& certificate);

}  // namespace diffeocert::reports
