#include <diffeocert/verify/sphere_world_certificate.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <queue>
#include <sstream>

#include <diffeocert/src/directed_decimal.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

std::string Point(const Eigen::Vector2d& p) { return "(" + FormatDouble(p.x()) + ", " + FormatDouble(p.y()) + ")"; }
std::string Up(double x) { return FormatRoundedExact(x, Rounding::kUp); }
std::string Down(double x) { return FormatRoundedExact(x, Rounding::kDown); }

// Rigorous bounds of |a - b| for double vectors a, b (two differences, two
// squares, a sum and a square root: relative error below gamma_5).
double DistanceUp(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double dx = a.x() - b.x(), dy = a.y() - b.y();
  return RoundUp(std::sqrt(dx * dx + dy * dy), 5);
}
double DistanceDown(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double dx = a.x() - b.x(), dy = a.y() - b.y();
  return RoundDown(std::sqrt(dx * dx + dy * dy), 5);
}

// a - b rounded toward -infinity (a margin on its safe side).
double SubDown(double a, double b) {
  const double d = a - b;
  return d - 2 * u * std::abs(d) - std::numeric_limits<double>::denorm_min();
}

// A value that is not a number bounds nothing: an upper bound becomes +inf.
double UpperOrInf(double x) { return x == x ? x : std::numeric_limits<double>::infinity(); }

// One enclosure piece against the maximum: an upper bound of |g_exact - z0|
// over the whole piece (the larger of the affine form's end values, by
// convexity, plus the piece error), and a proved lower bound at one boundary
// point inside the piece (its larger end, clamped to the edge).
struct PieceMaximum {
  double upper = std::numeric_limits<double>::infinity();
  double lower = 0;
  double t = 0;  // where `lower` holds (a double in [0, 1] inside the piece)
  bool has_lower = false;
};

PieceMaximum BoundPiece(const SegmentPiece& p, const Eigen::Vector2d& z0) {
  PieceMaximum out;
  if (p.cut()) return out;              // no affine form (never: the ring sweep uses no cutoff)
  const Eigen::Vector2d cz = p.c - z0;  // one rounding per entry
  const double base = p.c.norm() + z0.norm();
  const double ln = p.l.norm();
  double end_upper = 0;
  double best_end = -1;
  for (const double sign : {-1.0, 1.0}) {
    const double s = sign * p.h;
    const Eigen::Vector2d q = cz + s * p.l;
    end_upper = std::max(end_upper, RoundUp(q.norm() + Gamma(4) * (base + std::abs(s) * ln), 6));
    // The lower bound at a double parameter t_e in [0, 1] that lies in the
    // piece: v(t_e) = c + (t_e - t_mid) l, with s_e = fl(t_e - t_mid) off by
    // at most u |s_e| (its share |l| u |s_e| is taken off).
    double t_e = std::clamp(p.t_mid + s, 0.0, 1.0);
    double s_e = t_e - p.t_mid;
    if (!(std::abs(s_e) * (1 + 2 * u) <= p.h)) {
      t_e = p.t_mid;
      s_e = 0;
      if (!(t_e >= 0 && t_e <= 1)) continue;
    }
    const Eigen::Vector2d qe = cz + s_e * p.l;
    const double lo = RoundDown(
        qe.norm() - Gamma(4) * (base + std::abs(s_e) * ln) - 2 * u * std::abs(s_e) * ln - p.error * (1 + 4 * u), 4);
    if (lo > best_end) {
      best_end = lo;
      out.t = t_e;
      out.has_lower = true;
    }
  }
  out.lower = std::max(0.0, best_end);
  out.upper = UpperOrInf(RoundUp(end_upper + p.error, 2));
  return out;
}

}  // namespace

std::optional<HoleRef> HoleContaining(const geometry::SafeSet& safe_set, const Eigen::Vector2d& p) {
  const auto& polygons = safe_set.polygons();
  for (int i = 0; i < static_cast<int>(polygons.size()); ++i)
    for (int h = 0; h < static_cast<int>(polygons[i].holes.size()); ++h) {
      const geometry::SafeSet hole = geometry::SafeSet::FromPolygons(
          {geometry::PolygonWithHoles{polygons[i].holes[h], {}}}, safe_set.source() + " (hole)");
      if (hole.Locate(p) == geometry::Location::kInside) return HoleRef{i, h};
    }
  return std::nullopt;
}

