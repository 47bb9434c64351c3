// A uniform grid over a safe set's boundary edges: point location and
// distance queries in time proportional to the edges near the query instead of
// all edges. Internal to geometry/ (SafeSet uses it); free of CGAL like the
// public header, the exact predicates stay in edge_grid.cpp.
//
// Every edge is registered in every cell its segment can meet (a conservative
// supercover: the clipped x-range of the segment in each row, padded far
// beyond the rounding of its computation), so a cell without edges contains no
// boundary point and all of it lies in one face: its location is stored. A
// query in a non-empty cell casts a ray to the right, through the non-empty
// cells, up to the first empty one, and counts the crossings exactly (CGAL's
// orientation predicate, the half-open rule on y); the empty cell's stored
// location supplies the rest of the ray. The count is the number of rings
// around the point: odd inside (outer ring, island in a hole, ...), even outside.
#pragma once

#include <cstdint>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry::internal {

class EdgeGrid {
 public:
  EdgeGrid() = default;
  // `edges` must stay the ones passed to the queries (the grid stores indices).
  explicit EdgeGrid(const std::vector<BoundaryEdge>& edges);

  Location Locate(const std::vector<BoundaryEdge>& edges, const Point2& p) const;
  // Euclidean distance from p to the nearest edge (double arithmetic).
  double Distance(const std::vector<BoundaryEdge>& edges, const Point2& p) const;
  // Indices of every edge that may come within `radius` of p (a superset;
  // sorted, without duplicates), for exact tests by the caller.
  std::vector<uint32_t> EdgesNear(const Point2& p, double radius) const;

  int columns() const { return nx_; }
  int rows() const { return ny_; }
  // Heap bytes held by the grid (for the memory benchmark).
  std::size_t MemoryBytes() const;

 private:
  enum : uint8_t { kOutsideCell = 0, kInsideCell = 1, kEdgeCell = 2 };
  int ColumnOf(double x) const;
  int RowOf(double y) const;
  std::size_t CellIndex(int row, int column) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(column);
  }
  // Calls f(row, first_column, last_column) for the cells edge e can meet.
  template <typename F>
  void ForCellsOf(const BoundaryEdge& e, const F& f) const;
  // Parity of the crossings of the ray from p to the right with the edges of
  // cells [first, end) of `row`.
  int CrossingParity(const std::vector<BoundaryEdge>& edges, const Point2& p, int row, int first, int end,
                     bool* on_boundary) const;

  double x0_ = 0, y0_ = 0, w_ = 1, h_ = 1, inv_w_ = 1, inv_h_ = 1;
  Point2 lo_ = Point2::Zero(), hi_ = Point2::Zero();  // bounding box of all vertices
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR offsets into cell_edges_, nx*ny + 1
  std::vector<uint32_t> cell_edges_;
  std::vector<uint8_t> status_;  // per cell: outside, inside, or has edges
};

}  // namespace diffeocert::geometry::internal
