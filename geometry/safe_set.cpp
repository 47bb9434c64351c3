// Validation, normalisation and queries of safe sets.
//
// Every geometric decision (simplicity, containment, Locate) uses CGAL's
// exact-predicates kernel on the double input, so it is exact; DiskInInterior
// adds an exact comparison of squared distances (interval filter, exact
// rational fallback). Constructions that only report numbers (distances,
// areas, samples) are plain double arithmetic.

#include <diffeocert/geometry/safe_set.h>

#include <CGAL/Bbox_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Interval_nt.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <diffeocert/geometry/edge_grid.h>
#include <diffeocert/geometry/safe_set_internal.h>
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using KPoint = Kernel::Point_2;
using KSegment = Kernel::Segment_2;
using CgalRing = std::vector<KPoint>;  // implicitly closed, like Ring
using EdgeBox = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;
namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using BgPoint = bg::model::point<double, 2, bg::cs::cartesian>;
using BgBox = bg::model::box<BgPoint>;
struct RingId {
  std::size_t polygon, ring;
};

std::string Str(std::size_t n) { return std::to_string(n); }

KPoint ToCgal(const Point2& p) { return KPoint(p.x(), p.y()); }

CgalRing ToCgal(const Ring& ring) {
  CgalRing out;
  out.reserve(ring.vertices.size());
  for (const Point2& v : ring.vertices) out.push_back(ToCgal(v));
  return out;
}

KSegment EdgeOf(const CgalRing& ring, std::size_t k) { return KSegment(ring[k], ring[(k + 1) % ring.size()]); }

CGAL::Bounded_side SideOf(const CgalRing& ring, const KPoint& q) {
  return CGAL::bounded_side_2(ring.begin(), ring.end(), q, Kernel());
}

CGAL::Bbox_2 BboxOf(const CgalRing& ring) { return CGAL::bbox_2(ring.begin(), ring.end()); }

bool InBox(const CGAL::Bbox_2& box, const KPoint& q) {
  return q.x() >= box.xmin() && q.x() <= box.xmax() && q.y() >= box.ymin() && q.y() <= box.ymax();
}

// Index pairs (i, j), i < j, of segments whose closed bounding boxes meet, in
// increasing order so that callers report the same "first" pair every time.
// The box sweep keeps this near-linear for valid input.
std::vector<std::pair<std::size_t, std::size_t>> OverlappingBoxPairs(const std::vector<KSegment>& segments) {
  std::vector<EdgeBox> boxes;
  boxes.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    boxes.emplace_back(segments[i].bbox(), i);
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&pairs](const EdgeBox& a, const EdgeBox& b) {
    const std::size_t i = a.info();
    const std::size_t j = b.info();
    pairs.emplace_back(std::min(i, j), std::max(i, j));
  });
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// How two intersecting, non-adjacent edges meet.
const char* IntersectionKind(const KSegment& s, const KSegment& t) {
  const auto result = CGAL::intersection(s, t);
  if (result && boost::get<KSegment>(&*result) != nullptr) return "overlap";
  const bool proper = CGAL::orientation(s.source(), s.target(), t.source()) != CGAL::COLLINEAR &&
                      CGAL::orientation(s.source(), s.target(), t.target()) != CGAL::COLLINEAR &&
                      CGAL::orientation(t.source(), t.target(), s.source()) != CGAL::COLLINEAR &&
                      CGAL::orientation(t.source(), t.target(), s.target()) != CGAL::COLLINEAR;
  return proper ? "cross" : "touch";
}

// Why a ring that CGAL found not simple is not simple, e.g. "edges 2 and 5
// cross"; empty if no offending pair is found (should not happen).
std::string DescribeSelfIntersection(const CgalRing& ring) {
  const std::size_t n = ring.size();
  std::vector<KSegment> edges;
  edges.reserve(n);
  for (std::size_t k = 0; k < n; ++k) edges.push_back(EdgeOf(ring, k));
  for (const auto& [i, j] : OverlappingBoxPairs(edges)) {
    const bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
    if (adjacent) {
      // Consecutive edges always share a vertex; they are at fault only when
      // the ring doubles back along itself there.
      const std::size_t at = (j == i + 1) ? j : 0;
      const KPoint& before = ring[(at + n - 1) % n];
      const KPoint& after = ring[(at + 1) % n];
      if (CGAL::collinear(before, ring[at], after) &&
          !CGAL::collinear_are_ordered_along_line(before, ring[at], after)) {
        return "edges " + Str(i) + " and " + Str(j) + " overlap: the ring doubles back at vertex " + Str(at);
      }
      continue;
    }
    if (CGAL::do_intersect(edges[i], edges[j])) {
      return "edges " + Str(i) + " and " + Str(j) + " " + IntersectionKind(edges[i], edges[j]);
    }
  }
  return "";
}

