// Proved bounds of areas, floating-point rounding included, for the certified
// coverage area(X') / area(X_safe) that the region enumeration sums
// (verify/region_enumeration.h): polygons by the shoelace formula, and the
// part of a convex cell that an affine map sends into a disk, by the exact
// formula (triangles and circular sectors) evaluated in interval arithmetic.
//
// Intervals round to nearest and then step each end outward by at least one
// ulp (an IEEE-754 operation errs by at most half an ulp); atan, which glibc
// does not round correctly, by three ulps (glibc's documented maximum error
// for atan on x86-64 is one ulp).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::verify {

// A closed interval [lo, hi] that contains the exact value.
struct AreaInterval {
  double lo = 0, hi = 0;
};

// Signed area of the closed polyline `ring` (counter-clockwise positive).
AreaInterval ProvedRingArea(const std::vector<Eigen::Vector2d>& ring);

// conv(ccw) for strictly convex counter-clockwise vertices (1 or 2 points:
// area 0): its area, and an upper bound of the area of conv(ccw) ⊕ B(inflation)
// (Steiner: area + perimeter * inflation + pi * inflation^2).
AreaInterval ProvedConvexArea(const std::vector<Eigen::Vector2d>& ccw);
double InflatedConvexAreaUpper(const std::vector<Eigen::Vector2d>& ccw, double inflation);

// The areas of {x in conv(ccw) : |c + A (x - x0) - center| <= rho}, the
// affine map T taken with the exact double coefficients given: the cell's
// image is formed and checked once, for any number of radii. Nothing (no
// bound) when A is numerically singular, the images of the vertices are not
// provably in convex position, or an angle is undecidable; the caller then
// uses the trivial bounds.
class EllipseCellImage {
 public:
  EllipseCellImage(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Matrix2d& A, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& x0, const Eigen::Vector2d& center);
  std::optional<AreaInterval> Area(double rho) const;

 private:
  bool degenerate_ = false;           // 1 or 2 vertices: no area
  bool usable_ = false;               // A regular and the image convex, wound once
  std::vector<Eigen::Vector2d> w_;    // the vertices' images T(v_k) as computed, counter-clockwise
  double delta_ = 0;                  // |w_k - T(v_k)| <= delta_ (exact T)
  AreaInterval abs_det_, perimeter_;  // |det A|, perimeter of conv(w_)
};
std::optional<AreaInterval> ProvedEllipseCellArea(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Matrix2d& A,
                                                  const Eigen::Vector2d& c, const Eigen::Vector2d& x0,
                                                  const Eigen::Vector2d& center, double rho);

// area(X_safe), world units (outer rings minus holes).
AreaInterval ProvedSafeSetArea(const geometry::SafeSet& safe_set);

// Proved coverage of a certified X' (X' ⊂ X_safe), world units.
struct ProvedCoverage {
  double lower = 0, upper = 0;            // area(X') / area(X_safe)
  double area_lower = 0, area_upper = 0;  // area(X')
};

// From the region enumeration's sums (model units, RegionEnumerationResult::
// x_prime_area_upper and outside_area_upper) over a domain D ⊇ X' whose world
// area is `domain_world`: area(X') = area(D) - area(D \ X'). `scale`: the
// normalisation's per-axis scales (model area = |s_1 s_2| world area).
ProvedCoverage CoverageFromCellSums(AreaInterval domain_world, double x_prime_model_upper, double outside_model_upper,
                                    const Eigen::Vector2d& scale, AreaInterval safe_world);

// An area-preserving map (det G = 1 everywhere: the shear map):
// area(X') = pi r^2 in model units.
ProvedCoverage CoverageOfAreaPreservingMap(double radius, const Eigen::Vector2d& scale, AreaInterval safe_world);

// A sphere world's X' = g^{-1}(Z), Z = B(c_0, R) minus the disks D_i:
// `ball` brackets area(g^{-1}(B) ∩ H) and disks[i] area(g^{-1}(D_i) ∩ H)
// (world units, the same domain H ⊇ X', e.g. conv(X_safe)). The disks are
// pairwise disjoint and inside B (certified), so their preimages are disjoint
// subsets of g^{-1}(B) (g is a bijection), and X' ∩ H = X' gives
// area(X') = area(g^{-1}(B) ∩ H) - sum_i area(g^{-1}(D_i) ∩ H) (the circles'
// preimages have no area): lower = ball.lower - sum upper_i, upper =
// ball.upper - sum lower_i, outward, then / area(X_safe) as for a ball.
ProvedCoverage SphereWorldCoverage(const ProvedCoverage& ball, const std::vector<ProvedCoverage>& disks,
                                   AreaInterval safe_world);

}  // namespace diffeocert::verify
