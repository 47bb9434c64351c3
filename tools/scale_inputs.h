// Generators of large inputs for benchmarks and tests: polygons with many
// vertices and realistic occupancy-grid maps. Deterministic for a seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::tools {

// The corridor scenario's polygon with `vertices` vertices: every edge
// subdivided in proportion to its length, the new vertices pushed inward by
// up to `amplitude` (world metres, uniform), tapering to zero within
// 4 * amplitude of the corners so the ring stays simple (a scanned wall).
// The result lies inside the corridor, so the corridor's models apply.
std::vector<geometry::PolygonWithHoles> NoisyCorridor(int vertices, double amplitude = 1e-3, uint64_t seed = 1);

// An 8-bit grey image, row 0 at the top (as stored in image files).
struct GreyImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;
  uint8_t& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

// Pixel values of a map_saver map (thresholds 0.65 / 0.196, negate 0).
inline constexpr uint8_t kFreePixel = 254, kOccupiedPixel = 0, kUnknownPixel = 205;

struct BuildingMapOptions {
  double length = 300;       // metres along the building
  double depth = 40;         // metres across
  double resolution = 0.05;  // metres per cell
  uint64_t seed = 1;
  double wall_roughness = 0.08;  // probability that a wall-surface cell is flipped
  double speckle = 2e-5;         // probability of an isolated occupied cell in free space
};

// A floor of a building: two long corridors joined by cross corridors, rooms
// with doors on both sides, a hall with round pillars, a diagonal passage,
// furniture, rough walls, sensor speckle and unexplored (unknown) rooms,
// surrounded by unknown space. Metres of corridor: about 2 * length.
GreyImage MakeBuildingMap(const BuildingMapOptions& options);

// Writers (binary PGM P5; PNG 8-bit grey via libpng; the map_server YAML with
// thresholds 0.65 / 0.196, negate 0, origin (x, y, 0)). Throw Error(kNoInput)
// when the file cannot be written.
void WritePgm(const std::string& path, const GreyImage& image);
void WritePng(const std::string& path, const GreyImage& image);
void WriteMapYaml(const std::string& path, const std::string& image_name, double resolution, double origin_x,
                  double origin_y, bool negate = false);

}  // namespace diffeocert::tools