// Point in ring for rings of many vertices: the crossings of the rightward
// ray from q with the ring's edges, found through an R-tree of the edges'
// boxes, so O(log n + crossings) a query instead of n (a map's free space is
// one outer ring of thousands of vertices around tens of thousands of holes:
// all of them against the whole ring was the quadratic part of validating
// it). Exact: the same orientation predicate as CGAL's bounded_side_2, the
// half-open rule on y; a q on the ring is reported as not inside.
class RingLocator {
 public:
  explicit RingLocator(const CgalRing& ring) : ring_(ring) {
    std::vector<Entry> entries;
    entries.reserve(ring.size());
    xmax_ = ring[0].x();
    for (std::size_t k = 0; k < ring.size(); ++k) {
      const KPoint& a = ring[k];
      const KPoint& b = ring[(k + 1) % ring.size()];
      xmax_ = std::max(xmax_, a.x());
      entries.emplace_back(BgBox(BgPoint(std::min(a.x(), b.x()), std::min(a.y(), b.y())),
                                 BgPoint(std::max(a.x(), b.x()), std::max(a.y(), b.y()))),
                           k);
    }
    index_ = Index(entries.begin(), entries.end());
  }
  bool StrictlyInside(const KPoint& q) const {
    found_.clear();
    index_.query(bgi::intersects(BgBox(BgPoint(q.x(), q.y()), BgPoint(std::max(xmax_, q.x()), q.y()))),
                 std::back_inserter(found_));
    bool inside = false;
    for (const auto& entry : found_) {
      const KPoint& a = ring_[entry.second];
      const KPoint& b = ring_[(entry.second + 1) % ring_.size()];
      if (a.y() == q.y() && b.y() == q.y()) {  // horizontal, on q's line: q on it is on the ring
        if (std::min(a.x(), b.x()) <= q.x() && q.x() <= std::max(a.x(), b.x())) return false;
        continue;
      }
      const bool up = a.y() <= q.y() && b.y() > q.y(), down = b.y() <= q.y() && a.y() > q.y();
      if (!up && !down) continue;
      const CGAL::Orientation o = CGAL::orientation(a, b, q);
      if (o == CGAL::COLLINEAR) return false;  // q on the edge
      if ((up && o == CGAL::LEFT_TURN) || (down && o == CGAL::RIGHT_TURN)) inside = !inside;
    }
    return inside;
  }

 private:
  using Entry = std::pair<BgBox, std::size_t>;
  using Index = bgi::rtree<Entry, bgi::rstar<16>>;
  const CgalRing& ring_;
  double xmax_ = 0;
  Index index_;
  mutable std::vector<Entry> found_;
};

// One boundary edge during validation, by input position.
struct EdgeId {
  int polygon;
  int ring;
  int index;
};

// Checks the SafeSet invariants on raw input (input vertex order, so that
// indices in messages match the file) and throws at the first violation.
class Validator {
 public:
  Validator(const std::vector<PolygonWithHoles>& polygons, const std::string& source,
            const std::vector<std::string>& labels)
      : polygons_(polygons), source_(source), labels_(labels) {}

  // Returns the rings as CGAL points, [polygon][ring] with ring 0 the outer one.
  std::vector<std::vector<CgalRing>> Run() {
    for (std::size_t p = 0; p < polygons_.size(); ++p) {
      rings_.emplace_back();
      const PolygonWithHoles& polygon = polygons_[p];
      for (std::size_t r = 0; r <= polygon.holes.size(); ++r) {
        const Ring& ring = r == 0 ? polygon.outer : polygon.holes[r - 1];
        rings_.back().push_back(CheckRing(ring, Where(p, r)));
      }
    }
    // Rings are simple now; first their boundaries must be pairwise disjoint,
    // then (Jordan) containment is decided by a single vertex per ring.
    CheckBoundariesDisjoint();
    CheckNesting();
    return std::move(rings_);
  }

