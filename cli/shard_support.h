// certify --shard K/N and diffeocert merge (cli/merge_command.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "api/certify_job.h"
#include "cli/cli_support.h"
#include "verify/certificate.h"
#include "verify/edge_shard.h"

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

// The parts of one split, checked by what they share and by shard:
// FirstDifference names the first key (dotted path, objects compared
// recursively in `a`'s key order, then keys only `b` has) where `a` and `b`
// differ; "" when they are equal.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix = "");
struct PartShard {
  int index = 1, count = 1;
  std::string source;  // file name, for messages
};
// Refuses (Error(kDataError), one line naming the shard and file) a shard
// count other than the first part's, a shard given twice and missing shards;
// `covered` says what the split covers ("every boundary edge").
void CheckShardsCoverOnce(const std::vector<PartShard>& parts, const std::string& covered);

Command AddMergeCommand(CLI::App& root);

}  // namespace diffeocert::cli
