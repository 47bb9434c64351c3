#include <diffeocert/train/data_generation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/src/portable_random.h>

namespace diffeocert::train {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string PointText(const Point2& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

Box GrownBox(const Box& b, double margin) { return Box{b.lo - Point2(margin, margin), b.hi + Point2(margin, margin)}; }

}  // namespace

const char* LabelSourceName(LabelSource s) { return s == LabelSource::kRrt ? "rrt" : "geodesic"; }

LabelSource ParseLabelSource(const std::string& name) {
  if (name == "rrt") return LabelSource::kRrt;
  if (name == "geodesic") return LabelSource::kGeodesic;
  ThrowUsageError("label source \"" + name + "\": expected rrt or geodesic");
}

// ---------------------------------------------------------------------------
RrtTree GrowRrt(const SafeSet& set, const Point2& root, const RrtOptions& options, std::mt19937_64& rng) {
  DC_THROW_UNLESS(options.nodes >= 1 && options.step > 0);
  if (set.Locate(root) != geometry::Location::kInside)
    ThrowDataError(set.source() + ": RRT root " + PointText(root) + " is not inside the safe set");
  const SetGeometry geo(set);
  const Box box = options.box ? *options.box : set.BoundingBox();
  const int64_t max_iter = options.max_iterations > 0 ? options.max_iterations : int64_t{1000} * options.nodes;
  RrtTree t;
  t.nodes.reserve(options.nodes);
  t.nodes.push_back(root);
  t.parent.push_back(-1);
  t.cost.push_back(0.0);
  for (int64_t it = 0; it < max_iter && static_cast<int>(t.nodes.size()) < options.nodes; ++it) {
    const double sx = UniformIn(rng, box.lo.x(), box.hi.x());  // x first: two statements fix the order
    const double sy = UniformIn(rng, box.lo.y(), box.hi.y());
    const Point2 q(sx, sy);
    // Nearest node (brute force: cheap next to the collision checks).
    int best = 0;
    double best_d2 = kInf;
    for (size_t i = 0; i < t.nodes.size(); ++i) {
      const double d2 = (t.nodes[i] - q).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = static_cast<int>(i);
      }
    }
    const double d = std::sqrt(best_d2);
    if (d == 0) continue;
    const Point2 from = t.nodes[best];
    const Point2 to = d <= options.step ? q : Point2(from + (options.step / d) * (q - from));
    if (set.Locate(to) != geometry::Location::kInside) continue;
    if (!geo.SegmentInSet(from, to)) continue;
    t.nodes.push_back(to);
    t.parent.push_back(best);
    t.cost.push_back(t.cost[best] + (to - from).norm());
  }
  if (static_cast<int>(t.nodes.size()) < options.nodes)
    ThrowDataError(set.source() + ": RRT reached only " + std::to_string(t.nodes.size()) + " of " +
                   std::to_string(options.nodes) + " nodes in " + std::to_string(max_iter) + " iterations");
  return t;
}

// ---------------------------------------------------------------------------
LabelledData SampleUnsafe(const SafeSet& set, int outside_count, int near_count, double band, const Box& box,
                          std::mt19937_64& rng) {
  DC_THROW_UNLESS(outside_count >= 0 && near_count >= 0);
  std::vector<Point2> pts;
  std::vector<int> raw;
  if (outside_count > 0) {
    for (const Point2& p : set.SampleOutside(outside_count, box, rng)) {
      pts.push_back(p);
      raw.push_back(2);
    }
  }
  if (near_count > 0) {
    DC_THROW_UNLESS(band > 0);
    const Box grown = GrownBox(box, band);
    int64_t tries = 0;
    const int64_t max_tries = int64_t{100000} + int64_t{10000} * near_count;
    int got = 0;
    while (got < near_count) {
      if (++tries > max_tries)
        ThrowDataError(set.source() + ": cannot find points within " + std::to_string(band) + " outside the boundary");
      const double sx = UniformIn(rng, grown.lo.x(), grown.hi.x());
      const double sy = UniformIn(rng, grown.lo.y(), grown.hi.y());
      const Point2 p(sx, sy);
      if (set.Locate(p) != geometry::Location::kOutside) continue;
      if (set.DistanceToBoundary(p) > band) continue;
      pts.push_back(p);
      raw.push_back(3);
      ++got;
    }
  }
  LabelledData d;
  const int n = static_cast<int>(pts.size());
  d.points.resize(2, n);
  for (int i = 0; i < n; ++i) d.points.col(i) = pts[i];
  d.label = Eigen::VectorXi::Constant(n, LabelledData::kUnsafe);
  d.raw_label = Eigen::Map<const Eigen::VectorXi>(raw.data(), n);
  d.cost = Eigen::VectorXd::Constant(n, kInf);
  d.source = "unsafe samples";
  return d;
}

LabelledData GenerateLabelledData(const SafeSet& set, const Point2& goal, const DataGenerationOptions& o) {
  DC_THROW_UNLESS(o.safe_samples >= 1 && o.boundary_samples >= 0 && o.outside_samples >= 0 &&
                  o.near_boundary_samples >= 0);
  if (set.Locate(goal) != geometry::Location::kInside)
    ThrowDataError(set.source() + ": goal " + PointText(goal) + " is not inside the safe set");
  std::mt19937_64 rng(o.seed);
  const Box box = o.box ? *o.box : set.BoundingBox();
  std::vector<Point2> safe;
  std::vector<double> cost;
  if (o.labels == LabelSource::kRrt) {
    RrtOptions r;
    r.nodes = o.safe_samples;
    r.step = o.rrt_step;
    r.max_iterations = o.rrt_max_iterations;
    r.box = box;
    RrtTree t = GrowRrt(set, goal, r, rng);
    safe = std::move(t.nodes);
    cost = std::move(t.cost);
  } else {
    const GeodesicDistance geo(set, goal);
    safe = set.SampleInside(o.safe_samples, box, rng);
    cost.reserve(safe.size());
    for (const Point2& p : safe) cost.push_back(geo(p));
    // A point that sees neither the goal nor a vertex cannot exist in a
    // connected set; an unreachable component would give inf.
    for (size_t i = 0; i < safe.size(); ++i)
      if (!std::isfinite(cost[i]))
        ThrowDataError(set.source() + ": sample " + PointText(safe[i]) +
                       " cannot reach the goal (safe set not connected?)");
  }
  LabelledData d;
  const int ns = static_cast<int>(safe.size());
  const std::vector<Point2> boundary =
      o.boundary_samples > 0 ? set.SampleBoundary(o.boundary_samples) : std::vector<Point2>{};
  const int nb = static_cast<int>(boundary.size());
  d.points.resize(2, ns + nb);
  d.label.resize(ns + nb);
  d.raw_label.resize(ns + nb);
  d.cost.resize(ns + nb);
  for (int i = 0; i < ns; ++i) {
    d.points.col(i) = safe[i];
    d.label[i] = LabelledData::kSafe;
    d.raw_label[i] = 0;
    d.cost[i] = cost[i];
  }
  for (int i = 0; i < nb; ++i) {
    d.points.col(ns + i) = boundary[i];
    d.label[ns + i] = LabelledData::kUnsafe;
    d.raw_label[ns + i] = 1;
    d.cost[ns + i] = kInf;
  }
  d.source = std::string(LabelSourceName(o.labels)) + " samples of " + set.source();
  if (o.outside_samples > 0 || o.near_boundary_samples > 0)
    d.Append(SampleUnsafe(set, o.outside_samples, o.near_boundary_samples, o.near_boundary_band, box, rng));
  return d;
}

}  // namespace diffeocert::train
