// The state of one cell while the region enumeration pushes it through the
// network, and what every step reads (the context): internal to region_enumeration*.
//
// A cell's layer input is the affine form c + A (x - x0) with a proved error;
// its layers' Jacobians on the cell's baseline pattern carry proved errors;
// units whose sign the bounds leave open are kept as *ambiguous* (the flip
// sets bound the patterns they allow: verify/flip_sets_internal.h).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/region_enumeration.h>
#include <diffeocert/verify/rounding.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert::verify::regions {

constexpr double u = kUnitRoundoff;
constexpr double kInf = std::numeric_limits<double>::infinity();
using Ld = long double;
using Mat2L = Eigen::Matrix<Ld, 2, 2>;

inline double Up(double x, int ops = 4) { return RoundUp(x, ops); }

// A value with a bound on its distance to the exact one (tiny interval arithmetic
// for the rank-one flip corrections).
struct Approx2 {
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  double e = 0;  // ||exact - m||_F
};

// One layer of one region: its Jacobian on the region's baseline pattern.
struct LayerJacobian {
  Eigen::Matrix2d J = Eigen::Matrix2d::Identity();
  double error = 0;  // ||J_exact - J||_F
  bool mon = false;
  int layer = 0;
};

// A unit whose exact sign on the region is not decided by the error bounds.
struct Ambiguous {
  int layer = 0, sublayer = 0, unit = 0;              // unit: row of the layer's hidden vector
  bool on = false;                                    // the baseline the region's forms use
  Eigen::RowVector2d r = Eigen::RowVector2d::Zero();  // d pre / d layer input (baseline)
  double r_error = 0;
  Eigen::Vector2d s = Eigen::Vector2d::Zero();  // layer output response to z_unit += 1 (baseline)
  double s_error = 0;
  int cross_begin = 0, cross_end = 0;  // its terms in Region::cross
  AffineFunction2 form;                // the pre-activation as a function of x (model)
  double tolerance = 0;                // |pre_exact - form| <= tolerance on the region
  bool pruned = false;                 // decided on a later, smaller cell
  // The impulse column while its layer is processed.
  int column = -1;
  double et_z = 0, et_z_sq = 0;  // errors of its hidden entries
};

struct Region {
  ConvexCell cell;
  double R = 0;  // |x - x0| <= R on the inflated cell
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  double error = 0;  // |exact layer input - (c + A (x - x0))| <= error on the cell
  std::vector<LayerJacobian> layers;
  std::vector<Ambiguous> ambiguous;
  // d pre(to) / d z(from) for ambiguous units `to` and earlier-sublayer units
  // `from` of the same layer (indices into `ambiguous`), with errors: one
  // flat list, so that copying a region allocates once.
  struct Cross {
    int from;
    double c, error;
  };
  std::vector<Cross> cross;
  // Inside a monotone layer (see ApplyMon).
  int columns = 3;  // value, e1, e2, impulses...
  double ec_u = 0, el_u = 0;
  double ec_z = 0, ev_z = 0, el_z = 0;
  double e_z_sq = 0, el_z_sq = 0;
};

// What the steps of one tile read: the network, its weights' error bounds,
// the ball B(center, radius) of X', the options and the sampling hints.
struct EnumerationContext {
  const BiLipNet* net = nullptr;
  const WeightErrorBounds* w = nullptr;
  Eigen::Vector2d x0;  // forms are written about this point (per tile)
  Eigen::Vector2d center;
  double radius = 0;
  RegionEnumerationOptions options;
  // Thresholds from a sampling pre-pass: a flip set is bounded precisely only
  // when its cheap bound could reach these.
  double sigma_max_hint = 0, sigma_min_hint = kInf, sigma_max_hull_hint = 0, velocity_hint = 0;
};

// Keeps the `n` best records by `key` (larger is better).
// (Insertion, not std::stable_sort: its temporary buffer ignores the
// over-alignment of Eigen's fixed-size members.)
template <typename Key>
void KeepBest(std::vector<RegionRecord>* list, const RegionRecord& r, int n, Key key) {
  size_t pos = list->size();
  while (pos > 0 && key(r) > key((*list)[pos - 1])) --pos;
  if (static_cast<int>(pos) >= n) return;
  list->insert(list->begin() + static_cast<std::ptrdiff_t>(pos), r);
  if (static_cast<int>(list->size()) > n) list->pop_back();
}

}  // namespace diffeocert::verify::regions
