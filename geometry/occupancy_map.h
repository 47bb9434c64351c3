// Occupancy-grid maps, as robots carry them (the ROS map_server format: a
// YAML file naming a PGM or PNG image), turned into safe sets.
//
// The safe set is the free space, shrunk so that a certificate on it remains
// one for the map:
//   1. free cells (see ClassifyPixel) form the set F, a union of closed squares;
//      its boundary is traced cell edge by cell edge (free 4-connected, so two
//      free cells touching at a corner are separate components);
//   2. every boundary ring is moved a quarter cell into F (erosion of F by an
//      axis-aligned square of half-side resolution / 4), which also separates
//      rings that touch at a corner;
//   3. the rings are simplified by chords that only cut into the eroded set,
//      never further than `tolerance_cells` from the ring they replace, and
//      never meeting any other ring.
// Result, with e = (sqrt(2) / 4 + tolerance_cells) * resolution:
//   every point of the safe set lies in F, at least resolution / 4 from every
//   non-free cell; every point of F farther than e from every non-free cell
//   (and from the image border) lies in the safe set.
// tests/geometry/occupancy_map_test.cpp checks the first statement with
// CGAL's exact predicates on a synthetic map and a realistic one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry {

enum class CellState : uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

// How pixel values become cell states (the map_server's "mode").
enum class MapMode { kTrinary, kScale, kRaw };

struct MapMetadata {
  std::string image;               // as written in the YAML (relative to its folder unless absolute)
  double resolution = 0;           // metres per cell
  Point2 origin = Point2::Zero();  // world position of the lower-left corner of the lower-left cell
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  bool negate = false;
  MapMode mode = MapMode::kTrinary;
};

// The map_server's rule for one pixel, given the average of its colour
// channels (0..255, alpha excluded, integer division as map_server does):
// with v = negate ? 255 - average : average and p = (255 - v) / 255,
// occupied if p > occupied_thresh, free if p < free_thresh, unknown otherwise;
// in raw mode a cell is free iff v == 0.
CellState ClassifyPixel(int average, const MapMetadata& meta);

struct OccupancyGrid {
  int width = 0, height = 0;  // cells
  MapMetadata meta;
  std::vector<CellState> cells;  // row-major, row 0 at the bottom (world y up)
  std::string source;            // the YAML path, for messages

  CellState at(int column, int row) const {
    return cells[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(column)];
  }
  // False outside the grid: the world beyond the image is not free.
  bool IsFree(int column, int row) const {
    return column >= 0 && row >= 0 && column < width && row < height && at(column, row) == CellState::kFree;
  }
  // World box of a cell.
  Box CellBox(int column, int row) const;
};

// Reads the YAML file and the image it names (PGM P2/P5 with maxval 255, or
// PNG: grey, grey+alpha, RGB, RGBA, palette; 8 or 16 bits). Every key of the
// map_server format is required except `mode` (default trinary); a non-zero
// yaw is refused (rotated maps are not supported). Errors are one line naming
// the file and the key or pixel: Error(kNoInput) for missing files and for
// paths that are not regular files (a folder, a FIFO, /dev/zero),
// Error(kDataError) for everything else. An image may hold at most
// kMaxMapPixels pixels, and must hold the data its header declares (a PGM's
// bytes, a PNG's at most 1032:1 deflate ratio): both checked before any
// pixel buffer is allocated.
inline constexpr int64_t kMaxMapPixels = int64_t{1} << 28;  // 268,435,456, e.g. 16384 x 16384
OccupancyGrid ReadOccupancyGrid(const std::string& yaml_path);

struct OccupancyOptions {
  // Largest distance, in cells, between a simplified ring and the eroded ring
  // it replaces; in (0, 1.25] (the containment argument needs it below 1.5).
  // Rounded down to a multiple of 1/64 cell (the arithmetic is exact integers).
  double tolerance_cells = 1.0;
};

struct OccupancyConversion {
  int64_t free_cells = 0, occupied_cells = 0, unknown_cells = 0;
  int components = 0;  // polygons (free 4-connected components)
  int holes = 0;
  int64_t traced_vertices = 0;  // corners of the traced rings
  int64_t vertices = 0;         // after simplification
  double erosion_world = 0;     // resolution / 4
  double tolerance_world = 0;   // the tolerance used, metres
  double max_error_world = 0;   // e above
};

// Throws Error(kDataError) if the grid has no free cell.
SafeSet SafeSetFromOccupancyGrid(const OccupancyGrid& grid, const OccupancyOptions& options = {},
                                 OccupancyConversion* conversion = nullptr);

// ReadOccupancyGrid + SafeSetFromOccupancyGrid (SafeSet::ReadFile uses this
// for .yaml / .yml files).
SafeSet ReadOccupancyMap(const std::string& yaml_path, const OccupancyOptions& options = {},
                         OccupancyConversion* conversion = nullptr);

}  // namespace diffeocert::geometry
