// The certificate's entries for the paper's dynamic statements that the
// planner work adds: properties.gradient_flow (S9) and properties.moving_goal
// (S7). Written by CertificateToJson; documented in docs/certificate-schema.md.
#pragma once

#include <nlohmann/json.hpp>

#include <diffeocert/verify/gradient_flow.h>
#include <diffeocert/verify/moving_goal.h>

namespace diffeocert::reports {

nlohmann::json GradientFlowJson(const verify::GradientFlowResult& r);
nlohmann::json MovingGoalJson(const verify::MovingGoalResult& r);

}  // namespace diffeocert::reports
