#include <diffeocert/geometry/edge_grid.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <diffeocert/src/error.h>

namespace diffeocert::geometry::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using KPoint = Kernel::Point_2;
using KSegment = Kernel::Segment_2;

constexpr double kUnit = 0x1.0p-53;  // unit roundoff of double
constexpr int kMaxSide = 1 << 15;    // cells per axis

KPoint ToCgal(const Point2& p) { return KPoint(p.x(), p.y()); }

// Two sorted index lists share `value`? (cells keep their edges sorted)
bool Contains(const uint32_t* first, const uint32_t* last, uint32_t value) {
  return std::binary_search(first, last, value);
}

}  // namespace

int EdgeGrid::ColumnOf(double x) const {
  const double t = std::floor((x - x0_) * inv_w_);
  if (!(t >= 0)) return 0;  // also NaN-safe
  return t >= nx_ - 1 ? nx_ - 1 : static_cast<int>(t);
}

int EdgeGrid::RowOf(double y) const {
  const double t = std::floor((y - y0_) * inv_h_);
  if (!(t >= 0)) return 0;
  return t >= ny_ - 1 ? ny_ - 1 : static_cast<int>(t);
}

// The segment's points in row r have y in the row's band, widened by far more
// than the rounding of RowOf (a few ulps of (y - y0) / h, with at most 2^15
// rows) and of y0 + r h; their x then lies in the clipped x-range, widened by
// more than the rounding of the interpolation. ColumnOf and RowOf are monotone,
// so every cell a point of the segment maps to is covered.
template <typename F>
void EdgeGrid::ForCellsOf(const BoundaryEdge& e, const F& f) const {
  const double ymin = std::min(e.a.y(), e.b.y()), ymax = std::max(e.a.y(), e.b.y());
  const double xmin = std::min(e.a.x(), e.b.x()), xmax = std::max(e.a.x(), e.b.x());
  const int r0 = RowOf(ymin), r1 = RowOf(ymax);
  if (r0 == r1) {
    f(r0, ColumnOf(xmin), ColumnOf(xmax));
    return;
  }
  const double pad_x = 1e-9 * w_ + 8 * kUnit * (std::abs(e.a.x()) + std::abs(e.b.x()));
  const double slope = (e.b.x() - e.a.x()) / (e.b.y() - e.a.y());  // by != ay: rows differ
  auto x_at = [&](double y) { return e.a.x() + (y - e.a.y()) * slope; };
  for (int r = r0; r <= r1; ++r) {
    const double band_tol = 1e-9 * h_ + 4 * kUnit * (std::abs(y0_) + (r + 1.0) * h_);
    const double lo = r == r0 ? ymin : std::max(ymin, y0_ + r * h_ - band_tol);
    const double hi = r == r1 ? ymax : std::min(ymax, y0_ + (r + 1.0) * h_ + band_tol);
    double xa = x_at(lo), xb = x_at(hi);
    if (xa > xb) std::swap(xa, xb);
    xa = std::max(xmin, xa - pad_x);
    xb = std::min(xmax, xb + pad_x);
    if (xa > xb) xa = xb = std::clamp(0.5 * (xa + xb), xmin, xmax);
    f(r, ColumnOf(xa), ColumnOf(xb));
  }
}