 private:
  std::string Where(std::size_t polygon, std::size_t ring) const {
    return source_ + ": " + labels_[polygon] + ", " + internal::RingName(static_cast<int>(ring));
  }
  std::string WherePolygon(std::size_t polygon) const { return source_ + ": " + labels_[polygon]; }
  [[noreturn]] static void Fail(const std::string& where, const std::string& what) {
    ThrowDataError(where + ": " + what);
  }

  CgalRing CheckRing(const Ring& ring, const std::string& where) const {
    CheckFinite(ring, where);
    CheckDistinctVertices(ring, where);
    CheckNoZeroLengthEdge(ring, where);
    CgalRing cgal = ToCgal(ring);
    CheckNotCollinear(cgal, where);
    if (!CGAL::is_simple_2(cgal.begin(), cgal.end(), Kernel())) {
      const std::string why = DescribeSelfIntersection(cgal);
      Fail(where, "ring is self-intersecting" + (why.empty() ? "" : " (" + why + ")"));
    }
    return cgal;
  }

  static void CheckFinite(const Ring& ring, const std::string& where) {
    for (std::size_t k = 0; k < ring.vertices.size(); ++k) {
      if (!ring.vertices[k].allFinite()) {
        Fail(where, "vertex " + Str(k) + " has a non-finite coordinate " + internal::FormatPoint(ring.vertices[k]));
      }
    }
  }

  static void CheckDistinctVertices(const Ring& ring, const std::string& where) {
    std::vector<std::pair<double, double>> points;
    points.reserve(ring.vertices.size());
    for (const Point2& v : ring.vertices) points.emplace_back(v.x(), v.y());
    std::sort(points.begin(), points.end());
    const std::size_t distinct = static_cast<std::size_t>(std::unique(points.begin(), points.end()) - points.begin());
    if (distinct < 3) {
      Fail(where, "ring has " + Str(distinct) + " distinct vertices; at least 3 are needed");
    }
  }

  static void CheckNoZeroLengthEdge(const Ring& ring, const std::string& where) {
    const std::size_t n = ring.vertices.size();
    for (std::size_t k = 0; k < n; ++k) {
      if (ring.vertices[k] == ring.vertices[(k + 1) % n]) {
        Fail(where, "vertices " + Str(k) + " and " + Str((k + 1) % n) + " coincide (zero-length edge " + Str(k) + ")");
      }
    }
  }

  // Distinct consecutive vertices 0 and 1 span a line; a ring has non-zero
  // area iff some vertex lies off it (a simple ring, that is; the bow-tie's
  // cancelling signed area is caught as self-intersection afterwards).
  static void CheckNotCollinear(const CgalRing& ring, const std::string& where) {
    for (const KPoint& v : ring) {
      if (!CGAL::collinear(ring[0], ring[1], v)) return;
    }
    Fail(where, "ring has zero area (all vertices are collinear)");
  }

  void CheckBoundariesDisjoint() const {
    std::vector<KSegment> segments;
    std::vector<EdgeId> ids;
    for (std::size_t p = 0; p < rings_.size(); ++p) {
      for (std::size_t r = 0; r < rings_[p].size(); ++r) {
        for (std::size_t k = 0; k < rings_[p][r].size(); ++k) {
          segments.push_back(EdgeOf(rings_[p][r], k));
          ids.push_back({static_cast<int>(p), static_cast<int>(r), static_cast<int>(k)});
        }
      }
    }
    for (const auto& [i, j] : OverlappingBoxPairs(segments)) {
      const EdgeId& a = ids[i];
      const EdgeId& b = ids[j];
      if (a.polygon == b.polygon && a.ring == b.ring) continue;  // CheckRing's job
      if (CGAL::do_intersect(segments[i], segments[j])) FailRingsMeet(a, b);
    }
  }

