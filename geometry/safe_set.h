// Safe sets: one or more polygons with holes, in world coordinates.
//
// A SafeSet is a validated value type: every constructor either returns a set
// that satisfies the invariants below or throws diffeocert::Error with
// ExitCode::kDataError and a one-line message naming the source, the polygon,
// the ring and the vertex at fault.
//
// Invariants: every ring is simple, closed implicitly (no repeated closing
// vertex), has >= 3 distinct vertices, finite coordinates and non-zero area;
// outer rings are counter-clockwise and holes clockwise; holes lie strictly
// inside their outer ring and do not overlap each other; polygons do not
// overlap each other. CGAL stays inside geometry/*.cpp: this header only uses
// Eigen and the standard library.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <diffeocert/src/normalization.h>

namespace diffeocert::geometry {

using Point2 = Eigen::Vector2d;

struct Ring {
  std::vector<Point2> vertices;  // no repeated closing vertex
};

struct PolygonWithHoles {
  Ring outer;               // counter-clockwise after normalisation
  std::vector<Ring> holes;  // clockwise after normalisation
};

// One straight boundary edge a -> b, with where it came from.
struct BoundaryEdge {
  Point2 a;
  Point2 b;
  int polygon = 0;  // index into SafeSet::polygons()
  int ring = 0;     // 0 = outer ring, k >= 1 = hole k-1
  int index = 0;    // edge k joins vertex k and vertex k+1 (mod ring size)
};

struct Box {
  Point2 lo;
  Point2 hi;
};

enum class Location { kInside, kOnBoundary, kOutside };

class SafeSet {
 public:
  // Validates and normalises orientation. `source` names the input in errors
  // (a file path or "corridor").
  static SafeSet FromPolygons(std::vector<PolygonWithHoles> polygons, const std::string& source);
  // WKT: POLYGON or MULTIPOLYGON.
  static SafeSet ParseWkt(const std::string& text, const std::string& source);
  // GeoJSON: Polygon, MultiPolygon, a Feature or FeatureCollection of them.
  static SafeSet ParseGeoJson(const std::string& text, const std::string& source);
  // Reads a file; GeoJSON if its first non-blank character is '{', else WKT.
  // A missing file throws ExitCode::kNoInput.
  static SafeSet ReadFile(const std::string& path);
  // The paper's 2D corridor, world metres (area 160 m^2).
  static SafeSet Corridor();

  SafeSet(const SafeSet&);
  SafeSet& operator=(const SafeSet&);
  SafeSet(SafeSet&&) noexcept;
  SafeSet& operator=(SafeSet&&) noexcept;
  ~SafeSet();

  const std::vector<PolygonWithHoles>& polygons() const;
  const std::string& source() const;

  // Every edge of every ring, holes included.
  std::vector<BoundaryEdge> BoundaryEdges() const;
  // Exact predicate (CGAL exact-predicates kernel) on the double input point.
  Location Locate(const Point2& p) const;
  bool ContainsInterior(const Point2& p) const { return Locate(p) == Location::kInside; }
  // Euclidean distance from p to the nearest boundary edge (any ring).
  double DistanceToBoundary(const Point2& p) const;
  // Sound check: the closed disk of `radius` around `center` lies in the
  // interior (evaluated with an exact kernel, no rounding).
  bool DiskInInterior(const Point2& center, double radius) const;
  double Area() const;
  Box BoundingBox() const;
  double Perimeter() const;

  // Uniform samples in `box` inside the set (interior) or outside it
  // (complement within the box), by rejection. Deterministic for a given rng.
  std::vector<Point2> SampleInside(int count, const Box& box, std::mt19937_64& rng) const;
  std::vector<Point2> SampleOutside(int count, const Box& box, std::mt19937_64& rng) const;
  // `count` points spread evenly by arc length over all boundary rings.
  std::vector<Point2> SampleBoundary(int count) const;

  // Canonical text (WKT with 17 significant digits) used for hashing and reports.
  std::string ToWkt() const;

 private:
  struct Impl;
  explicit SafeSet(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Signed area of a closed polyline (counter-clockwise positive), by CGAL.
double PolygonArea(const std::vector<Point2>& ring);
// True if the polyline is a simple polygon (CGAL, exact predicates).
bool IsSimplePolygon(const std::vector<Point2>& ring);

// The corridor scenario's fixed data (world coordinates, metres).
struct CorridorScenario {
  static constexpr double kInputScale = 1.0 / 16.0;  // x_model = x_world/16 + 0.5
  static constexpr double kInputOffset = 0.5;
  static Normalization ModelNormalization() {
    return Normalization{Eigen::VectorXd::Constant(2, kInputScale), Eigen::VectorXd::Constant(2, kInputOffset)};
  }
  static Point2 TrainingGoal() { return Point2(0.0, 6.0); }
  static Point2 UnseenGoal() { return Point2(3.0, -1.0); }
  static Box WorldBox() { return Box{Point2(-8.0, -8.0), Point2(8.0, 8.0)}; }
};

}  // namespace diffeocert::geometry
