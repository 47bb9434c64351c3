// ROS map_server maps: reading (yaml-cpp, libpng, a PGM reader) and the
// conversion of free space into a safe set (contour tracing, erosion,
// simplification). The geometry is exact integer arithmetic in quarter cells;
// only the final world coordinates are doubles, a quarter cell inside F.

#include <diffeocert/geometry/occupancy_map.h>

#include <png.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::geometry {

CellState ClassifyPixel(int average, const MapMetadata& meta) {
  const int v = meta.negate ? 255 - average : average;
  if (meta.mode == MapMode::kRaw) return v == 0 ? CellState::kFree : CellState::kOccupied;
  const double p = (255 - v) / 255.0;
  if (p > meta.occupied_thresh) return CellState::kOccupied;
  if (p < meta.free_thresh) return CellState::kFree;
  return CellState::kUnknown;
}

Box OccupancyGrid::CellBox(int column, int row) const {
  const double r = meta.resolution;
  return Box{Point2(meta.origin.x() + r * column, meta.origin.y() + r * row),
             Point2(meta.origin.x() + r * (column + 1), meta.origin.y() + r * (row + 1))};
}

namespace {

// ---------------------------------------------------------------- reading

// An image as channel averages (0..255), row 0 at the top as stored.
struct GreyImage {
  int width = 0, height = 0;
  std::vector<uint8_t> average;
};

std::string Folder(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

void CheckPixelCount(int64_t width, int64_t height, const std::string& where) {
  if (width * height > kMaxMapPixels)
    ThrowDataError(where + ": image of " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                   std::to_string(width * height) + " pixels, more than the limit of " + std::to_string(kMaxMapPixels));
}

// PGM (netpbm P2 ASCII or P5 binary) with maxval 255: small enough that a
// reader is less code than a dependency (libnetpbm adds no checking we need).
GreyImage ReadPgm(const std::string& bytes, const std::string& where) {
  std::size_t pos = 2;
  auto skip_space = [&] {
    while (pos < bytes.size()) {
      if (bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(bytes[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
  };
  auto number = [&](const char* what) {
    skip_space();
    if (pos >= bytes.size() || !std::isdigit(static_cast<unsigned char>(bytes[pos])))
      ThrowDataError(where + ": PGM header: expected the " + std::string(what));
    long long v = 0;
    while (pos < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[pos]))) {
      v = v * 10 + (bytes[pos++] - '0');
      if (v > (1 << 20)) ThrowDataError(where + ": PGM header: " + what + " too large");
    }
    return static_cast<int>(v);
  };
  const bool binary = bytes[1] == '5';
  GreyImage img;
  img.width = number("width");
  img.height = number("height");
  const int maxval = number("maxval");
  if (img.width < 1 || img.height < 1)
    ThrowDataError(where + ": PGM image is empty (" + std::to_string(img.width) + " x " + std::to_string(img.height) +
                   ")");
  if (maxval != 255)
    ThrowDataError(where + ": PGM maxval " + std::to_string(maxval) + " is not supported (255 expected)");
  const std::size_t count = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  CheckPixelCount(img.width, img.height, where);
  // The declared size against the data, before the buffer: P5 takes one byte
  // a pixel, P2 at least two (a digit and a separator; the last one may end the file).
  const std::size_t data_bytes = bytes.size() - std::min(bytes.size(), pos + (binary ? 1 : 0));
  if (binary ? data_bytes < count : (data_bytes + 1) / 2 < count)
    ThrowDataError(where + ": PGM data truncated (" + std::to_string(data_bytes) +
                   " bytes after the header cannot hold " + std::to_string(img.width) + " x " +
                   std::to_string(img.height) + " pixels)");
  img.average.resize(count);
  if (binary) {
    ++pos;  // exactly one whitespace character after maxval
    std::memcpy(img.average.data(), bytes.data() + pos, count);
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      skip_space();
      if (pos >= bytes.size())
        ThrowDataError(where + ": PGM data truncated (" + std::to_string(i) + " of " + std::to_string(count) +
                       " pixels)");
      int v = 0;
      if (!std::isdigit(static_cast<unsigned char>(bytes[pos])))
        ThrowDataError(where + ": PGM pixel " + std::to_string(i) + " is not a number");
      while (pos < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[pos]))) {
        v = v * 10 + (bytes[pos++] - '0');
        if (v > 255) ThrowDataError(where + ": PGM pixel " + std::to_string(i) + " exceeds maxval 255");
      }
      img.average[i] = static_cast<uint8_t>(v);
    }
  }
  return img;
}

struct PngError {
  std::string message;
};

void PngFail(png_structp png, png_const_charp message) {
  static_cast<PngError*>(png_get_error_ptr(png))->message = message;
  png_longjmp(png, 1);
}
void PngWarn(png_structp, png_const_charp) {}

// libpng's full API: palette expanded, 16 bits stripped to 8, low bit depths
// expanded; the colour channels are averaged as map_server does (alpha kept
// out). No gamma or colour-space conversion: pixel values as stored.
GreyImage ReadPng(const std::string& path, uint64_t file_bytes, const std::string& where) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) ThrowNoInput(where + ": cannot open image (" + std::strerror(errno) + ")");
  std::unique_ptr<FILE, int (*)(FILE*)> closer(file, &std::fclose);
  PngError error;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, PngFail, PngWarn);
  if (!png) ThrowInternal(where + ": libpng could not start");
  png_infop info = png_create_info_struct(png);
  GreyImage img;
  std::vector<png_byte> row;
  volatile bool failed = false;  // set after longjmp
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    ThrowInternal(where + ": libpng could not start");
  }
  volatile bool refused = false;  // our own size checks, worded without "not a readable PNG"
  if (const int jumped = setjmp(png_jmpbuf(png))) {
    failed = true;
    refused = jumped == 2;
  } else {
    png_init_io(png, file);
    png_read_info(png, info);
    const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
    if (static_cast<uint64_t>(width) * height > static_cast<uint64_t>(kMaxMapPixels)) {
      error.message = "image of " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                      std::to_string(static_cast<uint64_t>(width) * height) + " pixels, more than the limit of " +
                      std::to_string(kMaxMapPixels);
      png_longjmp(png, 2);
    }
    // Deflate expands at most 1032:1: a header declaring more rows than the
    // file can hold is refused before the buffer (46000 x 46000 in 200 bytes).
    const uint64_t decoded = static_cast<uint64_t>(png_get_rowbytes(png, info)) * height;
    if (decoded > 1032 * file_bytes + 1032) {
      error.message = "declares " + std::to_string(width) + " x " + std::to_string(height) + " pixels (" +
                      std::to_string(decoded) + " bytes), more than " + std::to_string(file_bytes) +
                      " bytes of PNG can hold";
      png_longjmp(png, 2);
    }
    png_set_palette_to_rgb(png);
    png_set_expand_gray_1_2_4_to_8(png);
    png_set_strip_16(png);
    png_read_update_info(png, info);
    const int channels = png_get_channels(png, info);
    const png_byte color = png_get_color_type(png, info);
    const bool alpha = (color & PNG_COLOR_MASK_ALPHA) != 0;
    const int colour_channels = alpha ? channels - 1 : channels;
    img.width = static_cast<int>(width);
    img.height = static_cast<int>(height);
    img.average.resize(static_cast<std::size_t>(width) * height);
    row.resize(png_get_rowbytes(png, info));
    for (png_uint_32 y = 0; y < height; ++y) {
      png_read_row(png, row.data(), nullptr);
      for (png_uint_32 x = 0; x < width; ++x) {
        int sum = 0;
        for (int c = 0; c < colour_channels; ++c) sum += row[x * channels + c];
        img.average[static_cast<std::size_t>(y) * width + x] = static_cast<uint8_t>(sum / colour_channels);
      }
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (refused) ThrowDataError(where + ": " + error.message);
  if (failed) ThrowDataError(where + ": not a readable PNG image (" + error.message + ")");
  return img;
}

// One YAML key, with the file and line in errors.
class YamlFields {
 public:
  YamlFields(const YAML::Node& root, const std::string& source) : root_(root), source_(source) {}

  YAML::Node Required(const char* key) const {
    const YAML::Node n = root_[key];
    if (!n.IsDefined() || n.IsNull()) ThrowDataError(source_ + ": missing key '" + key + "' (ROS map_server format)");
    return n;
  }
  template <typename T>
  T As(const YAML::Node& n, const char* key, const char* expected) const {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      ThrowDataError(source_ + ":" + std::to_string(n.Mark().line + 1) + ": key '" + key + "': expected " + expected);
    }
  }
  double Number(const char* key) const {
    const YAML::Node n = Required(key);
    const double v = As<double>(n, key, "a number");
    if (!std::isfinite(v)) ThrowDataError(Where(n, key) + "is not finite");
    return v;
  }
  std::string Where(const YAML::Node& n, const char* key) const {
    return source_ + ":" + std::to_string(n.Mark().line + 1) + ": key '" + key + "' ";
  }

 private:
  const YAML::Node& root_;
  const std::string& source_;
};

