// Shortest paths inside a closed SafeSet (polygons with holes).
//
// A shortest path between two points of a polygonal domain is a polyline whose
// interior vertices are polygon vertices, so the exact geodesic distance is a
// shortest path in the visibility graph over the polygon vertices plus the two
// end points (Dijkstra), then per query point the best visible vertex.
// Segment visibility is decided with a length-scale tolerance so that paths may
// run along walls and touch reflex corners (the set is closed).
//
// Used by the trainer (cost-to-go labels) and by the planner (path length of a
// trajectory against the geodesic distance). Value types, no CGAL in the header.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry {

// Exact collision checks of segments against a closed SafeSet.
class SetGeometry {
 public:
  explicit SetGeometry(const SafeSet& set);
  const SafeSet& set() const { return set_; }
  // True if the closed segment [a, b] lies in the closed safe set (it may run
  // along the boundary or touch it, but never crosses into the exterior).
  bool SegmentInSet(const Point2& a, const Point2& b) const;
  const std::vector<Point2>& vertices() const { return vertices_; }

 private:
  SafeSet set_;
  std::vector<BoundaryEdge> edges_;
  std::vector<Point2> vertices_;
  double eps_;  // length scale for "touching" tests
};

// The goal-independent part: which polygon vertices see each other. Built once
// (O(V^2 E) segment checks) and shared by the GeodesicDistance of many goals.
class VisibilityGraph {
 public:
  // The V (V - 1) / 2 vertex pairs times E edges it checks, at most: beyond
  // it the graph would take minutes to hours (and V^2 bytes), so the set is
  // refused instead (Error(kDataError) naming the counts).
  static constexpr double kMaxSegmentChecks = 4e9;
  // True if `set` is within that limit; else false with the reason in *why.
  static bool Fits(const SafeSet& set, std::string* why);
  explicit VisibilityGraph(const SafeSet& set);
  const SetGeometry& geometry() const { return geo_; }
  int vertex_count() const { return static_cast<int>(geo_.vertices().size()); }
  bool Visible(int i, int j) const { return visible_[static_cast<size_t>(i) * vertex_count() + j] != 0; }

 private:
  SetGeometry geo_;
  std::vector<char> visible_;  // row-major V x V
};

// Shortest-path length inside the closed set from any point to a fixed goal.
class GeodesicDistance {
 public:
  // Requires goal in the closed set (else Error(kDataError) naming the set).
  GeodesicDistance(const SafeSet& set, const Point2& goal);
  // Shares a visibility graph between goals (all-pairs queries).
  GeodesicDistance(std::shared_ptr<const VisibilityGraph> graph, const Point2& goal);
  // +inf if x is outside the set or cannot reach the goal.
  double operator()(const Point2& x) const;
  // The shortest path from x to the goal (x first, goal last); empty if none.
  std::vector<Point2> Path(const Point2& x) const;
  const SetGeometry& geometry() const { return graph_->geometry(); }
  const Point2& goal() const { return goal_; }

 private:
  int BestVertex(const Point2& x, double* length) const;  // -1: goal directly, -2: none

  std::shared_ptr<const VisibilityGraph> graph_;
  Point2 goal_;
  std::vector<double> dist_;  // per vertex, to the goal
  std::vector<int> next_;     // per vertex: next vertex on the path, -1 = goal
};

}  // namespace diffeocert::geometry
