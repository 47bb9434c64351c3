// The certificate as JSON (schema "diffeocert.certificate/1", documented in
// docs/certificate-schema.md): the machine-readable output of `certify`.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <diffeocert/verify/certificate.h>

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
  // What else shaped the certificate (each omitted when null / empty):
  nlohmann::json options;             // requested method, tolerance, search, lambda, sources of defaults
  nlohmann::json data_file;           // {"path", "sha256", "points"} of --data
  std::string created_utc;            // "2025-01-31T12:00:00Z"
  std::vector<std::string> warnings;  // e.g. the safe set extends beyond the model's training box
};

nlohmann::json CertificateToJson(const verify::Certificate& c, const InputDescription& inputs);

// Removes what differs between two runs on the same inputs: every "seconds"
// entry (wall times) and "created_utc". What is left is byte-identical for
// the same inputs at any thread count (`certify --reproducible`).
void RemoveTimings(nlohmann::json* certificate);

}  // namespace diffeocert::reports
