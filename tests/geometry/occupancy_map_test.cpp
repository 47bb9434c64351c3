// ROS map_server maps as safe sets. The statement that makes a certificate on
// the safe set one for the map, "the safe set lies in the free cells", is
// checked exactly: no edge of the safe set meets a closed non-free cell
// (CGAL's exact predicates, cell corners as exact sums origin + resolution * k)
// and every non-free cell's centre lies outside the safe set (exact Locate).
// The other direction (at most e is lost near the walls) is sampled.
#include <diffeocert/geometry/occupancy_map.h>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "tests/geometry/geometry_test_util.h"
#include "tools/scale_inputs.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::geometry {
namespace {

namespace fs = std::filesystem;
using Exact = CGAL::Exact_predicates_exact_constructions_kernel;

class TempDir {
 public:
  TempDir()
      : path_(fs::temp_directory_path() /
              ("diffeocert-map-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// '.' free, '#' occupied, '?' unknown; the first string is the top row.
// Features: a room with a 3x3 block holding a one-cell island, an unknown
// block, a one-cell corridor, free cells touching only at corners (a
// separate room, a single cell, and the main region touching itself), a
// staircase wall.
const std::vector<std::string> kArt = {
    "????????????????????????",  //
    "?######################?",  //
    "?#.........#..........#?",  //
    "?#.........#..........#?",  //
    "?#..###....#...??.....#?",  //
    "?#..#.#....#...??.....#?",  //
    "?#..###........??.....#?",  //
    "?#.........#..........#?",  //
    "?######.####....#.....#?",  //
    "?#....#.#.......##....#?",  //
    "?#.....#.........##...#?",  //
    "?#....#.#.........##..#?",  //
    "?######################?",  //
    "????????????????????????",  //
};

tools::GreyImage ImageOf(const std::vector<std::string>& art, bool negate = false) {
  tools::GreyImage img;
  img.height = static_cast<int>(art.size());
  img.width = static_cast<int>(art[0].size());
  for (const std::string& row : art) {
    EXPECT_EQ(static_cast<int>(row.size()), img.width);
    for (char c : row) {
      const uint8_t v = c == '.' ? tools::kFreePixel : c == '#' ? tools::kOccupiedPixel : tools::kUnknownPixel;
      img.pixels.push_back(negate ? static_cast<uint8_t>(255 - v) : v);
    }
  }
  return img;
}

// The exact check of "every point of the safe set lies in a free cell".
// Returns the number of violations (0 expected), after checking every edge
// against the non-free cells near it and every non-free cell's centre.
int64_t CountContainmentViolations(const SafeSet& set, const OccupancyGrid& g) {
  const double res = g.meta.resolution;
  const Exact::FT ox(g.meta.origin.x()), oy(g.meta.origin.y()), r(res);
  auto cell_box = [&](int c, int row) {
    return Exact::Iso_rectangle_2(Exact::Point_2(ox + r * c, oy + r * row),
                                  Exact::Point_2(ox + r * (c + 1), oy + r * (row + 1)));
  };
  const Exact::Iso_rectangle_2 image(Exact::Point_2(ox, oy), Exact::Point_2(ox + r * g.width, oy + r * g.height));
  int64_t violations = 0;
  for (const BoundaryEdge& e : set.BoundaryEdges()) {
    const Exact::Point_2 a(e.a.x(), e.a.y()), b(e.b.x(), e.b.y());
    // The image is convex: both ends inside keeps the edge inside.
    if (image.has_on_unbounded_side(a) || image.has_on_boundary(a)) ++violations;
    const Exact::Segment_2 s(a, b);
    // Candidate cells: one cell of slack around the double-precision cover.
    const double ymin = std::min(e.a.y(), e.b.y()), ymax = std::max(e.a.y(), e.b.y());
    const int r0 = std::max(0, static_cast<int>(std::floor((ymin - g.meta.origin.y()) / res)) - 1);
    const int r1 = std::min(g.height - 1, static_cast<int>(std::floor((ymax - g.meta.origin.y()) / res)) + 1);
    for (int row = r0; row <= r1; ++row) {
      const double ylo = std::max(ymin, g.meta.origin.y() + res * row),
                   yhi = std::min(ymax, g.meta.origin.y() + res * (row + 1));
      double xa, xb;
      if (e.a.y() == e.b.y()) {
        xa = std::min(e.a.x(), e.b.x());
        xb = std::max(e.a.x(), e.b.x());
      } else {
        const double s_lo = (std::clamp(ylo, ymin, ymax) - e.a.y()) / (e.b.y() - e.a.y());
        const double s_hi = (std::clamp(yhi, ymin, ymax) - e.a.y()) / (e.b.y() - e.a.y());
        xa = e.a.x() + std::clamp(std::min(s_lo, s_hi), 0.0, 1.0) * (e.b.x() - e.a.x());
        xb = e.a.x() + std::clamp(std::max(s_lo, s_hi), 0.0, 1.0) * (e.b.x() - e.a.x());
        if (xa > xb) std::swap(xa, xb);
      }
      const int c0 = std::max(0, static_cast<int>(std::floor((xa - g.meta.origin.x()) / res)) - 1);
      const int c1 = std::min(g.width - 1, static_cast<int>(std::floor((xb - g.meta.origin.x()) / res)) + 1);
      for (int c = c0; c <= c1; ++c)
        if (g.at(c, row) != CellState::kFree && CGAL::do_intersect(s, cell_box(c, row))) ++violations;
    }
  }
  // No edge meets a non-free cell, so each such cell lies wholly inside or
  // wholly outside the set: its centre decides. The double centre is at least
  // res / 4 - (rounding, far below 1e-12 res) inside its exact cell.
  for (int row = 0; row < g.height; ++row)
    for (int c = 0; c < g.width; ++c) {
      if (g.at(c, row) == CellState::kFree) continue;
      const Box box = g.CellBox(c, row);
      const Point2 centre = 0.5 * (box.lo + box.hi);
      EXPECT_GT(std::min((centre - box.lo).minCoeff(), (box.hi - centre).minCoeff()), 0.25 * res);
      if (set.Locate(centre) != Location::kOutside) ++violations;
    }
  return violations;
}

// Sampled: free points further than the stated error from every non-free
// cell and from the image border lie in the safe set.
void ExpectErosionBound(const SafeSet& set, const OccupancyGrid& g, double error, int samples) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> col(0, g.width - 1), row(0, g.height - 1);
  std::uniform_real_distribution<double> u(0, 1);
  const double res = g.meta.resolution;
  const int reach = static_cast<int>(std::ceil(error / res)) + 1;
  int tested = 0;
  for (int i = 0; i < samples * 20 && tested < samples; ++i) {
    const int c = col(rng), r = row(rng);
    if (g.at(c, r) != CellState::kFree) continue;
    const Point2 p = g.meta.origin + res * Point2(c + u(rng), r + u(rng));
    double nearest = std::numeric_limits<double>::infinity();
    for (int dr = -reach; dr <= reach; ++dr)
      for (int dc = -reach; dc <= reach; ++dc) {
        if (g.IsFree(c + dc, r + dr)) continue;
        const Box b = g.CellBox(c + dc, r + dr);
        nearest = std::min(nearest, (p - p.cwiseMax(b.lo).cwiseMin(b.hi)).norm());
      }
    if (nearest <= error * (1 + 1e-9)) continue;
    ++tested;
    ASSERT_EQ(set.Locate(p), Location::kInside)
        << "free point (" << p.x() << ", " << p.y() << ") lost, " << nearest << " from the nearest non-free cell";
  }
  EXPECT_GT(tested, samples / 4);
}

class SyntheticMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tools::WritePgm(dir / "room.pgm", ImageOf(kArt));
    tools::WriteMapYaml(dir / "room.yaml", "room.pgm", 0.05, -3.7, 12.25);
  }
  TempDir dir;
};

TEST_F(SyntheticMapTest, ComponentsHolesAndContainment) {
  const OccupancyGrid g = ReadOccupancyGrid(dir / "room.yaml");
  ASSERT_EQ(g.width, 24);
  ASSERT_EQ(g.height, 14);
  EXPECT_EQ(g.at(5, 13 - 5), CellState::kFree);  // the island (image row 5, column 5)
  EXPECT_EQ(g.at(15, 13 - 4), CellState::kUnknown);
  EXPECT_EQ(g.at(1, 13 - 1), CellState::kOccupied);
  OccupancyConversion info;
  const SafeSet set = SafeSetFromOccupancyGrid(g, {}, &info);
  // Main region (with the block around the island and the unknown block as
  // holes), the room reached only through a corner, the single corner cell,
  // the island.
  EXPECT_EQ(info.components, 4);
  EXPECT_EQ(info.holes, 2);
  EXPECT_EQ(static_cast<int>(set.polygons().size()), 4);
  EXPECT_LT(info.vertices, info.traced_vertices);
  EXPECT_EQ(info.free_cells + info.occupied_cells + info.unknown_cells, 24 * 14);
  EXPECT_DOUBLE_EQ(info.erosion_world, 0.0125);
  EXPECT_DOUBLE_EQ(info.tolerance_world, 0.05);
  EXPECT_NEAR(info.max_error_world, 0.05 * (std::sqrt(2.0) / 4 + 1), 1e-15);
  EXPECT_EQ(CountContainmentViolations(set, g), 0);
  ExpectErosionBound(set, g, info.max_error_world, 20000);
  // Area: below the free cells' area, above it minus the band along the walls.
  const double free_area = info.free_cells * 0.05 * 0.05;
  EXPECT_LT(set.Area(), free_area);
  EXPECT_GT(set.Area(), 0.5 * free_area);
}

TEST_F(SyntheticMapTest, ThePlantedViolationIsCaught) {
  const OccupancyGrid g = ReadOccupancyGrid(dir / "room.yaml");
  const SafeSet set = ReadOccupancyMap(dir / "room.yaml");
  // Push one vertex of the main region half a cell outwards, into the wall.
  std::vector<PolygonWithHoles> polygons = set.polygons();
  PolygonWithHoles* main = &polygons[0];
  for (auto& p : polygons)
    if (p.outer.vertices.size() > main->outer.vertices.size()) main = &p;
  Point2& v = main->outer.vertices[0];
  const Point2 centroid = 0.5 * (set.BoundingBox().lo + set.BoundingBox().hi);
  v += 0.025 * (v - centroid).normalized();
  const SafeSet moved = SafeSet::FromPolygons(polygons, "moved");
  EXPECT_GT(CountContainmentViolations(moved, g), 0);
}

TEST_F(SyntheticMapTest, PngNegateAndPgmAsciiGiveTheSameSet) {
  const std::string want = ReadOccupancyMap(dir / "room.yaml").ToWkt();
  tools::WritePng(dir / "room.png", ImageOf(kArt));
  tools::WriteMapYaml(dir / "png.yaml", "room.png", 0.05, -3.7, 12.25);
  EXPECT_EQ(ReadOccupancyMap(dir / "png.yaml").ToWkt(), want);
  tools::WritePgm(dir / "negated.pgm", ImageOf(kArt, true));
  tools::WriteMapYaml(dir / "negated.yaml", "negated.pgm", 0.05, -3.7, 12.25, true);
  EXPECT_EQ(ReadOccupancyMap(dir / "negated.yaml").ToWkt(), want);
  // P2 (ASCII) with comments.
  std::string ascii = "P2\n# a comment\n24 14\n255\n";
  for (uint8_t p : ImageOf(kArt).pixels) ascii += std::to_string(p) + (ascii.size() % 70 ? " " : "\n");
  WriteText(dir / "ascii.pgm", ascii);
  tools::WriteMapYaml(dir / "ascii.yaml", "ascii.pgm", 0.05, -3.7, 12.25);
  EXPECT_EQ(ReadOccupancyMap(dir / "ascii.yaml").ToWkt(), want);
  // SafeSet::ReadFile dispatches on the extension.
  EXPECT_EQ(SafeSet::ReadFile(dir / "room.yaml").ToWkt(), want);
}

TEST(ClassifyPixelTest, MapServerRule) {
  MapMetadata m;
  m.occupied_thresh = 0.65;
  m.free_thresh = 0.196;
  EXPECT_EQ(ClassifyPixel(254, m), CellState::kFree);
  EXPECT_EQ(ClassifyPixel(0, m), CellState::kOccupied);
  EXPECT_EQ(ClassifyPixel(205, m), CellState::kUnknown);  // p = 50/255 = 0.19608 > 0.196
  EXPECT_EQ(ClassifyPixel(206, m), CellState::kFree);     // p = 0.19216
  EXPECT_EQ(ClassifyPixel(89, m), CellState::kOccupied);  // p = 0.651
  EXPECT_EQ(ClassifyPixel(90, m), CellState::kUnknown);   // p = 0.647
  m.negate = true;
  EXPECT_EQ(ClassifyPixel(1, m), CellState::kFree);
  EXPECT_EQ(ClassifyPixel(255, m), CellState::kOccupied);
  m.mode = MapMode::kRaw;
  EXPECT_EQ(ClassifyPixel(255, m), CellState::kFree);  // v = 0
  EXPECT_EQ(ClassifyPixel(254, m), CellState::kOccupied);
}

TEST(OccupancyMapErrorsTest, OneLineNamingFileAndKey) {
  TempDir dir;
  tools::WritePgm(dir / "m.pgm", ImageOf(kArt));
  const std::string good =
      "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  auto expect = [&](const std::string& yaml, ExitCode code, const std::vector<std::string>& parts) {
    WriteText(dir / "bad.yaml", yaml);
    EXPECT_GEOMETRY_ERROR(ReadOccupancyMap(dir / "bad.yaml"), code, parts);
  };
  const std::string path = dir / "bad.yaml";
  expect("resolution: 0.05\n", ExitCode::kDataError, {path, "missing key 'image'"});
  expect("image: m.pgm\norigin: [0, 0, 0]\n", ExitCode::kDataError, {path, "missing key 'resolution'"});
  expect("image: m.pgm\nresolution: fine\n", ExitCode::kDataError, {path + ":2", "'resolution'", "number"});
  expect("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n", ExitCode::kDataError, {"'resolution'", "> 0"});
  std::string s = good;
  expect(s.replace(s.find("[0.0, 0.0, 0.0]"), 15, "[1.0, 2.0, 0.5]"), ExitCode::kDataError, {"yaw", "not supported"});
  s = good;
  expect(s.replace(s.find("[0.0, 0.0, 0.0]"), 15, "[1.0, 2.0]"), ExitCode::kDataError, {"'origin'", "[x, y, yaw]"});
  s = good;
  expect(s.replace(s.find("negate: 0"), 9, "negate: 2"), ExitCode::kDataError, {"'negate'", "0 or 1"});
  s = good;
  expect(s.replace(s.find("free_thresh: 0.196"), 18, "free_thresh: 1.5"), ExitCode::kDataError,
         {"'free_thresh'", "[0, 1]"});
  expect(good + "mode: fancy\n", ExitCode::kDataError, {"'mode'", "trinary, scale or raw"});
  expect("image: [unclosed\n", ExitCode::kDataError, {path, "not valid YAML"});
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "gone.pgm"), ExitCode::kNoInput, {"gone.pgm", "cannot open image"});
  WriteText(dir / "text.pgm", "hello world\n");
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "text.pgm"), ExitCode::kDataError, {"text.pgm", "unsupported image format"});
  WriteText(dir / "deep.pgm", "P5\n2 2\n65535\n01234567");
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "deep.pgm"), ExitCode::kDataError, {"deep.pgm", "maxval 65535"});
  WriteText(dir / "short.pgm", "P5\n4 4\n255\nabc");
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "short.pgm"), ExitCode::kDataError, {"short.pgm", "truncated"});
  WriteText(dir / "broken.png", std::string("\x89PNG\r\n\x1a\n", 8) + "garbage");
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "broken.png"), ExitCode::kDataError, {"broken.png", "not a readable PNG"});
  tools::WritePgm(dir / "walls.pgm", ImageOf({"###", "#?#", "###"}));
  s = good;
  expect(s.replace(s.find("m.pgm"), 5, "walls.pgm"), ExitCode::kDataError, {"no free cell"});
  EXPECT_GEOMETRY_ERROR(ReadOccupancyMap(dir / "missing.yaml"), ExitCode::kNoInput, {"missing.yaml"});
}

