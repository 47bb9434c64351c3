// The checks every merge of split parts makes (reports/split_parts.h).
#include <diffeocert/reports/split_parts.h>

#include <map>

#include <diffeocert/src/error.h>

namespace diffeocert::reports {

std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix) {
  const auto join = [&](const std::string& key) { return prefix.empty() ? key : prefix + "." + key; };
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) return join(it.key());
      const std::string d = FirstDifference(it.value(), b.at(it.key()), join(it.key()));
      if (!d.empty()) return d;
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) return join(it.key());
    return "";
  }
  return a == b ? "" : (prefix.empty() ? "(top level)" : prefix);
}

void CheckShardsCoverOnce(const std::vector<PartShard>& parts, const std::string& covered) {
  if (parts.empty()) ThrowUsageError("merge needs at least one part");
  const int count = parts.front().count;
  std::map<int, const PartShard*> by_index;
  for (const PartShard& p : parts) {
    if (p.count != count)
      ThrowDataError(p.source + ": shard " + std::to_string(p.index) + "/" + std::to_string(p.count) +
                     ": shard count " + std::to_string(p.count) + " (parts must come from one --shard K/" +
                     std::to_string(count) + " split, as " + parts.front().source + ")");
    const auto [it, fresh] = by_index.emplace(p.index, &p);
    if (!fresh)
      ThrowDataError(p.source + ": shard " + std::to_string(p.index) + "/" + std::to_string(count) +
                     " given twice (also " + it->second->source + "); shards must be disjoint");
  }
  std::string missing;
  for (int k = 1; k <= count; ++k)
    if (!by_index.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
  if (!missing.empty())
    ThrowDataError("merge: shard(s) " + missing + " of " + std::to_string(count) + " missing; the parts do not cover " +
                   covered);
}

}  // namespace diffeocert::reports
