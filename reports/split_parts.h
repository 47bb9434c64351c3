// The checks every merge of the parts of one split run makes (`certify
// --shard K/N` parts in reports/partial_certificate.h, `plan --shard K/N`
// parts in api/plan_merge.cpp): what the parts share, and that their shards
// cover the split once.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace diffeocert::reports {

// The first key (dotted path, objects compared recursively in `a`'s key
// order, then keys only `b` has) where `a` and `b` differ; "" when equal.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix = "");

struct PartShard {
  int index = 1, count = 1;
  std::string source;  // file name, for messages
};
// Refuses (Error(kDataError), one line naming the shard and file) a shard
// count other than the first part's, a shard given twice and missing shards;
// `covered` says what the split covers ("every boundary edge").
void CheckShardsCoverOnce(const std::vector<PartShard>& parts, const std::string& covered);

}  // namespace diffeocert::reports
