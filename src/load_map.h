// Opens a map by name: "shear" is the paper's Example 1, anything else a
// BiLipNet safetensors file.
#pragma once

#include <map>
#include <memory>
#include <string>

#include <diffeocert/src/map.h>

namespace diffeocert {

std::unique_ptr<DiffeoMap> LoadMap(const std::string& spec);

// The map with what certificates record about its file, from the one read
// that built the map (so the hash names exactly what was certified).
struct LoadedMap {
  std::unique_ptr<DiffeoMap> map;
  std::string sha256;                           // of the model file; empty for built-in maps
  std::map<std::string, std::string> metadata;  // the file's __metadata__
};
LoadedMap LoadMapWithProvenance(const std::string& spec);

}  // namespace diffeocert
