#include <diffeocert/train/sphere_world_training.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <diffeocert/geometry/geodesic.h>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::train {

using geometry::Location;
using geometry::Point2;
using geometry::SafeSet;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double SegmentDistance(const Point2& p, const Point2& a, const Point2& b) {
  const Point2 d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

double RingClearance(const std::vector<Point2>& ring, const Point2& p) {
  double best = kInf;
  for (size_t i = 0; i < ring.size(); ++i)
    best = std::min(best, SegmentDistance(p, ring[i], ring[(i + 1) % ring.size()]));
  return best;
}

std::string PointText(const Point2& p) { return "(" + FormatDouble(p.x()) + ", " + FormatDouble(p.y()) + ")"; }

SafeSet RingRegion(const std::vector<Point2>& ring, const std::string& what) {
  geometry::PolygonWithHoles poly;
  poly.outer.vertices = ring;
  if (geometry::PolygonArea(ring) < 0) std::reverse(poly.outer.vertices.begin(), poly.outer.vertices.end());
  return SafeSet::FromPolygons({poly}, what);
}

// Ring points every `spacing` (vertices included).
std::vector<Point2> DenseRing(const std::vector<Point2>& ring, double spacing) {
  std::vector<Point2> out;
  for (size_t i = 0; i < ring.size(); ++i) {
    const Point2& a = ring[i];
    const Point2& b = ring[(i + 1) % ring.size()];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int s = 0; s < steps; ++s) out.push_back(a + (static_cast<double>(s) / steps) * (b - a));
  }
  return out;
}

}  // namespace

Point2 RingInteriorPoint(const std::vector<Point2>& ring, const std::string& what) {
  DC_THROW_UNLESS(ring.size() >= 3);
  std::vector<double> heights;
  for (const Point2& v : ring) heights.push_back(v.y());
  std::sort(heights.begin(), heights.end());
  heights.erase(std::unique(heights.begin(), heights.end()), heights.end());
  struct Candidate {
    Point2 p;
    double clearance;
  };
  std::vector<Candidate> candidates;
  for (size_t k = 0; k + 1 < heights.size(); ++k) {
    // A scanline strictly between two vertex heights meets no vertex, so its
    // crossings alternate out / in.
    const double y = 0.5 * (heights[k] + heights[k + 1]);
    std::vector<double> xs;
    for (size_t i = 0; i < ring.size(); ++i) {
      const Point2& a = ring[i];
      const Point2& b = ring[(i + 1) % ring.size()];
      if ((a.y() < y) != (b.y() < y)) xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t i = 0; i + 1 < xs.size(); i += 2) {
      const Point2 p(0.5 * (xs[i] + xs[i + 1]), y);
      candidates.push_back({p, RingClearance(ring, p)});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.clearance > b.clearance; });
  const SafeSet region = RingRegion(ring, what);
  for (const Candidate& c : candidates)
    if (c.clearance > 0 && region.Locate(c.p) == Location::kInside) return c.p;
  ThrowDataError(what + ": no point strictly inside the ring was found");
}