  // `a` precedes `b` in input order; the message is about the later ring.
  [[noreturn]] void FailRingsMeet(const EdgeId& a, const EdgeId& b) const {
    const std::string meets = "its edge " + Str(b.index) + " meets edge " + Str(a.index) + " of ";
    if (a.polygon != b.polygon) {
      Fail(WherePolygon(b.polygon), "touches or overlaps " + labels_[a.polygon] + " (edge " + Str(b.index) +
                                        " of its " + internal::RingName(b.ring) + " meets edge " + Str(a.index) +
                                        " of that polygon's " + internal::RingName(a.ring) +
                                        "); polygons must be disjoint");
    }
    if (a.ring == 0) {
      Fail(Where(b.polygon, b.ring), "hole is not strictly inside the outer ring (" + meets + "the outer ring)");
    }
    Fail(Where(b.polygon, b.ring), "hole meets " + internal::RingName(a.ring) + " (" + meets +
                                       internal::RingName(a.ring) + "); holes must be disjoint");
  }

  // With disjoint boundaries, ring A is inside ring B iff A's vertex 0 is.
  // Only a ring whose box holds the vertex can contain it: an R-tree of the
  // ring boxes gives those candidates (near n log n for a map's thousands of
  // squares, where all pairs took 9.6 s for 80,000). Candidates are tested in
  // the order of the all-pairs loops, so the first failure is the same one.
  void CheckNesting() const {
    using BoxIndex = std::pair<BgBox, RingId>;
    std::vector<std::vector<CGAL::Bbox_2>> boxes(rings_.size());
    std::vector<BoxIndex> entries;
    for (std::size_t p = 0; p < rings_.size(); ++p) {
      for (std::size_t r = 0; r < rings_[p].size(); ++r) {
        const CGAL::Bbox_2 b = BboxOf(rings_[p][r]);
        boxes[p].push_back(b);
        entries.emplace_back(BgBox(BgPoint(b.xmin(), b.ymin()), BgPoint(b.xmax(), b.ymax())), RingId{p, r});
      }
    }
    const bgi::rtree<BoxIndex, bgi::rstar<16>> index(entries.begin(), entries.end());
    // The rings whose closed box holds q.
    std::vector<BoxIndex> found;
    auto rings_around = [&](const KPoint& q) -> const std::vector<BoxIndex>& {
      found.clear();
      index.query(bgi::intersects(BgPoint(q.x(), q.y())), std::back_inserter(found));
      return found;
    };
    // Rings of many vertices are located through their edges' R-tree (built
    // when first needed); small ones directly.
    constexpr std::size_t kIndexedRing = 64;
    std::vector<std::vector<std::unique_ptr<RingLocator>>> locators(rings_.size());
    for (std::size_t p = 0; p < rings_.size(); ++p) locators[p].resize(rings_[p].size());
    auto inside = [&](std::size_t p, std::size_t r, const KPoint& q) {
      if (!InBox(boxes[p][r], q)) return false;
      if (rings_[p][r].size() <= kIndexedRing) return SideOf(rings_[p][r], q) == CGAL::ON_BOUNDED_SIDE;
      if (!locators[p][r]) locators[p][r] = std::make_unique<RingLocator>(rings_[p][r]);
      return locators[p][r]->StrictlyInside(q);
    };
    for (std::size_t p = 0; p < rings_.size(); ++p) {
      const std::size_t ring_count = rings_[p].size();
      // Pairs (h, g), g < h, of holes of p where one's box holds the other's vertex 0.
      std::vector<std::pair<std::size_t, std::size_t>> pairs;
      for (std::size_t h = 1; h < ring_count; ++h)
        for (const auto& [box, id] : rings_around(rings_[p][h][0]))
          if (id.polygon == p && id.ring >= 1 && id.ring != h)
            pairs.emplace_back(std::max(h, id.ring), std::min(h, id.ring));
      std::sort(pairs.begin(), pairs.end());
      pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
      auto next = pairs.begin();
      for (std::size_t h = 1; h < ring_count; ++h) {
        if (!inside(p, 0, rings_[p][h][0])) {
          Fail(Where(p, h), "hole is not inside the outer ring (its vertex 0 " +
                                internal::FormatPoint(polygons_[p].holes[h - 1].vertices[0]) + " lies outside it)");
        }
        for (; next != pairs.end() && next->first == h; ++next) {
          const std::size_t g = next->second;
          if (inside(p, g, rings_[p][h][0]) || inside(p, h, rings_[p][g][0])) {
            Fail(Where(p, h), "hole overlaps " + internal::RingName(static_cast<int>(g)) +
                                  " (one lies inside the other); holes must be disjoint");
          }
        }
      }
    }
    // A region is the outer ring minus its holes: a polygon sitting in another
    // polygon's hole (an island) is fine. Only the holes whose boxes hold q matter.
    auto in_region = [&](std::size_t p, const KPoint& q) {
      if (!inside(p, 0, q)) return false;
      for (const auto& [box, id] : rings_around(q))
        if (id.polygon == p && id.ring >= 1 && inside(p, id.ring, q)) return false;
      return true;
    };
    // Pairs (q, p), p < q, where one's outer box holds the other's vertex 0.
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    for (std::size_t a = 0; a < rings_.size(); ++a)
      for (const auto& [box, id] : rings_around(rings_[a][0][0]))
        if (id.ring == 0 && id.polygon != a) pairs.emplace_back(std::max(a, id.polygon), std::min(a, id.polygon));
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    for (const auto& [q, p] : pairs) {
      if (in_region(p, rings_[q][0][0]) || in_region(q, rings_[p][0][0])) {
        Fail(WherePolygon(q), "overlaps " + labels_[p] + " (one lies inside the other); polygons must be disjoint");
      }
    }
  }

