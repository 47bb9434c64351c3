// Exact restriction of a relu BiLipNet to a line segment, with rigorous
// floating-point error bounds.
//
// On x(t) = a + t (b - a), t in [t_lo, t_hi], g is continuous piecewise
// linear. The sweep pushes affine forms  v(t) = c + (t - t_mid) l  (one per
// sub-interval) through the layers; where a hidden unit changes sign inside a
// sub-interval, the sub-interval is split at the root, so every final piece is
// (up to rounding) one linear piece of g. Each piece carries a bound `error`
// with  |g_exact(x(t)) - (c + (t - t_mid) l)| <= error  for all t in the
// piece, where g_exact is the map of the raw parameters in exact arithmetic:
// it accounts for the rounding of every product and sum (gamma_n bounds), the
// rounding of the effective weights (verify/weight_error.h), and the
// deviation of units whose sign change is below the relaxation tolerance.
// Pieces cover [t_lo, t_hi] (they overlap by a few ulps).
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert::verify {

struct SegmentPiece {
  double t_mid = 0;  // centre of the piece in the edge parameter t
  double h = 0;      // half-width: the piece is [t_mid - h, t_mid + h]
  Eigen::Vector2d c, l;
  double error = 0;
  // >= 0 when the sweep stopped following the piece (SweepOptions::cutoff):
  // a lower bound of |g_exact(x(t)) - center| over it, above the cutoff's
  // threshold; c, l and error then describe nothing.
  double cut_lower = -1;
  bool cut() const { return cut_lower >= 0; }
};

// What lets a sweep stop following a piece that cannot hold the minimum
// distance to `center`. Every exact layer expands distances by at least its
// mu (|f(a) - f(b)| >= mu_k |a - b|: a monotone layer is mu_k-strongly
// monotone, an orthogonal one keeps distances), so at the input y_k of
// monotone layer k, for an anchor x_a with |g_exact(x_a) - center| <= delta,
//   |g(x) - center| >= mu_rest_k |y_k(x) - y_k(x_a)| - delta,
// mu_rest_k <= prod_{j >= k} mu_j. A piece whose bound, with both rounding
// errors taken off the distance, exceeds `threshold` is reported with that
// bound and followed no further. The anchor is a computed preimage of the
// centre (the closer, the more is cut); any anchor gives true bounds.
struct SweepCutoff {
  std::vector<Eigen::Vector2d> anchor;  // per monotone layer k: y_k(x_a) as computed
  std::vector<double> anchor_error;     // |y_k,exact(x_a) - anchor[k]| <= anchor_error[k]
  std::vector<double> mu_rest;          // <= prod_{j >= k} mu_j of the exact layers
  double delta = 0;                     // |g_exact(x_a) - center| <= delta
  double threshold = 0;                 // cut a piece whose lower bound is above it
};

struct SweepOptions {
  // A sign change whose relu deviation is below this share of the
  // sub-interval's pre-activation scale is bounded instead of split.
  double relax_tolerance = 1e-13;
  // Also bound each piece's error by propagating every layer's own rounding
  // through the *product* of the later layers' Jacobians on the piece's relu
  // pattern, |e_out| <= sum_k ||J_D ... J_{k+1}|| delta_k, wherever those
  // layers keep every unit's sign on the (structurally bounded) error tube;
  // through nu_k where they do not. Products of Jacobians are far smaller
  // than the products of the layers' Lipschitz constants. Costs two tangent
  // columns per piece: meant for the few pieces that decide the minimum.
  bool jacobian_products = false;
  // Form the 128-wide products (C_j z, V z) with error-free split GEMMs
  // (src/accurate_product.h): their rounding bounds drop from gamma_n ||A|| ||z||
  // (~1e-14 relative) to about one rounding of the result. ~3x the work.
  bool accurate_products = false;
  // Stop following pieces that cannot hold the minimum (see SweepCutoff;
  // not with jacobian_products). Must outlive the sweep.
  const SweepCutoff* cutoff = nullptr;
};

struct SweepStats {
  int64_t splits = 0;           // sub-intervals created by sign changes
  int64_t relaxed_units = 0;    // sign changes bounded instead of split
  int64_t stable_layers = 0;    // jacobian_products: piece-layers with a fixed pattern on the tube
  int64_t unstable_layers = 0;  // ... and those propagated through nu_k
  int64_t cut_pieces = 0;       // pieces the cutoff stopped following
};

// `input_error` bounds the distance between the exact segment (in model
// coordinates) and x(t) = a + t (b - a) as computed from a and b.
std::vector<SegmentPiece> SweepSegment(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& a,
                                       const Eigen::Vector2d& b, double t_lo, double t_hi, double input_error,
                                       const SweepOptions& options = {}, SweepStats* stats = nullptr);

// Several parameter intervals [t_lo, t_hi] of one segment in one batch: the
// pieces of each interval, in the order of `intervals`, as SweepSegment gives
// them one by one (up to the last bits of products), with each layer's
// products over all of them at once (wider GEMMs, each weight matrix packed once).
std::vector<SegmentPiece> SweepSegmentIntervals(const BiLipNet& net, const WeightErrorBounds& weights,
                                                const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                                const std::vector<std::pair<double, double>>& intervals,
                                                double input_error, const SweepOptions& options = {},
                                                SweepStats* stats = nullptr);

// The cutoff for `center` with anchor x_a (model coordinates): the anchor's
// enclosure at every monotone layer's input (a sweep of the point), delta
// from its enclosure at the output, mu_rest from the layers' mu and their
// rounding bounds.
SweepCutoff MakeSweepCutoff(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& anchor,
                            const Eigen::Vector2d& center, double threshold);

// A point evaluation with its rigorous error bound: |g_exact(x) - value| <= error.
struct SoundValue {
  Eigen::Vector2d value;
  double error = 0;
};
SoundValue SoundEvaluate(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& x,
                         double input_error = 0);

// Rigorous bounds of min over s in [-h, h] of |c + s l - z0|, exact arithmetic.
struct DistanceBounds {
  double lower = 0;   // <= the exact minimum
  double upper = 0;   // >= the exact value at s = argmin
  double argmin = 0;  // the s of `upper`
};
DistanceBounds AffineSegmentDistance(const Eigen::Vector2d& c, const Eigen::Vector2d& l, double h,
                                     const Eigen::Vector2d& z0);

}  // namespace diffeocert::verify
