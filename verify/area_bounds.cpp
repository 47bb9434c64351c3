#include <diffeocert/verify/area_bounds.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

// One step below / above a round-to-nearest result: x -+ |x| 2^-52 is at
// least one ulp of x away (half an ulp is the most rounding moves), and
// the smallest subnormal covers results that underflowed.
double Dn(double x) { return x - std::abs(x) * 0x1p-52 - 0x1p-1074; }
double Upw(double x) { return x + std::abs(x) * 0x1p-52 + 0x1p-1074; }

// A NaN end (an overflow's inf - inf, 0 * inf) poisons the whole interval:
// min/max, comparisons and clamps would otherwise drop it and leave a finite,
// wrong interval (an overflowing discriminant read as "misses the disk").
// Every operation keeps a NaN end NaN, and the callers refuse a non-finite result.
struct Iv {
  double lo, hi;
};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
bool HasNaN(Iv a) { return std::isnan(a.lo) || std::isnan(a.hi); }
Iv Exact(double x) { return {x, x}; }
Iv operator+(Iv a, Iv b) { return {Dn(a.lo + b.lo), Upw(a.hi + b.hi)}; }
Iv operator-(Iv a, Iv b) { return {Dn(a.lo - b.hi), Upw(a.hi - b.lo)}; }
Iv operator-(Iv a) { return {-a.hi, -a.lo}; }
Iv Hull(const double (&p)[4]) {
  for (double x : p)
    if (std::isnan(x)) return {kNaN, kNaN};
  return {Dn(*std::min_element(p, p + 4)), Upw(*std::max_element(p, p + 4))};
}
Iv operator*(Iv a, Iv b) { return Hull({a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi}); }
bool Positive(Iv a) { return a.lo > 0; }
// b must not contain 0.
Iv operator/(Iv a, Iv b) { return Hull({a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi}); }
Iv Sqr(Iv a) {
  if (HasNaN(a)) return {kNaN, kNaN};
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.lo >= 0) return {Dn(l), Upw(h)};
  if (a.hi <= 0) return {Dn(h), Upw(l)};
  return {0, Upw(std::max(l, h))};
}
Iv Sqrt(Iv a) {
  if (HasNaN(a)) return {kNaN, kNaN};
  return {std::max(0.0, Dn(std::sqrt(std::max(a.lo, 0.0)))), Upw(std::sqrt(std::max(a.hi, 0.0)))};
}
Iv Atan(Iv a) { return {Dn(Dn(Dn(std::atan(a.lo)))), Upw(Upw(Upw(std::atan(a.hi))))}; }
Iv Clamp01(Iv a) { return HasNaN(a) ? Iv{kNaN, kNaN} : Iv{std::clamp(a.lo, 0.0, 1.0), std::clamp(a.hi, 0.0, 1.0)}; }
Iv Max0(Iv a) { return HasNaN(a) ? Iv{kNaN, kNaN} : Iv{std::max(a.lo, 0.0), std::max(a.hi, 0.0)}; }
const Iv kPi = {Dn(M_PI), Upw(M_PI)};

// Signed angle from u to v (|angle| < pi) given their cross and dot products
// and lengths: 2 atan(cross / (|u| |v| + dot)), the half-angle formula, which
// is monotone in its ratio and needs no quadrant. Nothing if the denominator
// may vanish (u or v near the origin, or the angle near pi).
std::optional<Iv> Angle(Iv cross, Iv dot, Iv norm_u, Iv norm_v) {
  const Iv den = norm_u * norm_v + dot;
  if (!Positive(den)) return std::nullopt;
  return Exact(2) * Atan(cross / den);
}

