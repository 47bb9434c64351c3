// certify --shard K/N and diffeocert merge (cli/merge_command.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_support.h"
#include "reports/certificate_json.h"
#include "verify/certificate.h"
#include "verify/edge_shard.h"

namespace diffeocert::cli {

// "K/N" with 1 <= K <= N; throws Error(kUsage) naming --shard.
verify::EdgeShard ParseShard(const std::string& text);

// Everything about a certify request that the parts of one split must share
// and the merge needs to finish it: centre, radius, normalisation, options,
// the data file (path and SHA-256). RequestFromJson is its inverse (map,
// safe set and data are left for the caller).
nlohmann::json RequestToJson(const verify::CertifyRequest& q, const std::string& data_path,
                             const std::string& data_sha256);
verify::CertifyRequest RequestFromJson(const nlohmann::json& j, const std::string& source);

// Runs one shard and writes its partial certificate to `json_path` (stdout if
// empty). Returns the exit code (0: the part is written).
int WriteCertifyShard(const verify::CertifyRequest& q, const verify::EdgeShard& shard,
                      const reports::InputDescription& inputs, const nlohmann::json& request,
                      const std::string& json_path);

Command AddMergeCommand(CLI::App& root);

}  // namespace diffeocert::cli