EdgeGrid::EdgeGrid(const std::vector<BoundaryEdge>& edges) {
  DC_THROW_UNLESS(!edges.empty());
  DC_THROW_UNLESS(edges.size() < std::numeric_limits<uint32_t>::max() / 4);
  lo_ = edges[0].a;
  hi_ = edges[0].a;
  for (const BoundaryEdge& e : edges) {
    lo_ = lo_.cwiseMin(e.a).cwiseMin(e.b);
    hi_ = hi_.cwiseMax(e.a).cwiseMax(e.b);
  }
  const double width = hi_.x() - lo_.x(), height = hi_.y() - lo_.y();
  DC_THROW_UNLESS(width > 0 && height > 0);
  // About one cell per edge: a few edges per non-empty cell on typical
  // boundaries, and empty cells wherever the boundary is not.
  const double n = static_cast<double>(edges.size());
  const double side = std::sqrt(width * height / n);
  nx_ = static_cast<int>(std::clamp(std::ceil(width / side), 1.0, static_cast<double>(kMaxSide)));
  ny_ = static_cast<int>(std::clamp(std::ceil(height / side), 1.0, static_cast<double>(kMaxSide)));
  while (static_cast<double>(nx_) * ny_ > 4 * n + 64) {
    nx_ = std::max(1, nx_ / 2);
    ny_ = std::max(1, ny_ / 2);
  }
  x0_ = lo_.x();
  y0_ = lo_.y();
  w_ = width / nx_;
  h_ = height / ny_;
  inv_w_ = 1.0 / w_;
  inv_h_ = 1.0 / h_;

  // Two passes over the registrations: count, then fill (CSR); edges are
  // visited in index order, so every cell's list is sorted.
  const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  cell_start_.assign(cells + 1, 0);
  for (const BoundaryEdge& e : edges)
    ForCellsOf(e, [&](int r, int c0, int c1) {
      for (int c = c0; c <= c1; ++c) ++cell_start_[CellIndex(r, c) + 1];
    });
  for (std::size_t i = 0; i < cells; ++i) cell_start_[i + 1] += cell_start_[i];
  cell_edges_.resize(cell_start_[cells]);
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < edges.size(); ++i)
    ForCellsOf(edges[i], [&](int r, int c0, int c1) {
      for (int c = c0; c <= c1; ++c) cell_edges_[fill[CellIndex(r, c)]++] = static_cast<uint32_t>(i);
    });
  std::vector<uint32_t>().swap(fill);

  // Locations of the empty cells, right to left along each row: the ray from
  // an empty cell's centre crosses the edges of the non-empty run to its right,
  // then continues from the next empty cell (or leaves the grid: outside).
  status_.assign(cells, kEdgeCell);
  for (int r = 0; r < ny_; ++r) {
    int next_empty = nx_;
    int next_inside = 0;
    const double cy = y0_ + (r + 0.5) * h_;
    for (int c = nx_ - 1; c >= 0; --c) {
      const std::size_t k = CellIndex(r, c);
      if (cell_start_[k] != cell_start_[k + 1]) continue;
      const Point2 centre(x0_ + (c + 0.5) * w_, cy);
      // The centre must map back to its cell for the cell's location to be the
      // centre's; otherwise queries there take the ray (never expected).
      if (ColumnOf(centre.x()) != c || RowOf(centre.y()) != r) continue;
      bool on_boundary = false;
      const int inside = CrossingParity(edges, centre, r, c + 1, next_empty, &on_boundary) ^ next_inside;
      DC_THROW_UNLESS(!on_boundary);  // no edge reaches an empty cell
      status_[k] = inside ? kInsideCell : kOutsideCell;
      next_empty = c;
      next_inside = inside;
    }
  }
}

int EdgeGrid::CrossingParity(const std::vector<BoundaryEdge>& edges, const Point2& p, int row, int first, int end,
                             bool* on_boundary) const {
  const KPoint q = ToCgal(p);
  int parity = 0;
  for (int c = first; c < end; ++c) {
    const std::size_t k = CellIndex(row, c);
    const uint32_t* begin = cell_edges_.data() + cell_start_[k];
    const uint32_t* stop = cell_edges_.data() + cell_start_[k + 1];
    const std::size_t prev = c > first ? CellIndex(row, c - 1) : 0;
    for (const uint32_t* it = begin; it != stop; ++it) {
      // An edge's cells in a row are contiguous: count it in its first one.
      if (c > first &&
          Contains(cell_edges_.data() + cell_start_[prev], cell_edges_.data() + cell_start_[prev + 1], *it))
        continue;
      const BoundaryEdge& e = edges[*it];
      const bool a_above = e.a.y() > p.y(), b_above = e.b.y() > p.y();
      const bool may_touch = std::min(e.a.y(), e.b.y()) <= p.y() && p.y() <= std::max(e.a.y(), e.b.y());
      if (!may_touch) continue;
      const KPoint a = ToCgal(e.a), b = ToCgal(e.b);
      const CGAL::Orientation o = CGAL::orientation(a, b, q);
      if (o == CGAL::COLLINEAR && CGAL::collinear_are_ordered_along_line(a, q, b)) {
        *on_boundary = true;
        return 0;
      }
      // Half-open rule: an edge counts when one end is strictly above p and
      // the other is not, and the edge passes to the right of p.
      if (a_above == b_above) continue;
      if (b_above ? o == CGAL::LEFT_TURN : o == CGAL::RIGHT_TURN) parity ^= 1;
    }
  }
  return parity;
}

