#include <diffeocert/api/model_normalization.h>

#include <vector>

#include <diffeocert/src/parse_number.h>

namespace diffeocert::api {

ModelHints ReadMapHints(const DiffeoMap& map, const std::string& model_path) {
  const auto* metadata = map.metadata();
  return metadata ? ReadModelHints(*metadata, model_path, map.dim()) : ModelHints{};
}

Normalization OverrideNormalization(const std::string& scale, const std::string& offset, int dim,
                                    const Normalization& base) {
  if (scale.empty() && offset.empty()) return base;
  const std::vector<double> s = scale.empty() ? std::vector<double>{} : ParseNumberList(scale, "--input-scale");
  const std::vector<double> o = offset.empty() ? std::vector<double>{} : ParseNumberList(offset, "--input-offset");
  Normalization out = base;
  Normalization given = Normalization::FromLists(s, o, dim);
  if (!scale.empty()) out.scale = given.scale;
  if (!offset.empty()) out.offset = given.offset;
  return out;
}

ResolvedNormalization ResolveModelNormalization(const std::string& scale, const std::string& offset,
                                                const DiffeoMap& map, const std::string& model_path,
                                                const std::optional<Normalization>& fallback,
                                                const std::string& fallback_source) {
  ResolvedNormalization out{fallback.value_or(Normalization::Identity(map.dim())), fallback_source};
  const ModelHints hints = ReadMapHints(map, model_path);
  if (hints.normalization) out = {*hints.normalization, "model metadata"};
  if (!scale.empty() || !offset.empty()) {
    out.normalization = OverrideNormalization(scale, offset, map.dim(), out.normalization);
    out.source = "flags";
  }
  return out;
}

}  // namespace diffeocert::api