MapMetadata ParseMapYaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    ThrowDataError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML (" + e.msg + ")");
  }
  if (!root.IsMap())
    ThrowDataError(source + ": expected a YAML mapping with the map_server keys (image, resolution, ...)");
  const YamlFields f(root, source);
  MapMetadata m;
  m.image = f.As<std::string>(f.Required("image"), "image", "a file name");
  if (m.image.empty()) ThrowDataError(source + ": key 'image' is empty");
  m.resolution = f.Number("resolution");
  if (!(m.resolution > 0)) ThrowDataError(f.Where(root["resolution"], "resolution") + "must be > 0");
  const YAML::Node origin = f.Required("origin");
  if (!origin.IsSequence() || origin.size() != 3) ThrowDataError(f.Where(origin, "origin") + "must be [x, y, yaw]");
  double o[3];
  for (int i = 0; i < 3; ++i) {
    o[i] = f.As<double>(origin[i], "origin", "[x, y, yaw] numbers");
    if (!std::isfinite(o[i])) ThrowDataError(f.Where(origin, "origin") + "has a non-finite entry");
  }
  if (o[2] != 0)
    ThrowDataError(f.Where(origin, "origin") + "has yaw " + std::to_string(o[2]) +
                   ": rotated maps are not supported (yaw must be 0)");
  m.origin = Point2(o[0], o[1]);
  m.occupied_thresh = f.Number("occupied_thresh");
  m.free_thresh = f.Number("free_thresh");
  for (const char* key : {"occupied_thresh", "free_thresh"}) {
    const double v = std::string(key) == "free_thresh" ? m.free_thresh : m.occupied_thresh;
    if (!(v >= 0 && v <= 1)) ThrowDataError(f.Where(root[key], key) + "must be in [0, 1]");
  }
  const YAML::Node negate = f.Required("negate");
  const std::string nv = f.As<std::string>(negate, "negate", "0 or 1");
  if (nv == "0" || nv == "false")
    m.negate = false;
  else if (nv == "1" || nv == "true")
    m.negate = true;
  else
    ThrowDataError(f.Where(negate, "negate") + "must be 0 or 1 (got '" + nv + "')");
  const YAML::Node mode = root["mode"];
  if (mode.IsDefined() && !mode.IsNull()) {
    const std::string mv = f.As<std::string>(mode, "mode", "trinary, scale or raw");
    if (mv == "trinary")
      m.mode = MapMode::kTrinary;
    else if (mv == "scale")
      m.mode = MapMode::kScale;
    else if (mv == "raw")
      m.mode = MapMode::kRaw;
    else
      ThrowDataError(f.Where(mode, "mode") + "must be trinary, scale or raw (got '" + mv + "')");
  }
  return m;
}