// CRC-32 of PNG chunks (ISO 3309), to plant a header that declares another size.
uint32_t Crc32(const std::string& bytes) {
  uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

// A valid small PNG whose IHDR is rewritten to declare width x height.
std::string PngDeclaring(const std::string& valid_png, uint32_t width, uint32_t height) {
  std::string png = valid_png;
  auto put32 = [&](std::size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) png[at + i] = static_cast<char>((v >> (24 - 8 * i)) & 0xff);
  };
  put32(16, width);  // signature 8, length 4, "IHDR" 4
  put32(20, height);
  put32(29, Crc32(png.substr(12, 17)));  // over "IHDR" and its 13 bytes
  return png;
}

// Before: a folder or /dev/zero was 65 "unsupported image format"; a PGM
// declaring 100000 x 100000 pixels ended in bad_alloc (exit 70); a 200-byte
// PNG declaring 46000 x 46000 allocated 2 GB and took 5 s before "not a
// readable PNG". Now: 66 for what is not a regular file, and every declared
// size checked against the file and kMaxMapPixels before any pixel buffer.
TEST(OccupancyMapTest, ImagesThatAreNotFilesOrDeclareTooMuch) {
  TempDir dir;
  const std::string yaml = dir / "m.yaml";
  auto map_of = [&](const std::string& image) { tools::WriteMapYaml(yaml, image, 0.05, 0.0, 0.0); };
  fs::create_directories(dir / "folder.pgm");
  map_of("folder.pgm");
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kNoInput, {yaml, "folder.pgm", "is a directory"});
  map_of("/dev/zero");
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kNoInput,
                        {yaml, "/dev/zero", "not a regular file (character device)"});
  ASSERT_EQ(::mkfifo((dir / "fifo.pgm").c_str(), 0600), 0);
  map_of("fifo.pgm");
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kNoInput,
                        {std::string("fifo.pgm"), "not a regular file (FIFO)"});
  WriteText(dir / "huge.pgm", "P5\n100000 100000\n255\n" + std::string(64, '\0'));
  map_of("huge.pgm");
  EXPECT_GEOMETRY_ERROR(
      ReadOccupancyGrid(yaml), ExitCode::kDataError,
      {std::string("huge.pgm"), "100000 x 100000 = 10000000000 pixels, more than the limit of 268435456"});
  // Under the limit, but 1000 x 1000 pixels in 64 bytes (P5) or 3 bytes (P2).
  WriteText(dir / "short.pgm", "P5\n1000 1000\n255\n" + std::string(64, '\0'));
  map_of("short.pgm");
  EXPECT_GEOMETRY_ERROR(
      ReadOccupancyGrid(yaml), ExitCode::kDataError,
      {std::string("short.pgm"), "PGM data truncated (64 bytes after the header cannot hold 1000 x 1000 pixels)"});
  WriteText(dir / "short2.pgm", "P2\n1000 1000\n255\n0 0");
  map_of("short2.pgm");
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kDataError,
                        {std::string("short2.pgm"), "cannot hold 1000 x 1000"});
  tools::GreyImage one;
  one.width = one.height = 1;
  one.pixels = {255};
  tools::WritePng(dir / "one.png", one);
  const std::string png = ReadFileToString(dir / "one.png");
  ASSERT_LT(png.size(), 200u);
  WriteText(dir / "big.png", PngDeclaring(png, 46000, 46000));
  map_of("big.png");
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_GEOMETRY_ERROR(
      ReadOccupancyGrid(yaml), ExitCode::kDataError,
      {std::string("big.png"), "46000 x 46000 = 2116000000 pixels, more than the limit of 268435456"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  // Under the limit, but more than the file's bytes can inflate to (1032:1).
  WriteText(dir / "tall.png", PngDeclaring(png, 10000, 10000));
  map_of("tall.png");
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kDataError,
                        {std::string("tall.png"), "declares 10000 x 10000 pixels (100000000 bytes), more than " +
                                                      std::to_string(png.size()) + " bytes of PNG can hold"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), 1.0);
  WriteText(dir / "wide.png", PngDeclaring(png, 100000, 100000));
  map_of("wide.png");
  EXPECT_GEOMETRY_ERROR(ReadOccupancyGrid(yaml), ExitCode::kDataError,
                        {std::string("wide.png"), "more than the limit of 268435456"});
  // The same 1 x 1 image, unpatched, is read.
  map_of("one.png");
  const OccupancyGrid g = ReadOccupancyGrid(yaml);
  EXPECT_EQ(g.width, 1);
  EXPECT_EQ(g.at(0, 0), CellState::kFree);
}

