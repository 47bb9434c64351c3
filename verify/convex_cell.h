// Convex cells that cover their exact counterparts, for proofs over regions
// of the input plane (verify/region_enumeration.h).
//
// A ConvexCell stands for an exact set E with  E ⊂ conv(vertices) ⊕ B(inflation):
// splitting a cell by a line computes the new vertices in floating point, and
// the children's inflation absorbs that rounding, so that the union of the
// children (inflated) always covers the parent (inflated). Nothing is lost
// between cells, whatever the rounding: the property every bound over cells
// rests on. Decisions (which side a vertex is on, convexity) use proved error
// bounds or exact predicates (geometry/predicates.h).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

namespace diffeocert::verify {

struct ConvexCell {
  std::vector<Eigen::Vector2d> vertices;  // counter-clockwise, strictly convex (1 or 2 points when degenerate)
  double inflation = 0;                   // >= 0
};

// f(x) = value + gradient . (x - origin), exact double coefficients.
struct AffineFunction2 {
  double value = 0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
};

// f at a point with a bound on the rounding of its evaluation.
struct Evaluated {
  double value = 0;
  double error = 0;  // |f(x) - value| <= error
};
Evaluated Evaluate(const AffineFunction2& f, const Eigen::Vector2d& x);

// Rigorous range of f over conv(vertices) ⊕ B(inflation): lo <= f <= hi there.
std::pair<double, double> RangeOver(const AffineFunction2& f, const ConvexCell& cell);

// Upper bound of |x - origin| over the inflated cell.
double RadiusAbout(const ConvexCell& cell, const Eigen::Vector2d& origin);

// The two sides of a cell cut by the line f = 0. Together (inflated) they
// cover the inflated parent; each side is empty only when f provably has the
// other sign on the whole parent polygon.
struct CellSplit {
  std::optional<ConvexCell> nonnegative;  // stands for parent ∩ {f >= 0}
  std::optional<ConvexCell> nonpositive;  // stands for parent ∩ {f <= 0}
};
CellSplit SplitCell(const ConvexCell& cell, const AffineFunction2& f);

// Sound test: returns false only when no point x of the inflated cell has
// f_i(x) <= t_i for every constraint i (proved with a convex combination of
// the constraints that is positive on the whole cell: LP duality). Meant for
// two or three constraints (by Helly's theorem in the plane, sets of any size
// are refuted by their pairs and triples together with the cell).
bool JointlyFeasible(const ConvexCell& cell, const std::vector<std::pair<AffineFunction2, double>>& constraints);
bool JointlyFeasible(const ConvexCell& cell, const std::pair<AffineFunction2, double>* constraints, size_t k);

// The cell's vertices put in strictly convex counter-clockwise position
// without shrinking their convex hull (exact predicates).
std::vector<Eigen::Vector2d> ConvexPosition(std::vector<Eigen::Vector2d> vertices);

}  // namespace diffeocert::verify