// ---------------------------------------------------------------- geometry

// Integer points in quarter cells: the cell corner (c, r) is (4c, 4r).
struct IPoint {
  int64_t x = 0, y = 0;
  bool operator==(const IPoint& o) const { return x == o.x && y == o.y; }
};

int64_t Cross(const IPoint& o, const IPoint& a, const IPoint& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}
int Sign(int64_t v) { return (v > 0) - (v < 0); }

bool OnSegment(const IPoint& a, const IPoint& b, const IPoint& p) {  // p collinear with a, b
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

// Closed segments [a, b] and [c, d] share a point (exact).
bool SegmentsMeet(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  const int o1 = Sign(Cross(a, b, c)), o2 = Sign(Cross(a, b, d));
  const int o3 = Sign(Cross(c, d, a)), o4 = Sign(Cross(c, d, b));
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && OnSegment(a, b, c)) || (o2 == 0 && OnSegment(a, b, d)) || (o3 == 0 && OnSegment(c, d, a)) ||
         (o4 == 0 && OnSegment(c, d, b));
}

// Directions: 0 +x, 1 +y, 2 -x, 3 -y. A traced edge has its free cell on the left.
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};

// The cell with centre v + (f +- l) / 2, for unit axis vectors f and l.
inline void CellAt(int64_t vx, int64_t vy, int sx, int sy, int64_t* cx, int64_t* cy) {
  *cx = vx + (sx - 1) / 2;  // s = 1 -> 0, s = -1 -> -1
  *cy = vy + (sy - 1) / 2;
}