SphereWorldPlan PlanSphereWorld(const SphereWorldOptions& options, const SafeSet& set, const LabelGeometry* labels) {
  std::unique_ptr<geometry::GeodesicDistance> geodesic;
  if (labels) geodesic = std::make_unique<geometry::GeodesicDistance>(set, labels->goal);
  SphereWorldPlan plan;
  plan.ball_radius = std::sqrt(2.0 * 2);
  plan.margin = options.margin;
  plan.weight = options.weight;
  const auto& polygons = set.polygons();
  for (size_t j = 0; j < polygons.size(); ++j) {
    const double outer_area = std::abs(geometry::PolygonArea(polygons[j].outer.vertices));
    for (size_t k = 0; k < polygons[j].holes.size(); ++k) {
      const std::string what = set.source() + ": polygon " + std::to_string(j) + " hole " + std::to_string(k);
      const auto& ring = polygons[j].holes[k].vertices;
      HoleDisk h;
      h.polygon = static_cast<int>(j);
      h.hole = static_cast<int>(k);
      h.area = std::abs(geometry::PolygonArea(ring));
      h.hole_world = RingInteriorPoint(ring, what);
      // Inside the hole's ring but in the safe set: another polygon lies in the hole.
      if (set.Locate(h.hole_world) != Location::kOutside)
        ThrowDataError(what + ": the point " + PointText(h.hole_world) +
                       " inside the hole belongs to the safe set (a polygon inside a hole cannot map into a disk)");
      h.radius = options.radius_scale * plan.ball_radius * std::sqrt(h.area / outer_area);
      if (geodesic) {
        double sum = 0;
        for (const Point2& v : ring) sum += (*geodesic)(v);
        const double span = labels->cost_max > labels->cost_min ? labels->cost_max - labels->cost_min : 1.0;
        const double u = std::clamp((sum / ring.size() - labels->cost_min) / span, 1e-3, 1.0);
        const double p = labels->label_power;
        const double per_metre = plan.ball_radius * 0.5 * p * std::pow(u, 0.5 * p - 1) / span;
        double reach = 0;  // the ring's largest distance from hole_world: the disk must hold all of it
        for (const Point2& v : ring) reach = std::max(reach, (v - h.hole_world).norm());
        const double extent = options.disk_penalty == "planned" ? std::sqrt(h.area / M_PI) : reach;
        const double rho = options.radius_scale * per_metre * extent;
        if (std::isfinite(rho)) h.radius = std::min(h.radius, rho);
      }
      if (!(options.margin < h.radius))
        ThrowDataError("train config: sphere_world.margin: " + FormatDouble(options.margin) +
                       " is not below the disk radius " + FormatDouble(h.radius) + " of " + what + " around " +
                       PointText(h.hole_world) + "; lower the margin or raise sphere_world.radius_scale");
      plan.holes.push_back(h);
      plan.hole_regions.push_back(RingRegion(ring, what));
    }
  }
  if (plan.holes.empty())
    ThrowDataError(set.source() +
                   ": sphere_world: the safe set has no holes (nothing to map onto a disk); train without "
                   "--sphere-world (or sphere_world.enabled false)");
  return plan;
}

std::vector<int> AssignToHoles(const SphereWorldPlan& plan, const Eigen::MatrixXd& world_points) {
  std::vector<int> out(world_points.cols(), -1);
  for (Eigen::Index i = 0; i < world_points.cols(); ++i) {
    const Point2 p = world_points.col(i);
    const double tol = 1e-9 * (1.0 + p.cwiseAbs().maxCoeff());
    for (size_t h = 0; h < plan.hole_regions.size(); ++h) {
      const SafeSet& r = plan.hole_regions[h];
      if (r.Locate(p) != Location::kOutside || r.DistanceToBoundary(p) <= tol) {
        out[i] = static_cast<int>(h);
        break;
      }
    }
  }
  return out;
}

SphereWorld TrainedDisks(const BiLipNetParams& params, const Normalization& normalization, const SphereWorldPlan& plan,
                         const SafeSet& set) {
  // The weights as the file stores them (float32), not the optimiser's doubles.
  TensorFile file = params.ToTensorFile();
  for (auto& [name, t] : file.tensors) {
    for (double& v : t.values) v = static_cast<double>(static_cast<float>(v));  // as WriteSafetensors stores them
    t.dtype = "F32";
  }
  const BiLipNet net(BiLipNetParams::FromTensorFile(file, "trained model"));
  Eigen::MatrixXd x(2, plan.holes.size());
  for (size_t h = 0; h < plan.holes.size(); ++h) x.col(h) = plan.holes[h].hole_world;
  Eigen::MatrixXd z;
  net.Evaluate(normalization.ToModel(x), &z);
  const geometry::Box box = set.BoundingBox();
  const double spacing = (box.hi - box.lo).maxCoeff() / 4000;
  SphereWorld world;
  for (size_t h = 0; h < plan.holes.size(); ++h) {
    SphereWorldDisk d;
    d.center = z.col(h);
    d.hole_world = plan.holes[h].hole_world;
    // Grown where the ring's sampled image comes within the margin of the
    // training radius (or leaves it).
    const std::vector<Point2> ring =
        DenseRing(set.polygons()[plan.holes[h].polygon].holes[plan.holes[h].hole].vertices, spacing);
    Eigen::MatrixXd x_ring(2, ring.size()), z_ring;
    for (size_t i = 0; i < ring.size(); ++i) x_ring.col(i) = ring[i];
    net.Evaluate(normalization.ToModel(x_ring), &z_ring);
    const double ring_max = (z_ring.colwise() - Eigen::Vector2d(d.center)).colwise().norm().maxCoeff();
    d.radius = std::max(plan.holes[h].radius, ring_max + plan.margin);
    world.disks.push_back(d);
  }
  return world;
}