  const std::vector<PolygonWithHoles>& polygons_;
  const std::string& source_;
  const std::vector<std::string>& labels_;
  std::vector<std::vector<CgalRing>> rings_;
};

// Outer rings counter-clockwise, holes clockwise. Reversal keeps vertex 0 first.
void NormaliseOrientation(std::vector<PolygonWithHoles>& polygons, std::vector<std::vector<CgalRing>>& rings) {
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    for (std::size_t r = 0; r < rings[p].size(); ++r) {
      CgalRing& cgal = rings[p][r];
      const CGAL::Orientation wanted = r == 0 ? CGAL::COUNTERCLOCKWISE : CGAL::CLOCKWISE;
      if (CGAL::orientation_2(cgal.begin(), cgal.end(), Kernel()) == wanted) continue;
      std::vector<Point2>& vertices = r == 0 ? polygons[p].outer.vertices : polygons[p].holes[r - 1].vertices;
      std::reverse(vertices.begin() + 1, vertices.end());
      std::reverse(cgal.begin() + 1, cgal.end());
    }
  }
}

// The area of the rings together (outer rings counter-clockwise, holes
// clockwise after NormaliseOrientation, so holes subtract): the shoelace
// relative to each ring's vertex 0 in double when its rounding, bounded
// (with 2x slack) by (terms + 6) u times the sum of the products'
// magnitudes, is below 1e-12 of the result; otherwise exactly, in rationals.
// Thin spikes far from vertex 0 cancel: a fuzzed ring with a vertex at
// x = -6.1e201 and an area of 34 came out <= 0 in double.
double TotalArea(const std::vector<PolygonWithHoles>& polygons) {
  const auto for_each_ring = [&polygons](const auto& visit) {
    for (const PolygonWithHoles& p : polygons) {
      visit(p.outer.vertices);
      for (const Ring& h : p.holes) visit(h.vertices);
    }
  };
  double twice = 0.0, magnitude = 0.0, terms = 0.0;
  for_each_ring([&](const std::vector<Point2>& v) {
    for (std::size_t k = 1; k + 1 < v.size(); ++k) {
      const Point2 a = v[k] - v[0];
      const Point2 b = v[k + 1] - v[0];
      const double p1 = a.x() * b.y(), p2 = a.y() * b.x();
      twice += p1 - p2;
      magnitude += std::abs(p1) + std::abs(p2);
      terms += 1;
    }
  });
  const double bound = 2.0 * (terms + 6) * 0x1p-53 * magnitude;
  if (std::isfinite(magnitude) && twice > 0 && bound <= 1e-12 * twice) return 0.5 * twice;
  using Q = CGAL::Exact_rational;
  Q exact = 0;
  for_each_ring([&](const std::vector<Point2>& v) {
    const Q x0 = v[0].x(), y0 = v[0].y();
    for (std::size_t k = 1; k + 1 < v.size(); ++k) {
      const Q ax = Q(v[k].x()) - x0, ay = Q(v[k].y()) - y0;
      const Q bx = Q(v[k + 1].x()) - x0, by = Q(v[k + 1].y()) - y0;
      exact += ax * by - ay * bx;
    }
  });
  return 0.5 * CGAL::to_double(exact);
}

