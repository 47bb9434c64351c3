// The certificate as JSON (schema "diffeocert.certificate/1", documented in
// docs/certificate-schema.md): the machine-readable output of `certify`.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "verify/certificate.h"

namespace diffeocert::reports {

inline constexpr const char* kCertificateSchema = "diffeocert.certificate/1";

struct InputDescription {
  std::string model_path;
  std::string model_sha256;
  nlohmann::json architecture;
  std::string safe_set_source;
  std::string safe_set_sha256;
  double safe_set_area = 0;
  std::string safe_set_wkt;
  nlohmann::json normalization;
};

nlohmann::json CertificateToJson(const verify::Certificate& c, const InputDescription& inputs);

}  // namespace diffeocert::reports