struct TracedRing {
  std::vector<IPoint> vertices;  // eroded, quarter cells, free on the left
  int64_t label_cell = 0;        // a free cell on its left (component lookup)
};

// Traces every boundary ring of the free cells (free on the left: outer rings
// counter-clockwise, holes clockwise), keeping only the corners, each moved a
// quarter cell into the free side: v + (n_in + n_out) with n the left normals.
std::vector<TracedRing> TraceRings(const OccupancyGrid& g) {
  const int64_t W = g.width;
  std::vector<uint8_t> visited(g.cells.size(), 0);  // bit d: the edge along side d of the cell
  std::vector<TracedRing> rings;
  auto free_cell = [&](int64_t c, int64_t r) {
    return c >= 0 && r >= 0 && c < g.width && r < g.height && g.cells[r * W + c] == CellState::kFree;
  };
  // The edge leaving vertex v in direction d has the free cell ahead-left.
  for (int64_t r = 0; r < g.height; ++r) {
    for (int64_t c = 0; c < g.width; ++c) {
      if (g.cells[r * W + c] != CellState::kFree) continue;
      for (int side = 0; side < 4; ++side) {
        // Side `side` of the cell is the edge in direction `side`: bottom (+x),
        // right (+y), top (-x), left (-y); its neighbour across must be non-free.
        const int ncx = static_cast<int>(c) + kDy[side], ncy = static_cast<int>(r) - kDx[side];
        if (free_cell(ncx, ncy) || (visited[r * W + c] & (1 << side))) continue;
        // Start vertex of that edge.
        static constexpr int kStartX[4] = {0, 1, 1, 0}, kStartY[4] = {0, 0, 1, 1};
        TracedRing ring;
        ring.label_cell = r * W + c;
        const int64_t sx = c + kStartX[side], sy = r + kStartY[side];
        int64_t vx = sx, vy = sy;
        int d = side;
        const int d0 = side;
        do {
          // Mark the edge (its free cell is ahead-left of v).
          int64_t fx, fy;
          const int lx = -kDy[d], ly = kDx[d];
          CellAt(vx, vy, kDx[d] + lx, kDy[d] + ly, &fx, &fy);
          visited[fy * W + fx] |= static_cast<uint8_t>(1 << d);
          vx += kDx[d];
          vy += kDy[d];
          // Next direction at the new vertex: left if the ahead-left cell is not
          // free (this also decides corners where free cells touch diagonally:
          // they stay apart), else straight if ahead-right is not free, else right.
          int64_t alx, aly, arx, ary;
          CellAt(vx, vy, kDx[d] + lx, kDy[d] + ly, &alx, &aly);
          CellAt(vx, vy, kDx[d] - lx, kDy[d] - ly, &arx, &ary);
          int next;
          if (!free_cell(alx, aly))
            next = (d + 1) % 4;
          else if (!free_cell(arx, ary))
            next = d;
          else
            next = (d + 3) % 4;
          if (next != d) {
            // A corner: eroded position 4 v + n_in + n_out (left normals).
            const int64_t ex = 4 * vx + (-kDy[d]) + (-kDy[next]);
            const int64_t ey = 4 * vy + kDx[d] + kDx[next];
            ring.vertices.push_back({ex, ey});
          }
          d = next;
        } while (!(vx == sx && vy == sy && d == d0));
        rings.push_back(std::move(ring));
      }
    }
  }
  return rings;
}