// Signed area of (triangle 0, p, q) ∩ disk(0, rho), p, q exact: along the
// segment p + t d (d = q - p) the disk holds t in [t1, t2]; before t1 and
// after t2 the segment is outside, so those cones are circular sectors, and
// between them the triangle (0, x(t1), x(t2)) lies in the disk. With t1, t2
// clamped to [0, 1] the one formula covers every case (no intersection:
// t1 = t2, the sectors' angles add to the whole cone's). Products are written
// in p, d and t to keep the intervals narrow: x(t) x x(s) = (s - t) (p x d).
std::optional<Iv> TriangleDiskArea(const Eigen::Vector2d& p, const Eigen::Vector2d& q, Iv rho2) {
  // A degenerate triangle (the centre on a vertex, or on the line of an edge:
  // exact predicate) has no area, and its angles (0 or pi) have no half-angle;
  // near-degenerate ones are bounded by their own area below.
  if (geometry::Orientation(Eigen::Vector2d::Zero(), p, q) == 0) return Exact(0);
  const Iv dx = Exact(q.x()) - Exact(p.x()), dy = Exact(q.y()) - Exact(p.y());
  const Iv a = Sqr(dx) + Sqr(dy);
  if (!Positive(a)) return std::nullopt;
  const Iv px = Exact(p.x()), py = Exact(p.y());
  const Iv pp = Sqr(px) + Sqr(py);
  const Iv b = px * dx + py * dy;    // p . d
  const Iv pxd = px * dy - py * dx;  // p x d
  const Iv disc = Sqr(b) - a * (pp - rho2);
  const Iv s = Sqrt(Max0(disc)) / a, t0 = -b / a;
  const Iv t1 = Clamp01(t0 - s), t2 = Clamp01(t0 + s);
  const Iv np = Sqrt(pp);
  // Sector from p to x(t1): cross t1 (p x d), dot |p|^2 + t1 b, |x(t1)|^2 = |p|^2 + 2 t1 b + t1^2 a.
  const Iv n1 = Sqrt(Max0(pp + Exact(2) * t1 * b + Sqr(t1) * a));
  const auto th1 = Angle(t1 * pxd, pp + t1 * b, np, n1);
  // Sector from x(t2) to q: cross (1 - t2) (p x d), dot |p|^2 + (1 + t2) b + t2 a.
  const Iv n2 = Sqrt(Max0(pp + Exact(2) * t2 * b + Sqr(t2) * a));
  const Iv nq = Sqrt(Sqr(Exact(q.x())) + Sqr(Exact(q.y())));
  const auto th2 = Angle((Exact(1) - t2) * pxd, pp + (Exact(1) + t2) * b + t2 * a, n2, nq);
  const Iv half = Exact(0.5);
  if (!th1 || !th2) {
    // A vertex within rounding of the centre, or an angle near pi (the centre
    // near the edge between p and q): the triangle is a sliver, and its part
    // in the disk has a signed area between 0 and the whole one's, (p x q) / 2.
    const Iv t = half * (px * Exact(q.y()) - py * Exact(q.x()));
    if (HasNaN(t)) return std::nullopt;
    return Iv{std::min(0.0, t.lo), std::max(0.0, t.hi)};
  }
  return half * rho2 * (*th1 + *th2) + half * (t2 - t1) * pxd;
}

Iv Perimeter(const std::vector<Eigen::Vector2d>& v) {
  Iv s = Exact(0);
  const size_t n = v.size();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& a = v[k];
    const Eigen::Vector2d& b = v[(k + 1) % n];
    s = s + Sqrt(Sqr(Exact(b.x()) - Exact(a.x())) + Sqr(Exact(b.y()) - Exact(a.y())));
  }
  return s;
}

Iv ShoelaceArea(const std::vector<Eigen::Vector2d>& v) {
  const size_t n = v.size();
  if (n < 3) return Exact(0);
  // About the first vertex: the terms stay of the size of the polygon.
  Iv s = Exact(0);
  const Iv ox = Exact(v[0].x()), oy = Exact(v[0].y());
  for (size_t k = 1; k + 1 < n; ++k) {
    const Iv ax = Exact(v[k].x()) - ox, ay = Exact(v[k].y()) - oy;
    const Iv bx = Exact(v[k + 1].x()) - ox, by = Exact(v[k + 1].y()) - oy;
    s = s + (ax * by - ay * bx);
  }
  return Exact(0.5) * s;
}

}  // namespace

AreaInterval ProvedRingArea(const std::vector<Eigen::Vector2d>& ring) {
  const Iv a = ShoelaceArea(ring);
  return {a.lo, a.hi};
}