Location EdgeGrid::Locate(const std::vector<BoundaryEdge>& edges, const Point2& p) const {
  if (p.x() < lo_.x() || p.x() > hi_.x() || p.y() < lo_.y() || p.y() > hi_.y()) return Location::kOutside;
  const int r = RowOf(p.y()), c = ColumnOf(p.x());
  const uint8_t s = status_[CellIndex(r, c)];
  if (s != kEdgeCell) return s == kInsideCell ? Location::kInside : Location::kOutside;
  int end = c + 1;
  while (end < nx_ && status_[CellIndex(r, end)] == kEdgeCell) ++end;
  const int beyond = end < nx_ && status_[CellIndex(r, end)] == kInsideCell ? 1 : 0;
  bool on_boundary = false;
  const int inside = CrossingParity(edges, p, r, c, end, &on_boundary) ^ beyond;
  if (on_boundary) return Location::kOnBoundary;
  return inside ? Location::kInside : Location::kOutside;
}

double EdgeGrid::Distance(const std::vector<BoundaryEdge>& edges, const Point2& p) const {
  const KPoint q = ToCgal(p);
  // Rings of cells around p's (clamped) cell, until the nearest unvisited cell
  // is further than the best edge. Clamping to the box only brings the point
  // closer to every cell (projection onto a convex set), so bounds from the
  // clamped point are lower bounds for p.
  const Point2 pc = p.cwiseMax(lo_).cwiseMin(hi_);
  const int r = RowOf(pc.y()), c = ColumnOf(pc.x());
  double best = std::numeric_limits<double>::infinity();
  auto visit = [&](int row, int col) {
    const std::size_t k = CellIndex(row, col);
    for (uint32_t i = cell_start_[k]; i < cell_start_[k + 1]; ++i) {
      const BoundaryEdge& e = edges[cell_edges_[i]];
      best = std::min(best, CGAL::squared_distance(q, KSegment(ToCgal(e.a), ToCgal(e.b))));
    }
  };
  for (int ring = 0;; ++ring) {
    const int c0 = c - ring, c1 = c + ring, r0 = r - ring, r1 = r + ring;
    for (int col = std::max(c0, 0); col <= std::min(c1, nx_ - 1); ++col) {
      if (r0 >= 0) visit(r0, col);
      if (r1 < ny_ && r1 != r0) visit(r1, col);
    }
    for (int row = std::max(r0 + 1, 0); row <= std::min(r1 - 1, ny_ - 1); ++row) {
      if (c0 >= 0) visit(row, c0);
      if (c1 < nx_ && c1 != c0) visit(row, c1);
    }
    // Distance from pc to the unvisited cells: to the nearest side of the
    // visited block that is not the grid's edge.
    double bound = std::numeric_limits<double>::infinity();
    if (c0 > 0) bound = std::min(bound, pc.x() - (x0_ + c0 * w_));
    if (c1 < nx_ - 1) bound = std::min(bound, x0_ + (c1 + 1.0) * w_ - pc.x());
    if (r0 > 0) bound = std::min(bound, pc.y() - (y0_ + r0 * h_));
    if (r1 < ny_ - 1) bound = std::min(bound, y0_ + (r1 + 1.0) * h_ - pc.y());
    if (bound == std::numeric_limits<double>::infinity()) break;  // the whole grid
    bound = std::max(0.0, bound * (1 - 1e-9));
    if (best <= bound * bound) break;
  }
  return std::sqrt(best);
}

std::vector<uint32_t> EdgeGrid::EdgesNear(const Point2& p, double radius) const {
  const double pad_x = 1e-9 * w_ + 4 * kUnit * (std::abs(p.x()) + radius);
  const double pad_y = 1e-9 * h_ + 4 * kUnit * (std::abs(p.y()) + radius);
  const int c0 = ColumnOf(p.x() - radius - pad_x), c1 = ColumnOf(p.x() + radius + pad_x);
  const int r0 = RowOf(p.y() - radius - pad_y), r1 = RowOf(p.y() + radius + pad_y);
  std::vector<uint32_t> out;
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      const std::size_t k = CellIndex(r, c);
      out.insert(out.end(), cell_edges_.begin() + cell_start_[k], cell_edges_.begin() + cell_start_[k + 1]);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::size_t EdgeGrid::MemoryBytes() const {
  return cell_start_.capacity() * sizeof(uint32_t) + cell_edges_.capacity() * sizeof(uint32_t) +
         status_.capacity() * sizeof(uint8_t);
}

}  // namespace diffeocert::geometry::internal