// 4-connected components of the free cells.
std::vector<int32_t> LabelComponents(const OccupancyGrid& g, int* count) {
  const int64_t W = g.width, H = g.height;
  std::vector<int32_t> label(g.cells.size(), -1);
  std::vector<int64_t> stack;
  int next = 0;
  for (int64_t i = 0; i < W * H; ++i) {
    if (g.cells[i] != CellState::kFree || label[i] >= 0) continue;
    label[i] = next;
    stack.push_back(i);
    while (!stack.empty()) {
      const int64_t k = stack.back();
      stack.pop_back();
      const int64_t c = k % W, r = k / W;
      const int64_t nb[4] = {c > 0 ? k - 1 : -1, c + 1 < W ? k + 1 : -1, r > 0 ? k - W : -1, r + 1 < H ? k + W : -1};
      for (int64_t n : nb)
        if (n >= 0 && label[n] < 0 && g.cells[n] == CellState::kFree) {
          label[n] = next;
          stack.push_back(n);
        }
    }
    ++next;
  }
  *count = next;
  return label;
}

// Current boundary segments (all rings), bucketed on a coarse grid, with
// deletion, for the simplification's "meets no other ring" test.
class SegmentIndex {
 public:
  SegmentIndex(int64_t width_units, int64_t height_units) {
    nx_ = std::max<int64_t>(1, (width_units + kBucket - 1) / kBucket + 1);
    ny_ = std::max<int64_t>(1, (height_units + kBucket - 1) / kBucket + 1);
    buckets_.resize(static_cast<std::size_t>(nx_ * ny_));
  }
  uint32_t Add(const IPoint& a, const IPoint& b) {
    const uint32_t id = static_cast<uint32_t>(segments_.size());
    segments_.push_back({a, b, true});
    ForBuckets(a, b, [&](std::vector<uint32_t>& bucket) { bucket.push_back(id); });
    return id;
  }
  void Remove(uint32_t id) { segments_[id].alive = false; }
  // f(id, a, b) for every live segment whose bucket range meets [a, b]'s box;
  // stops when f returns false.
  template <typename F>
  bool ForNear(const IPoint& a, const IPoint& b, const F& f) const {
    const int64_t bx0 = Bx(std::min(a.x, b.x)), bx1 = Bx(std::max(a.x, b.x));
    const int64_t by0 = By(std::min(a.y, b.y)), by1 = By(std::max(a.y, b.y));
    for (int64_t y = by0; y <= by1; ++y)
      for (int64_t x = bx0; x <= bx1; ++x)
        for (uint32_t id : buckets_[static_cast<std::size_t>(y * nx_ + x)]) {
          const Segment& s = segments_[id];
          if (s.alive && !f(id, s.a, s.b)) return false;
        }
    return true;
  }

