#include "tools/scale_inputs.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <random>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::tools {

namespace {

double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

std::vector<geometry::PolygonWithHoles> NoisyCorridor(int vertices, double amplitude, uint64_t seed) {
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const std::vector<geometry::Point2>& corners = corridor.polygons()[0].outer.vertices;  // counter-clockwise
  const int n = static_cast<int>(corners.size());
  DC_THROW_UNLESS(vertices >= n && amplitude >= 0);
  const double perimeter = corridor.Perimeter();
  std::mt19937_64 rng(seed);
  geometry::Ring ring;
  ring.vertices.reserve(static_cast<std::size_t>(vertices));
  int placed = 0;
  double walked = 0;
  for (int k = 0; k < n; ++k) {
    const geometry::Point2 a = corners[k], b = corners[(k + 1) % n];
    const double len = (b - a).norm();
    walked += len;
    // Vertices up to this corner's end, in proportion to the arc length.
    const int until = k + 1 == n ? vertices : static_cast<int>(std::llround(vertices * walked / perimeter));
    const int here = std::max(1, until - placed);
    const geometry::Point2 dir = (b - a) / len;
    const geometry::Point2 inward(-dir.y(), dir.x());  // left of a counter-clockwise ring
    for (int i = 0; i < here; ++i) {
      const double s = len * i / here;
      const double taper = std::clamp(std::min(s, len - s) / (4 * amplitude + 1e-300), 0.0, 1.0);
      const double push = i == 0 ? 0.0 : amplitude * taper * Uniform(rng);
      ring.vertices.push_back(a + s * dir + push * inward);
    }
    placed += here;
  }
  return {geometry::PolygonWithHoles{ring, {}}};
}

namespace {

// Cell states while drawing.
enum : uint8_t { kFree = 0, kWall = 1, kUnknown = 2 };

class Canvas {
 public:
  Canvas(int width, int height, double resolution)
      : width_(width), height_(height), res_(resolution), cells_(static_cast<std::size_t>(width) * height, kUnknown) {}
  // Cells whose centres lie in [x0, x1] x [y0, y1] (metres, y up).
  void Rect(double x0, double y0, double x1, double y1, uint8_t state) {
    const int c0 = std::max(0, static_cast<int>(std::ceil(x0 / res_ - 0.5)));
    const int c1 = std::min(width_ - 1, static_cast<int>(std::floor(x1 / res_ - 0.5)));
    const int r0 = std::max(0, static_cast<int>(std::ceil(y0 / res_ - 0.5)));
    const int r1 = std::min(height_ - 1, static_cast<int>(std::floor(y1 / res_ - 0.5)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) at(c, r) = state;
  }
  void Disc(double cx, double cy, double radius, uint8_t state) {
    ForBox(cx - radius, cy - radius, cx + radius, cy + radius, [&](int c, int r, double x, double y) {
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius) at(c, r) = state;
    });
  }
  // A rectangle of half-sizes (hl, hw) centred at (cx, cy), turned by `angle`.
  void TurnedRect(double cx, double cy, double hl, double hw, double angle, uint8_t state) {
    const double ca = std::cos(angle), sa = std::sin(angle);
    const double ex = std::abs(hl * ca) + std::abs(hw * sa), ey = std::abs(hl * sa) + std::abs(hw * ca);
    ForBox(cx - ex, cy - ey, cx + ex, cy + ey, [&](int c, int r, double x, double y) {
      const double u = (x - cx) * ca + (y - cy) * sa, v = -(x - cx) * sa + (y - cy) * ca;
      if (std::abs(u) <= hl && std::abs(v) <= hw) at(c, r) = state;
    });
  }
  uint8_t& at(int c, int r) { return cells_[static_cast<std::size_t>(r) * width_ + c]; }
  uint8_t get(int c, int r) const {
    if (c < 0 || r < 0 || c >= width_ || r >= height_) return kUnknown;
    return cells_[static_cast<std::size_t>(r) * width_ + c];
  }
  int width() const { return width_; }
  int height() const { return height_; }
  double res() const { return res_; }