std::vector<HoleRef> AssignDisksToHoles(const geometry::SafeSet& safe_set, const SphereWorld& world,
                                        const std::string& source) {
  std::vector<HoleRef> out;
  for (size_t i = 0; i < world.disks.size(); ++i) {
    const std::string where = source + ": sphere_world.disks[" + std::to_string(i) + "]";
    const std::optional<HoleRef> hole = HoleContaining(safe_set, world.disks[i].hole_world);
    if (!hole)
      ThrowDataError(where + ": hole_world " + Point(world.disks[i].hole_world) +
                     " lies in no hole of the safe set (strictly inside a hole's ring)");
    for (size_t j = 0; j < out.size(); ++j)
      if (out[j] == *hole)
        ThrowDataError(where + ": hole_world " + Point(world.disks[i].hole_world) + " lies in the same hole as disks[" +
                       std::to_string(j) + "] (one disk per hole)");
    out.push_back(*hole);
  }
  return out;
}

geometry::SafeSet ExteriorRings(const geometry::SafeSet& safe_set, const std::vector<HoleRef>& assigned) {
  std::vector<geometry::PolygonWithHoles> polygons = safe_set.polygons();
  for (int i = 0; i < static_cast<int>(polygons.size()); ++i) {
    std::vector<geometry::Ring> kept;
    for (int h = 0; h < static_cast<int>(polygons[i].holes.size()); ++h)
      if (std::find(assigned.begin(), assigned.end(), HoleRef{i, h}) == assigned.end())
        kept.push_back(polygons[i].holes[h]);
    polygons[i].holes = std::move(kept);
  }
  return geometry::SafeSet::FromPolygons(std::move(polygons), safe_set.source());
}

SphereWorld AutoSphereWorld(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                            const Normalization& normalization) {
  SphereWorld world;
  const auto& polygons = safe_set.polygons();
  for (int i = 0; i < static_cast<int>(polygons.size()); ++i)
    for (int h = 0; h < static_cast<int>(polygons[i].holes.size()); ++h) {
      const auto& v = polygons[i].holes[h].vertices;
      SphereWorldDisk disk;
      PointBatch x(2, static_cast<Eigen::Index>(v.size()));
      for (size_t k = 0; k < v.size(); ++k)
        x.col(static_cast<Eigen::Index>(k)) = normalization.ToModel(Eigen::VectorXd(v[k]));
      PointBatch y;
      map.Evaluate(x, &y);
      disk.center = y.rowwise().mean();
      // A point strictly inside the hole: the centroid of an ear (every simple
      // polygon has one), found by point-in-hole.
      bool found = false;
      const size_t n = v.size();
      for (size_t k = 0; k < n && !found; ++k) {
        const Eigen::Vector2d p = (v[(k + n - 1) % n] + v[k] + v[(k + 1) % n]) / 3.0;
        const std::optional<HoleRef> hole = HoleContaining(safe_set, p);
        if (hole && *hole == HoleRef{i, h}) {
          disk.hole_world = p;
          found = true;
        }
      }
      if (!found) ThrowInternal("sphere_world auto: no point found inside hole " + std::to_string(h));
      world.disks.push_back(disk);
    }
  return world;
}