// Whether |p - [a, b]|^2 > r^2 evaluated in NT. For Interval_nt an undecided
// comparison throws CGAL::Uncertain_conversion_exception; for an exact NT the
// answer is exact. Only +, -, * of the inputs: the perpendicular case compares
// cross(d, w)^2 > r^2 |d|^2 instead of dividing by |d|^2 (> 0: no zero-length
// edges).
template <typename NT>
bool DistanceExceeds(const Point2& p, const Point2& a, const Point2& b, double r) {
  const NT zero(0);
  const NT dx = NT(b.x()) - NT(a.x());
  const NT dy = NT(b.y()) - NT(a.y());
  const NT wx = NT(p.x()) - NT(a.x());
  const NT wy = NT(p.y()) - NT(a.y());
  const NT r2 = NT(r) * NT(r);
  const NT t = wx * dx + wy * dy;                // projection of p onto the edge, times |d|^2
  if (t <= zero) return wx * wx + wy * wy > r2;  // nearest point is a
  const NT len2 = dx * dx + dy * dy;
  if (t >= len2) {  // nearest point is b
    const NT ux = NT(p.x()) - NT(b.x());
    const NT uy = NT(p.y()) - NT(b.y());
    return ux * ux + uy * uy > r2;
  }
  const NT cross = dx * wy - dy * wx;
  return cross * cross > r2 * len2;
}

bool DistanceExceedsExactly(const Point2& p, const Point2& a, const Point2& b, double r) {
  {
    CGAL::Interval_nt<false>::Protector protect_rounding;
    try {
      return DistanceExceeds<CGAL::Interval_nt<false>>(p, a, b, r);
    } catch (const CGAL::Uncertain_conversion_exception&) {
      // Too close to call with intervals; decide exactly below.
    }
  }
  return DistanceExceeds<CGAL::Exact_rational>(p, a, b, r);
}

// Uniform in [0, 1) from the top 53 bits: the same numbers with every standard
// library, unlike std::uniform_real_distribution.
double UnitUniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Gives up when this many consecutive candidates are rejected: the box then
// (almost) misses the wanted region, and looping forever would hide that.
constexpr int kMaxConsecutiveRejections = 1'000'000;

// what() names the caller in the error message, e.g. "corridor: SampleInside"
// (built only on failure: sampling allocates nothing but the output).
template <typename Accept, typename What>
std::vector<Point2> SampleByRejection(int count, const Box& box, std::mt19937_64& rng, const Accept& accept,
                                      const What& what) {
  DC_THROW_UNLESS(count >= 0);
  DC_THROW_UNLESS(box.lo.allFinite() && box.hi.allFinite());
  DC_THROW_UNLESS(box.lo.x() < box.hi.x() && box.lo.y() < box.hi.y());
  std::vector<Point2> samples;
  samples.reserve(static_cast<std::size_t>(count));
  const Point2 size = box.hi - box.lo;
  int rejections = 0;
  while (samples.size() < static_cast<std::size_t>(count)) {
    const double ux = UnitUniform(rng);  // x first: two statements fix the order
    const double uy = UnitUniform(rng);
    const Point2 p(box.lo.x() + size.x() * ux, box.lo.y() + size.y() * uy);
    if (accept(p)) {
      samples.push_back(p);
      rejections = 0;
    } else if (++rejections == kMaxConsecutiveRejections) {
      ThrowDataError(what() + ": no point found in " + Str(kMaxConsecutiveRejections) + " tries in the box " +
                     internal::FormatPoint(box.lo) + " - " + internal::FormatPoint(box.hi));
    }
  }
  return samples;
}