 private:
  template <typename F>
  void ForBox(double x0, double y0, double x1, double y1, const F& f) {
    const int c0 = std::max(0, static_cast<int>(std::floor(x0 / res_))),
              c1 = std::min(width_ - 1, static_cast<int>(std::ceil(x1 / res_)));
    const int r0 = std::max(0, static_cast<int>(std::floor(y0 / res_))),
              r1 = std::min(height_ - 1, static_cast<int>(std::ceil(y1 / res_)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) f(c, r, (c + 0.5) * res_, (r + 0.5) * res_);
  }
  int width_, height_;
  double res_;
  std::vector<uint8_t> cells_;
};

}  // namespace

GreyImage MakeBuildingMap(const BuildingMapOptions& o) {
  DC_THROW_UNLESS(o.length >= 60 && o.depth >= 40 && o.resolution > 0 && o.resolution <= 0.2);
  const double margin = 2.0, L = o.length, D = 40.0;
  Canvas cv(static_cast<int>(std::ceil((L + 2 * margin) / o.resolution)),
            static_cast<int>(std::ceil((o.depth + 2 * margin) / o.resolution)), o.resolution);
  std::mt19937_64 rng(o.seed);
  const double x0 = margin, y0 = margin + (o.depth - D) / 2;  // building [x0, x0 + L] x [y0, y0 + D]
  const double wall = 0.15;
  cv.Rect(x0, y0, x0 + L, y0 + D, kWall);
  // Two long corridors, 2.4 m wide.
  const double a_lo = y0 + 8, a_hi = y0 + 10.4, b_lo = y0 + D - 10.4, b_hi = y0 + D - 8;
  cv.Rect(x0 + 1, a_lo, x0 + L - 1, a_hi, kFree);
  cv.Rect(x0 + 1, b_lo, x0 + L - 1, b_hi, kFree);
  // Rooms between [y_lo, y_hi] and x in [xa, xb], doors on the given corridor side.
  std::vector<std::pair<double, double>> room_x;
  auto rooms = [&](double xa, double xb, double y_lo, double y_hi, bool door_top) {
    const int count = std::max(1, static_cast<int>((xb - xa) / 5.0));
    const double w = (xb - xa) / count;
    for (int k = 0; k < count; ++k) {
      const double rx0 = xa + k * w + wall, rx1 = xa + (k + 1) * w - wall / 2;
      const double ry0 = y_lo + wall, ry1 = y_hi - wall;
      const bool unexplored = Uniform(rng) < 0.08;
      cv.Rect(rx0, ry0, rx1, ry1, unexplored ? kUnknown : kFree);
      const double door = rx0 + 0.6 + Uniform(rng) * std::max(0.0, rx1 - rx0 - 2.1);
      if (door_top)
        cv.Rect(door, ry1 - 0.01, door + 0.9, y_hi + 0.01, kFree);
      else
        cv.Rect(door, y_lo - 0.01, door + 0.9, ry0 + 0.01, kFree);
      if (unexplored) continue;
      // Furniture: tables and cabinets, some turned.
      const int items = static_cast<int>(Uniform(rng) * 3);
      for (int i = 0; i < items; ++i) {
        const double cx = rx0 + 0.8 + Uniform(rng) * std::max(0.0, rx1 - rx0 - 1.6);
        const double cy = ry0 + 0.8 + Uniform(rng) * std::max(0.0, ry1 - ry0 - 1.6);
        const double hl = 0.3 + 0.5 * Uniform(rng), hw = 0.2 + 0.3 * Uniform(rng);
        cv.TurnedRect(cx, cy, hl, hw, Uniform(rng) < 0.5 ? 0.0 : M_PI * Uniform(rng), kWall);
      }
      room_x.emplace_back(rx0, rx1);
    }
  };
  // Outer rows of rooms along the long walls.
  rooms(x0 + 1, x0 + L - 1, y0, a_lo, true);
  rooms(x0 + 1, x0 + L - 1, b_hi, y0 + D, false);
  // Middle: cross corridors every 30 m, blocks of rooms, one hall with
  // pillars and one block with diagonal passages.
  const int blocks = static_cast<int>((L - 2) / 30.0);
  const double span = (L - 2) / blocks;
  const double mid = 0.5 * (a_hi + b_lo);
  for (int k = 0; k < blocks; ++k) {
    const double bx0 = x0 + 1 + k * span, bx1 = bx0 + span;
    const double cx = bx1 - 1.0;  // cross corridor [cx - 1, cx + 1]
    if (k + 1 < blocks) cv.Rect(cx - 1, a_hi - 0.01, cx + 1, b_lo + 0.01, kFree);
    const double rx1 = k + 1 < blocks ? cx - 1 : bx1;
    if (k == blocks / 2) {
      cv.Rect(bx0 + wall, a_hi, rx1 - wall, b_lo, kFree);  // open hall
      for (double px = bx0 + 3; px < rx1 - 2; px += 4)
        for (double py = a_hi + 3; py < b_lo - 2; py += 4) cv.Disc(px, py, 0.3, kWall);
    } else if (k == blocks / 3) {
      cv.TurnedRect(0.5 * (bx0 + rx1), mid, 0.5 * (b_lo - a_hi) / std::sin(M_PI / 4) + 1, 0.8, M_PI / 4, kFree);
      cv.TurnedRect(0.5 * (bx0 + rx1), mid, 0.5 * (b_lo - a_hi) / std::sin(M_PI / 6) + 1, 0.7, M_PI / 6, kFree);
    } else {
      rooms(bx0, rx1, a_hi, mid, false);
      rooms(bx0, rx1, mid, b_lo, true);
    }
  }
  // Rough wall surfaces (one layer, decided on the unperturbed map) and
  // isolated speckle in free space.
  std::vector<std::pair<int, int>> flips;
  for (int r = 1; r + 1 < cv.height(); ++r)
    for (int c = 1; c + 1 < cv.width(); ++c) {
      const uint8_t s = cv.get(c, r);
      if (s == kUnknown) continue;
      const uint8_t other = s == kFree ? kWall : kFree;
      const bool surface = cv.get(c - 1, r) == other || cv.get(c + 1, r) == other || cv.get(c, r - 1) == other ||
                           cv.get(c, r + 1) == other;
      const double p = s == kWall ? o.wall_roughness : 0.5 * o.wall_roughness;
      if (surface && Uniform(rng) < p)
        flips.emplace_back(c, r);
      else if (s == kFree && !surface && Uniform(rng) < o.speckle)
        flips.emplace_back(c, r);
    }
  for (const auto& [c, r] : flips) cv.at(c, r) = cv.get(c, r) == kFree ? kWall : kFree;

  GreyImage img;
  img.width = cv.width();
  img.height = cv.height();
  img.pixels.resize(static_cast<std::size_t>(img.width) * img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t s = cv.get(x, img.height - 1 - y);
      img.at(x, y) = s == kFree ? kFreePixel : s == kWall ? kOccupiedPixel : kUnknownPixel;
    }
  return img;
}

void WritePgm(const std::string& path, const GreyImage& image) {
  std::string out = "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  WriteFileAtomically(path, out);
}

namespace {
void PngWriteToString(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), length);
}
void PngFlush(png_structp) {}
void PngWriteFail(png_structp png, png_const_charp) { png_longjmp(png, 1); }
}  // namespace

void WritePng(const std::string& path, const GreyImage& image) {
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, PngWriteFail, nullptr);
  if (!png) ThrowInternal("libpng could not start");
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    ThrowInternal(path + ": PNG encoding failed");
  }
  png_set_write_fn(png, &out, PngWriteToString, PngFlush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, const_cast<png_bytep>(image.pixels.data() + static_cast<std::size_t>(y) * image.width));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  WriteFileAtomically(path, out);
}

void WriteMapYaml(const std::string& path, const std::string& image_name, double resolution, double origin_x,
                  double origin_y, bool negate) {
  std::ostringstream y;
  y.precision(17);
  y << "image: " << image_name << "\n"
    << "resolution: " << resolution << "\n"
    << "origin: [" << origin_x << ", " << origin_y << ", 0.0]\n"
    << "negate: " << (negate ? 1 : 0) << "\n"
    << "occupied_thresh: 0.65\n"
    << "free_thresh: 0.196\n";
  WriteFileAtomically(path, y.str());
}

}  // namespace diffeocert::tools