 private:
  static constexpr int64_t kBucket = 32;  // 8 cells
  struct Segment {
    IPoint a, b;
    bool alive;
  };
  int64_t Bx(int64_t x) const { return std::clamp<int64_t>(x / kBucket, 0, nx_ - 1); }
  int64_t By(int64_t y) const { return std::clamp<int64_t>(y / kBucket, 0, ny_ - 1); }
  template <typename F>
  void ForBuckets(const IPoint& a, const IPoint& b, const F& f) {
    // The segment's box: exact, and chords are short (a few cells wide).
    const int64_t bx0 = Bx(std::min(a.x, b.x)), bx1 = Bx(std::max(a.x, b.x));
    const int64_t by0 = By(std::min(a.y, b.y)), by1 = By(std::max(a.y, b.y));
    for (int64_t y = by0; y <= by1; ++y)
      for (int64_t x = bx0; x <= bx1; ++x) f(buckets_[static_cast<std::size_t>(y * nx_ + x)]);
  }
  int64_t nx_, ny_;
  std::vector<std::vector<uint32_t>> buckets_;
  std::vector<Segment> segments_;
};

// Chords replace runs of at most this many edges (bounds the quadratic check).
constexpr int kMaxChain = 256;

// Simplifies every ring in place (see the header for the guarantee).
//   chord a -> b replaces the chain v[i..j] when every chain vertex lies on
//   its right or on it (so the chord only cuts into the free side), within
//   the tolerance of the segment, and the chord meets no current segment of
//   any ring other than the chain's (and its neighbours only at a and b).
// The removed region lies between the chord and the chain, within the
// tolerance (< 1.5 cells) of the chord: too thin to hold a hole, whose eroded
// ring encloses a square of 1.5 cells, so it lies in the eroded free set.
void SimplifyRings(std::vector<TracedRing>& rings, int64_t width_units, int64_t height_units, int64_t tol64) {
  SegmentIndex index(width_units, height_units);
  std::vector<uint32_t> first_id(rings.size());
  for (std::size_t k = 0; k < rings.size(); ++k) {
    const auto& v = rings[k].vertices;
    first_id[k] = static_cast<uint32_t>(-1);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const uint32_t id = index.Add(v[i], v[(i + 1) % v.size()]);
      if (i == 0) first_id[k] = id;
    }
  }
  // Distances in 1/64 cell = 1/16 quarter unit: compare 256 |.|^2 with tol64^2.
  const __int128 tol2 = static_cast<__int128>(tol64) * tol64;
  auto within = [&](const IPoint& a, const IPoint& b, const IPoint& p) {
    const int64_t dx = b.x - a.x, dy = b.y - a.y, wx = p.x - a.x, wy = p.y - a.y;
    const __int128 t = static_cast<__int128>(wx) * dx + static_cast<__int128>(wy) * dy;
    const __int128 len2 = static_cast<__int128>(dx) * dx + static_cast<__int128>(dy) * dy;
    if (t <= 0) return 256 * (static_cast<__int128>(wx) * wx + static_cast<__int128>(wy) * wy) <= tol2;
    if (t >= len2) {
      const int64_t ux = p.x - b.x, uy = p.y - b.y;
      return 256 * (static_cast<__int128>(ux) * ux + static_cast<__int128>(uy) * uy) <= tol2;
    }
    const __int128 cr = static_cast<__int128>(dx) * wy - static_cast<__int128>(dy) * wx;
    return 256 * cr * cr <= tol2 * len2;
  };

  for (std::size_t k = 0; k < rings.size(); ++k) {
    const std::vector<IPoint> v = rings[k].vertices;
    const int n = static_cast<int>(v.size());
    const uint32_t base = first_id[k];
    std::vector<IPoint> out{v[0]};
    uint32_t prev_id = base + static_cast<uint32_t>(n - 1);  // the segment ending at the anchor
    uint32_t first_out = base;                               // the segment leaving v[0]
    int i = 0;
    while (i < n) {
      const IPoint& a = v[i];
      // Vertex conditions, extending j until the first failure.
      int last_ok = i + 1;
      for (int j = i + 2; j <= std::min(n, i + kMaxChain); ++j) {
        // Keep at least three vertices: out holds the anchors so far, and
        // v[j..n-1] are still to come.
        if (static_cast<int>(out.size()) + (n - j) < 3) break;
        const IPoint& b = v[j % n];
        if (a == b) break;
        bool ok = true;
        for (int m = i + 1; m < j && ok; ++m) ok = Cross(a, b, v[m]) <= 0 && within(a, b, v[m]);
        if (!ok) break;
        last_ok = j;
      }
      int j = i + 1;
      for (int cand = last_ok; cand > i + 1; --cand) {
        const IPoint& b = v[cand % n];
        const uint32_t chain_lo = base + static_cast<uint32_t>(i), chain_hi = base + static_cast<uint32_t>(cand);
        const uint32_t next_id = cand == n ? first_out : base + static_cast<uint32_t>(cand);
        const bool clear = index.ForNear(a, b, [&](uint32_t id, const IPoint& c, const IPoint& d) {
          if (id >= chain_lo && id < chain_hi) return true;  // the chain itself
          if (id == prev_id && id == next_id) return false;  // would leave two vertices
          if (id == prev_id) {                               // ends at a: only a in common
            return !(Cross(a, b, c) == 0 && (c.x - a.x) * (b.x - a.x) + (c.y - a.y) * (b.y - a.y) > 0);
          }
          if (id == next_id) {  // starts at b
            return !(Cross(a, b, d) == 0 && (d.x - b.x) * (a.x - b.x) + (d.y - b.y) * (a.y - b.y) > 0);
          }
          return !SegmentsMeet(a, b, c, d);
        });
        if (clear) {
          j = cand;
          break;
        }
      }
      uint32_t id = base + static_cast<uint32_t>(i);
      if (j > i + 1) {
        for (int m = i; m < j; ++m) index.Remove(base + static_cast<uint32_t>(m));
        id = index.Add(a, v[j % n]);
      }
      if (i == 0) first_out = id;
      prev_id = id;
      if (j < n) out.push_back(v[j]);
      i = j;
    }
    rings[k].vertices = std::move(out);
  }
}