AreaInterval ProvedConvexArea(const std::vector<Eigen::Vector2d>& ccw) {
  const Iv a = ShoelaceArea(ccw);
  return {std::max(0.0, a.lo), std::max(0.0, a.hi)};
}

double InflatedConvexAreaUpper(const std::vector<Eigen::Vector2d>& ccw, double inflation) {
  const Iv r = Exact(inflation);
  // A segment's (two points) perimeter counts both sides, as the cyclic sum does.
  const Iv a = Exact(ProvedConvexArea(ccw).hi) + Perimeter(ccw) * r + kPi * Sqr(r);
  return a.hi;
}

EllipseCellImage::EllipseCellImage(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Matrix2d& A,
                                   const Eigen::Vector2d& c, const Eigen::Vector2d& x0, const Eigen::Vector2d& center) {
  const size_t n = ccw.size();
  degenerate_ = n < 3;
  if (degenerate_) return;
  const Iv det = Exact(A(0, 0)) * Exact(A(1, 1)) - Exact(A(0, 1)) * Exact(A(1, 0));
  if (!(det.lo > 0 || det.hi < 0)) return;
  const Iv abs_det = det.lo > 0 ? det : -det;
  // Images w_k of the vertices, within delta of the exact T(v_k) = c + A (v_k - x0) - center
  // (six roundings on each entry's terms; the norms' own rounding is inside the margin).
  w_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    w_[k] = (c + A * (ccw[k] - x0)) - center;
    delta_ =
        std::max(delta_, Gamma(8) * (c.norm() + A.norm() * (ccw[k].norm() + x0.norm()) + center.norm() + w_[k].norm()));
  }
  delta_ = RoundUp(delta_);
  if (det.hi < 0) std::reverse(w_.begin(), w_.end());  // T reverses orientation
  // Strictly convex and wound once: every turn a left turn, and the fan from
  // w_0 turns left at every step (the angles seen from w_0 then increase
  // inside its interior angle, < pi): a locally convex polygon could
  // otherwise wind twice, which noise can make of a cell of the rounding's size.
  for (size_t k = 0; k < n; ++k)
    if (geometry::Orientation(w_[k], w_[(k + 1) % n], w_[(k + 2) % n]) <= 0) return;
  for (size_t k = 1; k + 1 < n; ++k)
    if (geometry::Orientation(w_[0], w_[k], w_[k + 1]) <= 0) return;
  const Iv per = Perimeter(w_);
  abs_det_ = {abs_det.lo, abs_det.hi};
  perimeter_ = {per.lo, per.hi};
  usable_ = true;
}

std::optional<AreaInterval> EllipseCellImage::Area(double rho) const {
  if (std::isnan(rho)) return std::nullopt;                  // e.g. a NaN error bound: nothing is proved
  if (degenerate_ || !(rho > 0)) return AreaInterval{0, 0};  // a point, a segment or an empty disk has no area
  if (!usable_) return std::nullopt;
  // Fan from the disk's centre: sum of (triangle 0, w_k, w_k+1) ∩ disk.
  const size_t n = w_.size();
  const Iv rho2 = Sqr(Exact(rho));
  Iv fan = Exact(0);
  for (size_t k = 0; k < n; ++k) {
    const auto f = TriangleDiskArea(w_[k], w_[(k + 1) % n], rho2);
    if (!f) return std::nullopt;
    fan = fan + *f;
  }
  // W = conv(w) and T(P) are within delta of each other (Hausdorff), both
  // convex: |area(T(P) ∩ D) - area(W ∩ D)| is at most the area of a delta
  // band around one of them, perimeter * delta + pi delta^2, where
  // perimeter(T(P)) <= perimeter(W) + 2 pi delta.
  const Iv d = Exact(delta_), per = {perimeter_.lo, perimeter_.hi};
  const Iv band_lo = (per + Exact(2) * kPi * d) * d + kPi * Sqr(d);
  const Iv band_hi = per * d + kPi * Sqr(d);
  const Iv z_lo = fan - band_lo, z_hi = fan + band_hi;
  // x-space: T is affine with Jacobian A.
  const Iv abs_det = {abs_det_.lo, abs_det_.hi};
  const Iv x_lo = Max0(z_lo) / abs_det, x_hi = Max0(z_hi) / abs_det;
  // An overflow or a NaN (which min/max would silently drop) proves nothing.
  if (!(std::isfinite(x_lo.lo) && std::isfinite(x_lo.hi) && std::isfinite(x_hi.lo) && std::isfinite(x_hi.hi) &&
        x_lo.lo <= x_hi.hi))
    return std::nullopt;
  return AreaInterval{x_lo.lo, x_hi.hi};
}