RingMaximum ProveRingMaximum(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                             const Normalization& normalization, const std::vector<int>& edge_indices,
                             const Eigen::Vector2d& center, const std::optional<double>& decide,
                             const RingMaximumOptions& options) {
  DC_THROW_UNLESS(options.chunks_per_edge >= 1 && options.max_refinements >= 0);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<geometry::BoundaryEdge> edges = safe_set.BoundaryEdges();
  RingMaximum r;
  struct Item {
    double upper;
    int edge;
    double t_lo, t_hi;
    bool final;  // relu: already re-bounded with Jacobian products; others: too short to bisect
    bool operator<(const Item& o) const {  // the queue's top: the largest upper bound, ties by (edge, t)
      if (upper != o.upper) return upper < o.upper;
      return std::make_pair(edge, t_lo) > std::make_pair(o.edge, o.t_lo);
    }
  };
  std::priority_queue<Item> queue;
  // Every piece's proved end value is a lower bound of the maximum; the
  // queue holds pieces covering the ring, so its top bounds the maximum.
  auto take = [&](const std::vector<SegmentPiece>& pieces, int e, bool final, bool push) {
    for (const SegmentPiece& p : pieces) {
      const PieceMaximum m = BoundPiece(p, center);
      r.max_piece_error = std::max(r.max_piece_error, p.error);
      ++r.pieces;
      if (m.has_lower && (m.lower > r.lower || r.edge < 0)) {
        r.lower = m.lower;
        r.edge = e;
        r.t = m.t;
      }
      // The item's range, widened by a few ulps: a refinement re-encloses all of it.
      const double slack = 4 * u * (std::abs(p.t_mid) + p.h);
      if (push)
        queue.push({m.upper, e, std::max(0.0, p.t_mid - p.h - slack), std::min(1.0, p.t_mid + p.h + slack), final});
    }
  };
  enclosure.Prepare();
  std::vector<std::vector<SegmentPiece>> first(edge_indices.size());
  const int n = options.chunks_per_edge;
  tbb::parallel_for(size_t{0}, edge_indices.size(), [&](size_t k) {
    std::vector<std::pair<double, double>> intervals;
    for (int c = 0; c < n; ++c) intervals.emplace_back(static_cast<double>(c) / n, c + 1 == n ? 1.0 : (c + 1.0) / n);
    first[k] = enclosure.EncloseSegmentIntervals(
        ToModelSegment(edges[static_cast<size_t>(edge_indices[k])], normalization), intervals);
  });
  for (size_t k = 0; k < edge_indices.size(); ++k) take(first[k], edge_indices[k], false, true);
  SweepOptions precise;
  precise.jacobian_products = true;
  precise.accurate_products = true;
  while (!queue.empty()) {
    const Item top = queue.top();
    if (decide && (top.upper < *decide || r.lower >= *decide)) {
      r.gap_closed = true;
      break;
    }
    if (top.upper - r.lower <= options.tolerance * top.upper) {
      r.gap_closed = true;
      break;
    }
    if (top.final || r.refinements >= options.max_refinements || !std::isfinite(top.upper)) break;
    queue.pop();
    ++r.refinements;
    const ModelSegment s = ToModelSegment(edges[static_cast<size_t>(top.edge)], normalization);
    std::vector<SegmentPiece> children;
    if (enclosure.exact_pieces()) {
      children = enclosure.EncloseSegment(s, top.t_lo, top.t_hi, precise);
    } else {
      const double mid = 0.5 * (top.t_lo + top.t_hi);
      if (!(mid > top.t_lo && mid < top.t_hi)) {
        queue.push({top.upper, top.edge, top.t_lo, top.t_hi, true});
        continue;
      }
      children = enclosure.EncloseSegmentIntervals(s, {{top.t_lo, mid}, {mid, top.t_hi}});
    }
    double children_upper = 0;
    for (const SegmentPiece& p : children) children_upper = std::max(children_upper, BoundPiece(p, center).upper);
    if (!(children_upper < top.upper)) {
      // No better: the parent's bound stands (the children's end values still count).
      take(children, top.edge, true, false);
      queue.push({top.upper, top.edge, top.t_lo, top.t_hi, true});
      continue;
    }
    take(children, top.edge, enclosure.exact_pieces(), true);
  }
  r.upper = queue.empty() ? std::numeric_limits<double>::infinity() : queue.top().upper;
  if (r.edge >= 0) {
    const auto& e = edges[static_cast<size_t>(r.edge)];
    r.witness_world = e.a + r.t * (e.b - e.a);
    const Eigen::VectorXd y = enclosure.map().Evaluate(normalization.ToModel(Eigen::VectorXd(r.witness_world)));
    r.witness_value = (Eigen::Vector2d(y) - center).norm();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

namespace {

std::string DiskName(size_t i) { return "disk " + std::to_string(i); }

// Condition (3) for the disks as they stand: the first failure, if any, with
// its status (violated: proved to fail; inconclusive: within rounding).
ConditionResult CheckDisks(const std::vector<SphereWorldDisk>& disks, const Eigen::Vector2d& c0,
                           const std::optional<double>& radius, double* min_gap) {
  ConditionResult out{Verdict::kCertified, ""};
  auto fail = [&](Verdict v, const std::string& why) {
    if (out.status == Verdict::kCertified || (out.status == Verdict::kInconclusive && v == Verdict::kViolated)) {
      out.status = v;
      out.detail = why;
    }
  };
  for (size_t i = 0; i < disks.size(); ++i) {
    const SphereWorldDisk& a = disks[i];
    for (size_t j = i + 1; j < disks.size(); ++j) {
      const SphereWorldDisk& b = disks[j];
      const double d_lo = DistanceDown(a.center, b.center), d_hi = DistanceUp(a.center, b.center);
      const double sum_hi = RoundUp(a.radius + b.radius, 1), sum_lo = RoundDown(a.radius + b.radius, 1);
      if (min_gap) *min_gap = std::min(*min_gap, SubDown(d_lo, sum_hi));
      if (d_lo > sum_hi) continue;
      const std::string what = DiskName(i) + " and " + DiskName(j) + " overlap: |c_" + std::to_string(i) + " - c_" +
                               std::to_string(j) + "| <= " + Up(d_hi) + " <= rho_" + std::to_string(i) + " + rho_" +
                               std::to_string(j) + " = " + Down(sum_lo);
      if (d_hi <= sum_lo)
        fail(Verdict::kViolated, what);
      else
        fail(Verdict::kInconclusive, DiskName(i) + " and " + DiskName(j) + ": |c_i - c_j| in [" + Down(d_lo) + ", " +
                                         Up(d_hi) + "] is not proved > rho_i + rho_j = " + Up(sum_hi));
    }
    const double d_lo = DistanceDown(a.center, c0), d_hi = DistanceUp(a.center, c0);
    if (!(d_lo > a.radius)) {
      fail(d_hi <= a.radius ? Verdict::kViolated : Verdict::kInconclusive,
           "the ball's centre lies in " + std::string(d_hi <= a.radius ? "" : "(or within rounding of) ") +
               DiskName(i) + ": |c - c_" + std::to_string(i) + "| <= " + Up(d_hi) + ", rho_" + std::to_string(i) +
               " = " + FormatDouble(a.radius));
    }
    if (radius) {
      const double reach_hi = RoundUp(d_hi + a.radius, 1), reach_lo = RoundDown(d_lo + a.radius, 1);
      if (!(reach_hi < *radius))
        fail(reach_lo >= *radius ? Verdict::kViolated : Verdict::kInconclusive,
             DiskName(i) + " is not inside the ball: |c_" + std::to_string(i) + " - c| + rho_" + std::to_string(i) +
                 (reach_lo >= *radius ? " >= " + Down(reach_lo) : " <= " + Up(reach_hi) + " (not proved below)") +
                 ", R = " + FormatDouble(*radius));
    }
  }
  return out;
}

}  // namespace

void RefuseInvalidDisks(const SphereWorld& world, const Eigen::Vector2d& center, const std::optional<double>& radius,
                        const std::string& source) {
  const ConditionResult c = CheckDisks(world.disks, center, radius, nullptr);
  if (c.status != Verdict::kCertified) ThrowDataError(source + ": sphere_world: " + c.detail);
}

SphereWorldResult ProveSphereWorld(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                   const Normalization& normalization, const SphereWorldRequest& request,
                                   const std::vector<HoleRef>& holes, const Eigen::Vector2d& center, double radius) {
  DC_THROW_UNLESS(holes.size() == request.world.disks.size());
  SphereWorldResult out;
  out.auto_disks = request.auto_disks;
  out.minimal_radii = request.minimal_radii;
  out.source = request.source;
  const std::vector<geometry::BoundaryEdge> edges = safe_set.BoundaryEdges();
  std::vector<SphereWorldDisk> certified;
  std::ostringstream why;
  out.status = Verdict::kCertified;
  auto join = [&](Verdict v) {
    if (v == Verdict::kViolated)
      out.status = Verdict::kViolated;
    else if (v == Verdict::kInconclusive && out.status == Verdict::kCertified)
      out.status = Verdict::kInconclusive;
  };
  for (size_t i = 0; i < holes.size(); ++i) {
    SphereDiskResult d;
    d.disk = request.world.disks[i];
    d.hole = holes[i];
    std::vector<int> ring;
    for (int k = 0; k < static_cast<int>(edges.size()); ++k)
      if (edges[k].polygon == holes[i].polygon && edges[k].ring == holes[i].hole + 1) ring.push_back(k);
    const std::optional<double> decide =
        request.minimal_radii ? std::nullopt : std::optional<double>(request.world.disks[i].radius);
    d.ring = ProveRingMaximum(enclosure, safe_set, normalization, ring, d.disk.center, decide, request.ring);
    const std::string name = DiskName(i);
    if (request.minimal_radii) {
      // The smallest certified radius: strictly above the proved maximum.
      d.disk.radius = std::nextafter(d.ring.upper, std::numeric_limits<double>::infinity());
      if (std::isfinite(d.disk.radius) && d.disk.radius > 0) {
        d.inside = {Verdict::kCertified, "ring of " + name + " maps within |g - c_" + std::to_string(i) +
                                             "| <= " + Up(d.ring.upper) + " < rho_" + std::to_string(i) + " = " +
                                             FormatDouble(d.disk.radius)};
      } else {
        d.inside = {Verdict::kInconclusive, "ring of " + name + ": no finite maximum proved"};
      }
    } else if (d.ring.upper < d.disk.radius) {
      d.inside = {Verdict::kCertified, "ring of " + name + " maps within |g - c_" + std::to_string(i) +
                                           "| <= " + Up(d.ring.upper) + " < rho_" + std::to_string(i) + " = " +
                                           FormatDouble(d.disk.radius)};
    } else if (d.ring.edge >= 0 && d.ring.lower >= d.disk.radius) {
      std::ostringstream w;
      w << std::setprecision(17) << "ring point (" << d.ring.witness_world.x() << ", " << d.ring.witness_world.y()
        << ") of " << name << " maps at |g - c_" << i << "| >= " << Down(d.ring.lower) << " >= rho_" << i << " = "
        << FormatDouble(d.disk.radius);
      d.inside = {Verdict::kViolated, w.str()};
    } else {
      d.inside = {Verdict::kInconclusive, "ring of " + name + ": rho_" + std::to_string(i) + " = " +
                                              FormatDouble(d.disk.radius) + " lies between the bounds [" +
                                              Down(d.ring.lower) + ", " + Up(d.ring.upper) + "] of its maximum"};
    }
    d.ring_margin = SubDown(d.disk.radius, d.ring.upper);
    const double d0_hi = DistanceUp(d.disk.center, center), d0_lo = DistanceDown(d.disk.center, center);
    d.ball_margin = SubDown(radius, RoundUp(d0_hi + d.disk.radius, 1));
    d.center_margin = SubDown(d0_lo, d.disk.radius);
    join(d.inside.status);
    if (d.inside.status != Verdict::kCertified) why << (why.tellp() > 0 ? "; " : "") << d.inside.detail;
    certified.push_back(d.disk);
    out.disks.push_back(std::move(d));
  }
  out.disjoint = CheckDisks(certified, center, radius, &out.min_gap);
  if (out.disjoint.status == Verdict::kCertified) {
    out.disjoint.detail = certified.size() > 1 ? "the closed disks are pairwise disjoint and inside the open ball"
                                               : "the closed disk lies inside the open ball";
    out.disjoint.detail += ", the ball's centre outside every disk";
  } else {
    // A sphere world that is not one proves nothing but is no unsafe point:
    // inconclusive, with the reason.
    out.disjoint.status = Verdict::kInconclusive;
    why << (why.tellp() > 0 ? "; " : "") << out.disjoint.detail;
  }
  join(out.disjoint.status);
  out.explanation = why.str();
  return out;
}

}  // namespace diffeocert::verify