int64_t TwiceSignedArea(const std::vector<IPoint>& v) {
  int64_t twice = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const IPoint& a = v[i];
    const IPoint& b = v[(i + 1) % v.size()];
    twice += a.x * b.y - a.y * b.x;
  }
  return twice;
}

}  // namespace

OccupancyGrid ReadOccupancyGrid(const std::string& yaml_path) {
  OccupancyGrid g;
  g.source = yaml_path;
  g.meta = ParseMapYaml(ReadFileToString(yaml_path), yaml_path);
  const std::string image_path = g.meta.image[0] == '/' ? g.meta.image : Folder(yaml_path) + g.meta.image;
  const std::string where = yaml_path + ": image " + image_path;
  // A regular file only (src/file_io.h, as for models): a FIFO would block,
  // /dev/zero never end, a folder is no image.
  std::optional<InputFile> image;
  try {
    image.emplace(image_path);
  } catch (const Error& e) {
    const std::string what = e.what();
    const std::string reason = what.rfind(image_path + ": ", 0) == 0 ? what.substr(image_path.size() + 2) : what;
    throw Error(e.code(), where + ": cannot open image (" + reason + ")");
  }
  const std::string magic = image->Read(0, std::min<uint64_t>(8, image->size()));
  GreyImage img;
  if (magic == "\x89PNG\r\n\x1a\n") {
    img = ReadPng(image_path, image->size(), where);
  } else if (magic.size() >= 2 && magic[0] == 'P' && (magic[1] == '5' || magic[1] == '2')) {
    img = ReadPgm(image->Read(0, image->size()), where);
  } else {
    ThrowDataError(where + ": unsupported image format (PGM P2/P5 or PNG expected)");
  }
  g.width = img.width;
  g.height = img.height;
  g.cells.resize(img.average.size());
  // Image row 0 is the top of the map; grid row 0 is the bottom.
  for (int r = 0; r < g.height; ++r) {
    const std::size_t src = static_cast<std::size_t>(g.height - 1 - r) * static_cast<std::size_t>(g.width);
    const std::size_t dst = static_cast<std::size_t>(r) * static_cast<std::size_t>(g.width);
    for (int c = 0; c < g.width; ++c) g.cells[dst + c] = ClassifyPixel(img.average[src + c], g.meta);
  }
  return g;
}