std::vector<std::string> DefaultLabels(std::size_t count) {
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < count; ++i) labels.push_back(internal::PolygonLabel(static_cast<int>(i)));
  return labels;
}

}  // namespace

struct SafeSet::Impl {
  Impl(std::vector<PolygonWithHoles> input, std::string source_name, const std::vector<std::string>& labels);

  std::string source;
  std::vector<PolygonWithHoles> polygons;
  std::vector<BoundaryEdge> edges;
  std::vector<double> lengths;  // lengths[i] = |edges[i]|
  internal::EdgeGrid grid;      // point location and distances over `edges`
  double area = 0.0;
  double perimeter = 0.0;
  Box box;
};

SafeSet::Impl::Impl(std::vector<PolygonWithHoles> input, std::string source_name,
                    const std::vector<std::string>& labels)
    : source(std::move(source_name)) {
  if (input.empty()) ThrowDataError(source + ": no polygons; a safe set needs at least one");
  DC_THROW_UNLESS(labels.size() == input.size());
  std::vector<std::vector<CgalRing>> rings = Validator(input, source, labels).Run();
  NormaliseOrientation(input, rings);
  polygons = std::move(input);

  box = Box{Point2::Constant(std::numeric_limits<double>::infinity()),
            Point2::Constant(-std::numeric_limits<double>::infinity())};
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    for (const Point2& v : polygons[p].outer.vertices) {
      box.lo = box.lo.cwiseMin(v);
      box.hi = box.hi.cwiseMax(v);
    }
    for (std::size_t r = 0; r < rings[p].size(); ++r) {
      const Ring& ring = r == 0 ? polygons[p].outer : polygons[p].holes[r - 1];
      const std::size_t n = ring.vertices.size();
      for (std::size_t k = 0; k < n; ++k) {
        const Point2& a = ring.vertices[k];
        const Point2& b = ring.vertices[(k + 1) % n];
        edges.push_back(BoundaryEdge{a, b, static_cast<int>(p), static_cast<int>(r), static_cast<int>(k)});
        lengths.push_back((b - a).norm());
        perimeter += lengths.back();
      }
    }
  }
  area = TotalArea(polygons);
  grid = internal::EdgeGrid(edges);
}

