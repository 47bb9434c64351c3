#include <diffeocert/geometry/geodesic.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include <diffeocert/src/error.h>

namespace diffeocert::geometry {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(const Point2& u, const Point2& v) { return u.x() * v.y() - u.y() * v.x(); }

std::string PointText(const Point2& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

// ---------------------------------------------------------------------------
SetGeometry::SetGeometry(const SafeSet& set) : set_(set), edges_(set.BoundaryEdges()) {
  for (const auto& poly : set_.polygons()) {
    for (const auto& v : poly.outer.vertices) vertices_.push_back(v);
    for (const auto& h : poly.holes)
      for (const auto& v : h.vertices) vertices_.push_back(v);
  }
  const Box b = set_.BoundingBox();
  eps_ = 1e-9 * std::max(1.0, (b.hi - b.lo).norm());
}

bool SetGeometry::SegmentInSet(const Point2& a, const Point2& b) const {
  const Point2 ab = b - a;
  const double len = ab.norm();
  if (len <= eps_) return set_.Locate(a) != Location::kOutside || set_.DistanceToBoundary(a) <= eps_;
  // 1. A proper crossing of any edge (both pairs of endpoints strictly on
  //    opposite sides, beyond the tolerance) means the segment leaves the set.
  for (const auto& e : edges_) {
    const Point2 cd = e.b - e.a;
    const double cd_len = cd.norm();
    if (cd_len == 0) continue;
    const double o1 = Cross(ab, e.a - a) / len, o2 = Cross(ab, e.b - a) / len;
    const double o3 = Cross(cd, a - e.a) / cd_len, o4 = Cross(cd, b - e.a) / cd_len;
    const bool split_cd = (o1 > eps_ && o2 < -eps_) || (o1 < -eps_ && o2 > eps_);
    const bool split_ab = (o3 > eps_ && o4 < -eps_) || (o3 < -eps_ && o4 > eps_);
    if (split_cd && split_ab) return false;
  }
  // 2. Touching contacts can only happen at vertices on the segment (or at
  //    its end points): split there and check that every piece's midpoint is
  //    in the closed set; a piece lies entirely on one side of the boundary.
  std::vector<double> ts = {0.0, 1.0};
  for (const auto& v : vertices_) {
    const double dist = Cross(ab, v - a) / len;
    if (std::abs(dist) > eps_) continue;
    const double t = ab.dot(v - a) / (len * len);
    if (t * len > eps_ && (1 - t) * len > eps_) ts.push_back(t);
  }
  std::sort(ts.begin(), ts.end());
  for (size_t i = 0; i + 1 < ts.size(); ++i) {
    if ((ts[i + 1] - ts[i]) * len <= eps_) continue;
    const Point2 mid = a + 0.5 * (ts[i] + ts[i + 1]) * ab;
    if (set_.Locate(mid) == Location::kOutside && set_.DistanceToBoundary(mid) > eps_) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
bool VisibilityGraph::Fits(const SafeSet& set, std::string* why) {
  const double edges = static_cast<double>(set.BoundaryEdges().size());  // one edge per ring vertex
  const double checks = edges * (edges - 1) / 2 * edges;
  if (checks <= kMaxSegmentChecks) return true;
  if (why)
    *why = set.source() + ": " + std::to_string(static_cast<long long>(edges)) +
           " boundary vertices are too many for geodesic distances (the visibility graph would check " +
           std::to_string(static_cast<long long>(checks)) + " segment-edge pairs, the limit is " +
           std::to_string(static_cast<long long>(kMaxSegmentChecks)) +
           "): simplify the map (fewer vertices, e.g. a coarser occupancy map)";
  return false;
}

VisibilityGraph::VisibilityGraph(const SafeSet& set) : geo_(set) {
  std::string why;
  if (!Fits(set, &why)) ThrowDataError(why);
  const std::vector<Point2>& v = geo_.vertices();
  const size_t n = v.size();
  visible_.assign(n * n, 0);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) visible_[i * n + j] = visible_[j * n + i] = geo_.SegmentInSet(v[i], v[j]);
}

// ---------------------------------------------------------------------------
GeodesicDistance::GeodesicDistance(const SafeSet& set, const Point2& goal)
    : GeodesicDistance(std::make_shared<const VisibilityGraph>(set), goal) {}

GeodesicDistance::GeodesicDistance(std::shared_ptr<const VisibilityGraph> graph, const Point2& goal)
    : graph_(std::move(graph)), goal_(goal) {
  DC_THROW_UNLESS(graph_ != nullptr);
  const SetGeometry& geo = graph_->geometry();
  if (geo.set().Locate(goal) == Location::kOutside)
    ThrowDataError(geo.set().source() + ": goal " + PointText(goal) + " is outside the safe set");
  const std::vector<Point2>& v = geo.vertices();
  const int n = static_cast<int>(v.size());
  // Dijkstra from the goal over the visibility graph (dense: n is small).
  dist_.assign(n, kInf);
  next_.assign(n, -1);
  std::vector<char> done(n, 0);
  for (int i = 0; i < n; ++i)
    if (geo.SegmentInSet(goal_, v[i])) dist_[i] = (v[i] - goal_).norm();
  for (int iter = 0; iter < n; ++iter) {
    int best = -1;
    for (int i = 0; i < n; ++i)
      if (!done[i] && std::isfinite(dist_[i]) && (best < 0 || dist_[i] < dist_[best])) best = i;
    if (best < 0) break;
    done[best] = 1;
    for (int j = 0; j < n; ++j) {
      if (done[j] || !graph_->Visible(best, j)) continue;
      const double d = dist_[best] + (v[best] - v[j]).norm();
      if (d < dist_[j]) {
        dist_[j] = d;
        next_[j] = best;
      }
    }
  }
}

int GeodesicDistance::BestVertex(const Point2& x, double* length) const {
  const SetGeometry& geo = graph_->geometry();
  const std::vector<Point2>& v = geo.vertices();
  const int n = static_cast<int>(v.size());
  // Candidates in increasing total length; the first visible one is optimal
  // (a shortest path leaves x along a straight segment to the goal or to a vertex).
  std::vector<std::pair<double, int>> cand;
  cand.reserve(n + 1);
  cand.emplace_back((x - goal_).norm(), -1);
  for (int i = 0; i < n; ++i)
    if (std::isfinite(dist_[i])) cand.emplace_back((x - v[i]).norm() + dist_[i], i);
  std::sort(cand.begin(), cand.end());
  for (const auto& [len, i] : cand) {
    if (geo.SegmentInSet(x, i < 0 ? goal_ : v[i])) {
      *length = len;
      return i;
    }
  }
  *length = kInf;
  return -2;
}

double GeodesicDistance::operator()(const Point2& x) const {
  if (geometry().set().Locate(x) == Location::kOutside) return kInf;
  double len = kInf;
  BestVertex(x, &len);
  return len;
}

std::vector<Point2> GeodesicDistance::Path(const Point2& x) const {
  if (geometry().set().Locate(x) == Location::kOutside) return {};
  double len = kInf;
  int i = BestVertex(x, &len);
  if (i == -2) return {};
  std::vector<Point2> path = {x};
  while (i >= 0) {
    path.push_back(geometry().vertices()[i]);
    i = next_[i];
  }
  path.push_back(goal_);
  return path;
}

}  // namespace diffeocert::geometry
