// What a model says about how it was trained, and the world-to-model
// normalisation of a command that takes world points, resolved one way for
// every command: the caller's scale and offset (text, as --input-scale /
// --input-offset give them) over the model's own metadata
// (src/model_metadata.h) over a fallback (a scenario's, or the identity).
#pragma once

#include <optional>
#include <string>

#include <diffeocert/src/map.h>
#include <diffeocert/src/model_metadata.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::api {

// The map's metadata read as hints (ReadModelHints; none for a map without
// metadata): the one place commands read a model's normalisation, training
// goal, box, safe set, sphere world and robot radius. Error(kDataError)
// naming `model_path` and the key for a malformed one.
ModelHints ReadMapHints(const DiffeoMap& map, const std::string& model_path);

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