SafeSet::SafeSet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SafeSet::SafeSet(const SafeSet& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
SafeSet& SafeSet::operator=(const SafeSet& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
SafeSet::SafeSet(SafeSet&&) noexcept = default;
SafeSet& SafeSet::operator=(SafeSet&&) noexcept = default;
SafeSet::~SafeSet() = default;

SafeSet SafeSet::FromPolygons(std::vector<PolygonWithHoles> polygons, const std::string& source) {
  // Programmatic rings are implicitly closed; tolerate an explicit closing vertex.
  auto drop_closing_vertex = [](Ring& ring) {
    if (ring.vertices.size() >= 2 && ring.vertices.front() == ring.vertices.back()) {
      ring.vertices.pop_back();
    }
  };
  for (PolygonWithHoles& polygon : polygons) {
    drop_closing_vertex(polygon.outer);
    for (Ring& hole : polygon.holes) drop_closing_vertex(hole);
  }
  const std::vector<std::string> labels = DefaultLabels(polygons.size());
  return SafeSet(std::make_unique<Impl>(std::move(polygons), source, labels));
}

SafeSet SafeSet::ParseWkt(const std::string& text, const std::string& source) {
  internal::ParsedPolygons parsed = internal::ParseWktPolygons(text, source);
  return SafeSet(std::make_unique<Impl>(std::move(parsed.polygons), source, parsed.labels));
}

SafeSet SafeSet::ParseGeoJson(const std::string& text, const std::string& source) {
  internal::ParsedPolygons parsed = internal::ParseGeoJsonPolygons(text, source);
  return SafeSet(std::make_unique<Impl>(std::move(parsed.polygons), source, parsed.labels));
}

SafeSet SafeSet::Corridor() {
  Ring outer;
  outer.vertices = {{-8, -8}, {-2, -8}, {-2, 0}, {-4, 0}, {-4, -4}, {-6, -4}, {-6, 4}, {6, 4},
                    {6, -4},  {4, -4},  {4, 0},  {2, 0},  {2, -8},  {8, -8},  {8, 8},  {-8, 8}};
  return FromPolygons({PolygonWithHoles{outer, {}}}, "corridor");
}

const std::vector<PolygonWithHoles>& SafeSet::polygons() const { return impl_->polygons; }
const std::string& SafeSet::source() const { return impl_->source; }
std::vector<BoundaryEdge> SafeSet::BoundaryEdges() const { return impl_->edges; }

Location SafeSet::Locate(const Point2& p) const {
  // A point that is not finite (g^{-1} of a huge model overflowed, in a
  // figure or a sampled check) is in no set; proofs check finiteness first.
  if (!p.allFinite()) return Location::kOutside;
  return impl_->grid.Locate(impl_->edges, p);
}

double SafeSet::DistanceToBoundary(const Point2& p) const {
  if (!p.allFinite()) return std::numeric_limits<double>::infinity();
  return impl_->grid.Distance(impl_->edges, p);
}

bool SafeSet::DiskInInterior(const Point2& center, double radius) const {
  DC_THROW_UNLESS(center.allFinite() && std::isfinite(radius) && radius >= 0.0);
  // The interior is open and the disk connected: the disk lies inside iff its
  // centre does and no boundary edge comes within `radius` (closed disk). The
  // grid names every edge that can; each is decided exactly.
  if (Locate(center) != Location::kInside) return false;
  for (const uint32_t i : impl_->grid.EdgesNear(center, radius)) {
    const BoundaryEdge& e = impl_->edges[i];
    if (!DistanceExceedsExactly(center, e.a, e.b, radius)) return false;
  }
  return true;
}

double SafeSet::Area() const { return impl_->area; }
Box SafeSet::BoundingBox() const { return impl_->box; }
double SafeSet::Perimeter() const { return impl_->perimeter; }

std::vector<Point2> SafeSet::SampleInside(int count, const Box& box, std::mt19937_64& rng) const {
  return SampleByRejection(
      count, box, rng, [this](const Point2& p) { return Locate(p) == Location::kInside; },
      [this] { return impl_->source + ": SampleInside"; });
}

std::vector<Point2> SafeSet::SampleOutside(int count, const Box& box, std::mt19937_64& rng) const {
  return SampleByRejection(
      count, box, rng, [this](const Point2& p) { return Locate(p) == Location::kOutside; },
      [this] { return impl_->source + ": SampleOutside"; });
}

std::vector<Point2> SafeSet::SampleBoundary(int count) const {
  DC_THROW_UNLESS(count >= 0);
  std::vector<Point2> samples;
  samples.reserve(static_cast<std::size_t>(count));
  const std::vector<BoundaryEdge>& edges = impl_->edges;
  const std::vector<double>& lengths = impl_->lengths;
  const double step = impl_->perimeter / std::max(count, 1);
  // Sample k sits at arc length k * step along the rings in BoundaryEdges()
  // order; one forward walk over the edges serves all samples.
  std::size_t e = 0;
  double edge_start = 0.0;  // arc length at edges[e].a
  for (int k = 0; k < count; ++k) {
    const double s = k * step;
    while (e + 1 < edges.size() && edge_start + lengths[e] <= s) edge_start += lengths[e++];
    const double t = std::clamp((s - edge_start) / lengths[e], 0.0, 1.0);
    samples.push_back(edges[e].a + t * (edges[e].b - edges[e].a));
  }
  return samples;
}

}  // namespace diffeocert::geometry

namespace diffeocert::geometry {

double PolygonArea(const std::vector<Point2>& ring) {
  std::vector<KPoint> pts;
  pts.reserve(ring.size());
  for (const auto& p : ring) pts.emplace_back(p.x(), p.y());
  return CGAL::to_double(CGAL::polygon_area_2(pts.begin(), pts.end(), Kernel()));
}

bool IsSimplePolygon(const std::vector<Point2>& ring) {
  std::vector<KPoint> pts;
  pts.reserve(ring.size());
  for (const auto& p : ring) pts.emplace_back(p.x(), p.y());
  return pts.size() >= 3 && CGAL::is_simple_2(pts.begin(), pts.end(), Kernel());
}

}  // namespace diffeocert::geometry