double MinDiskGap(const SphereWorld& world) {
  double gap = kInf;
  const auto& d = world.disks;
  for (size_t i = 0; i < d.size(); ++i)
    for (size_t j = i + 1; j < d.size(); ++j)
      gap = std::min(gap, (d[i].center - d[j].center).norm() - d[i].radius - d[j].radius);
  return gap;
}

DiskGaps MeasureDiskGaps(const SphereWorld& world, const Eigen::Vector2d& goal_image, double ball_radius) {
  DiskGaps g;
  g.min_gap = MinDiskGap(world);
  g.ball_room = kInf;
  for (const SphereWorldDisk& d : world.disks)
    g.ball_room = std::min(g.ball_room, ball_radius - (d.center - goal_image).norm() - d.radius);
  return g;
}

SphereWorldSample SampleSphereWorld(const DiffeoMap& map, const SafeSet& set, const Normalization& normalization,
                                    const Point2& goal_world, const SphereWorld& world, double spacing,
                                    double grid_step) {
  DC_THROW_UNLESS(spacing > 0 && grid_step > 0);
  auto image = [&](const std::vector<Point2>& pts) {
    Eigen::MatrixXd x(2, pts.size());
    for (size_t i = 0; i < pts.size(); ++i) x.col(i) = pts[i];
    Eigen::MatrixXd z;
    map.Evaluate(normalization.ToModel(x), &z);
    return z;
  };
  SphereWorldSample s;
  s.goal_image = image({goal_world}).col(0);
  const Point2 c0 = s.goal_image;
  s.disks.resize(world.disks.size());
  for (size_t i = 0; i < world.disks.size(); ++i) {
    s.disks[i].radius = world.disks[i].radius;
    s.disks[i].ring_max = -kInf;
    s.disks[i].extent = (world.disks[i].center - c0).norm() + world.disks[i].radius;
  }
  s.outer_min = kInf;
  double all_min = kInf;
  for (const auto& poly : set.polygons()) {
    std::vector<const std::vector<Point2>*> rings = {&poly.outer.vertices};
    for (const auto& h : poly.holes) rings.push_back(&h.vertices);
    for (size_t r = 0; r < rings.size(); ++r) {
      int disk = -1;
      if (r > 0) {
        const SafeSet region = RingRegion(*rings[r], "hole");
        for (size_t i = 0; i < world.disks.size() && disk < 0; ++i)
          if (region.Locate(world.disks[i].hole_world) == Location::kInside) disk = static_cast<int>(i);
        if (disk < 0) ++s.unassigned_holes;
      }
      const Eigen::MatrixXd z = image(DenseRing(*rings[r], spacing));
      s.ring_points += static_cast<int>(z.cols());
      for (Eigen::Index k = 0; k < z.cols(); ++k) {
        const double d0 = (z.col(k) - c0).norm();
        all_min = std::min(all_min, d0);
        if (disk < 0)
          s.outer_min = std::min(s.outer_min, d0);
        else
          s.disks[disk].ring_max = std::max(s.disks[disk].ring_max, (z.col(k) - world.disks[disk].center).norm());
      }
    }
  }
  double extent = -kInf;
  for (const auto& d : s.disks) extent = std::max(extent, d.extent);
  s.ball_margin = s.outer_min - extent;
  s.min_gap = MinDiskGap(world);
  // Coverage on a grid.
  const geometry::Box box = set.BoundingBox();
  std::vector<Point2> grid;
  for (double y = box.lo.y() + 0.5 * grid_step; y < box.hi.y(); y += grid_step)
    for (double x = box.lo.x() + 0.5 * grid_step; x < box.hi.x(); x += grid_step)
      if (set.Locate(Point2(x, y)) == Location::kInside) grid.emplace_back(x, y);
  const Eigen::MatrixXd z = image(grid);
  int in_z = 0, in_ball = 0;
  for (Eigen::Index k = 0; k < z.cols(); ++k) {
    const double d0 = (z.col(k) - c0).norm();
    in_ball += d0 < all_min;
    bool inside = d0 < s.outer_min;
    for (size_t i = 0; i < world.disks.size() && inside; ++i)
      inside = (z.col(k) - world.disks[i].center).norm() > world.disks[i].radius;
    in_z += inside;
  }
  s.grid_points = static_cast<int>(grid.size());
  if (!grid.empty()) {
    s.coverage = static_cast<double>(in_z) / grid.size();
    s.coverage_single_ball = static_cast<double>(in_ball) / grid.size();
  }
  return s;
}

}  // namespace diffeocert::train