// A building floor: two 300 m corridors, cross corridors, rooms, a pillared
// hall, diagonal passages, furniture, rough walls, speckle (about 6,100 x 880
// cells at 5 cm).
TEST(RealisticMapTest, BuildingFloorIsContainedAndSimplified) {
  TempDir dir;
  tools::BuildingMapOptions o;
  tools::WritePgm(dir / "floor.pgm", tools::MakeBuildingMap(o));
  tools::WriteMapYaml(dir / "floor.yaml", "floor.pgm", o.resolution, 0.0, 0.0);
  const OccupancyGrid g = ReadOccupancyGrid(dir / "floor.yaml");
  EXPECT_GT(g.width, 6000);
  OccupancyConversion info;
  const SafeSet set = SafeSetFromOccupancyGrid(g, {}, &info);
  EXPECT_GT(info.free_cells, 2'000'000);
  EXPECT_GT(info.holes, 100);  // pillars, furniture, speckle
  // Rough walls trace into many corners; the simplification keeps a fraction.
  EXPECT_LT(info.vertices, info.traced_vertices / 2) << info.traced_vertices;
  EXPECT_EQ(CountContainmentViolations(set, g), 0);
  ExpectErosionBound(set, g, info.max_error_world, 200000);
}

}  // namespace
}  // namespace diffeocert::geometry
