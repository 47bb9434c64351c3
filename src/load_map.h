// Opens a map by name: "shear" is the paper's Example 1, anything else a
// BiLipNet safetensors file.
#pragma once

#include <memory>
#include <string>

#include "src/map.h"

namespace diffeocert {

std::unique_ptr<DiffeoMap> LoadMap(const std::string& spec);

}  // namespace diffeocert