std::optional<AreaInterval> ProvedEllipseCellArea(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Matrix2d& A,
                                                  const Eigen::Vector2d& c, const Eigen::Vector2d& x0,
                                                  const Eigen::Vector2d& center, double rho) {
  return EllipseCellImage(ccw, A, c, x0, center).Area(rho);
}

AreaInterval ProvedSafeSetArea(const geometry::SafeSet& safe_set) {
  Iv s = Exact(0);
  for (const auto& poly : safe_set.polygons()) {
    s = s + ShoelaceArea(poly.outer.vertices);                                // counter-clockwise: positive
    for (const auto& hole : poly.holes) s = s + ShoelaceArea(hole.vertices);  // clockwise: negative
  }
  return {s.lo, s.hi};
}

namespace {
ProvedCoverage Finish(Iv area_world, AreaInterval safe_world) {
  ProvedCoverage out;
  if (HasNaN(area_world) || std::isnan(safe_world.lo) || std::isnan(safe_world.hi)) {
    out.area_upper = std::numeric_limits<double>::infinity();  // nothing proved: [0, 1]
    out.upper = 1;
    return out;
  }
  const Iv a = Max0(area_world);
  out.area_lower = a.lo;
  out.area_upper = a.hi;
  if (!(safe_world.lo > 0)) {
    out.upper = 1;
    return out;
  }
  const Iv cov = a / Iv{safe_world.lo, safe_world.hi};
  out.lower = std::clamp(cov.lo, 0.0, 1.0);
  out.upper = std::min(1.0, cov.hi);  // X' ⊂ X_safe
  return out;
}
Iv AbsScaleProduct(const Eigen::Vector2d& scale) { return Exact(std::abs(scale.x())) * Exact(std::abs(scale.y())); }
}  // namespace

ProvedCoverage CoverageFromCellSums(AreaInterval domain_world, double x_prime_model_upper, double outside_model_upper,
                                    const Eigen::Vector2d& scale, AreaInterval safe_world) {
  const Iv j = AbsScaleProduct(scale);
  if (!Positive(j) || !std::isfinite(x_prime_model_upper) || !std::isfinite(outside_model_upper))
    return Finish(Iv{0, std::numeric_limits<double>::infinity()}, safe_world);
  const Iv outside = Iv{0, outside_model_upper} / j, inside = Iv{0, x_prime_model_upper} / j;
  const double lower = (Exact(domain_world.lo) - Exact(outside.hi)).lo;
  return Finish(Iv{lower, inside.hi}, safe_world);
}

ProvedCoverage CoverageOfAreaPreservingMap(double radius, const Eigen::Vector2d& scale, AreaInterval safe_world) {
  const Iv j = AbsScaleProduct(scale);
  if (!Positive(j)) return Finish(Iv{0, std::numeric_limits<double>::infinity()}, safe_world);
  return Finish(kPi * Sqr(Exact(radius)) / j, safe_world);
}

ProvedCoverage SphereWorldCoverage(const ProvedCoverage& ball, const std::vector<ProvedCoverage>& disks,
                                   AreaInterval safe_world) {
  Iv area = {ball.area_lower, ball.area_upper};
  for (const ProvedCoverage& d : disks) area = area - Iv{d.area_lower, d.area_upper};
  if (!std::isfinite(area.lo) || !std::isfinite(area.hi))  // an unbounded part: nothing proved
    return Finish(Iv{0, std::numeric_limits<double>::infinity()}, safe_world);
  return Finish(area, safe_world);
}

}  // namespace diffeocert::verify
