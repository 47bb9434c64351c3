// The world-to-model normalisation of a command that takes world points,
// resolved one way for every command: the caller's scale and offset (text, as
// --input-scale / --input-offset give them) over the model's own metadata
// (src/model_metadata.h) over a fallback (a scenario's, or the identity).
#pragma once

#include <optional>
#include <string>

#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::api {

// `base` with the given scale and/or offset (each one number or one per axis,
// comma-separated; empty: keep base's). Throws Error(kUsage) naming
// --input-scale / --input-offset.
Normalization OverrideNormalization(const std::string& scale, const std::string& offset, int dim,
                                    const Normalization& base);

// `source` says which: "flags", "model metadata", or `fallback_source`.
struct ResolvedNormalization {
  Normalization normalization;
  std::string source;
};
ResolvedNormalization ResolveModelNormalization(const std::string& scale, const std::string& offset,
                                                const DiffeoMap& map, const std::string& model_path,
                                                const std::optional<Normalization>& fallback = std::nullopt,
                                                const std::string& fallback_source = "identity (default)");

}  // namespace diffeocert::api