SafeSet SafeSetFromOccupancyGrid(const OccupancyGrid& g, const OccupancyOptions& options,
                                 OccupancyConversion* conversion) {
  DC_THROW_UNLESS(g.width > 0 && g.height > 0);
  DC_THROW_UNLESS(g.cells.size() == static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height));
  DC_THROW_UNLESS(options.tolerance_cells > 0 && options.tolerance_cells <= 1.25);
  DC_THROW_UNLESS(g.meta.resolution > 0 && std::isfinite(g.meta.resolution) && g.meta.origin.allFinite());
  OccupancyConversion info;
  for (CellState s : g.cells) {
    info.free_cells += s == CellState::kFree;
    info.occupied_cells += s == CellState::kOccupied;
    info.unknown_cells += s == CellState::kUnknown;
  }
  if (info.free_cells == 0) ThrowDataError(g.source + ": the map has no free cell (nothing to certify)");
  const int64_t tol64 = static_cast<int64_t>(std::floor(options.tolerance_cells * 64));
  DC_THROW_UNLESS(tol64 >= 1);

  std::vector<TracedRing> rings = TraceRings(g);
  for (const auto& r : rings) info.traced_vertices += static_cast<int64_t>(r.vertices.size());
  SimplifyRings(rings, 4 * static_cast<int64_t>(g.width), 4 * static_cast<int64_t>(g.height), tol64);

  int components = 0;
  const std::vector<int32_t> label = LabelComponents(g, &components);
  std::vector<PolygonWithHoles> polygons(static_cast<std::size_t>(components));
  std::vector<int> has_outer(static_cast<std::size_t>(components), 0);
  const double res = g.meta.resolution;
  auto to_world = [&](const std::vector<IPoint>& v) {
    Ring ring;
    ring.vertices.reserve(v.size());
    for (const IPoint& p : v)
      ring.vertices.emplace_back(g.meta.origin.x() + res * (0.25 * static_cast<double>(p.x)),
                                 g.meta.origin.y() + res * (0.25 * static_cast<double>(p.y)));
    return ring;
  };
  for (const auto& r : rings) {
    const int32_t comp = label[static_cast<std::size_t>(r.label_cell)];
    DC_THROW_UNLESS(comp >= 0);
    info.vertices += static_cast<int64_t>(r.vertices.size());
    if (TwiceSignedArea(r.vertices) > 0) {
      // Free 4-connected components have exactly one outer boundary.
      if (has_outer[comp]++) ThrowInternal(g.source + ": component with two outer rings");
      polygons[comp].outer = to_world(r.vertices);
    } else {
      polygons[comp].holes.push_back(to_world(r.vertices));
      ++info.holes;
    }
  }
  info.components = components;
  info.erosion_world = res / 4;
  info.tolerance_world = res * static_cast<double>(tol64) / 64.0;
  info.max_error_world = res * (std::sqrt(2.0) / 4 + static_cast<double>(tol64) / 64.0);
  if (conversion) *conversion = info;
  return SafeSet::FromPolygons(std::move(polygons), g.source);
}

SafeSet ReadOccupancyMap(const std::string& yaml_path, const OccupancyOptions& options,
                         OccupancyConversion* conversion) {
  return SafeSetFromOccupancyGrid(ReadOccupancyGrid(yaml_path), options, conversion);
}

}  // namespace diffeocert::geometry
