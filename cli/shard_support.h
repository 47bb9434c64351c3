// certify --shard K/N and diffeocert merge (cli/merge_command.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/edge_shard.h>

namespace diffeocert::cli {

// "K/N" with 1 <= K <= N; throws Error(kUsage) naming --shard.
verify::EdgeShard ParseShard(const std::string& text);

// Everything about a resolved certify request that the parts of one split
// must share: centre, radius, normalisation, options, the data file (path and
// SHA-256). The merge rebuilds the request from the parts' job and checks
// that it resolves to this.
nlohmann::json RequestToJson(const verify::CertifyRequest& q, const std::string& data_path,
                             const std::string& data_sha256);

// Runs shard `shard` of `job` (loaded, prepared and resolved as
// api::RunCertify does) and writes its partial certificate to `json_path`
// (stdout if empty or "-"). Returns the exit code (0: the part is written).
int WriteCertifyShard(const api::CertifyJob& job, const verify::EdgeShard& shard, const std::string& json_path);

Command AddMergeCommand(CLI::App& root);

}  // namespace diffeocert::cli
