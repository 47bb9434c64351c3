#include <diffeocert/verify/region_enumeration.h>

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

#include <diffeocert/src/error.h>
#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/norm_bound.h>
#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;
constexpr double kInf = std::numeric_limits<double>::infinity();
using Ld = long double;
using Mat2L = Eigen::Matrix<Ld, 2, 2>;

// A value with a bound on its distance to the exact one (tiny interval arithmetic
// for the rank-one flip corrections).
struct Approx2 {
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  double e = 0;  // ||exact - m||_F
};

double Up(double x, int ops = 4) { return RoundUp(x, ops); }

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

struct Context {
  const BiLipNet* net;
  const WeightErrorBounds* w;
  Eigen::Vector2d x0;  // forms are written about this point (per tile)
  Eigen::Vector2d center;
  double radius;
  RegionEnumerationOptions options;
  // Thresholds from a sampling pre-pass: a flip set is bounded precisely only
  // when its cheap bound could reach these.
  double sigma_max_hint = 0, sigma_min_hint = kInf, sigma_max_hull_hint = 0, velocity_hint = 0;
};

// ProductError of relu_sweep.cpp for a form c + A s, |s| <= R (2 tangent columns).
double FormProductError(double normW_F, double w_W, int inner, double nc, double nA_F, double R, double nb) {
  return Gamma(inner + 2) * (normW_F * nc + nb) + w_W * nc + R * (Gamma(inner + 1) * normW_F * nA_F + w_W * nA_F);
}

void ApplyUni(const UniLayer& L, const UniWeightError& w, int layer, Region* g) {
  const double w_R = w.R, nR = w.R_frobenius, nb = w.b_frobenius;
  const double delta = Up(FormProductError(nR, w_R, 2, g->c.norm(), g->A.norm(), g->R, nb));
  g->c = L.R * g->c + L.b;
  g->A = L.R * g->A;
  g->error = Up(g->error + delta);  // ||R_exact||_2 = 1: input error passes unchanged
  g->layers.push_back({L.R, Up(std::sqrt(2.0) * w_R), false, layer});
}

// Singular values of a 2 x 2 matrix: (sqrt((a+d)^2+(c-b)^2) +- sqrt((a-d)^2+(b+c)^2)) / 2,
// the smaller one as |det| / sigma_max. No fma: in software (long double, or
// double without FMA instructions) it costs a hundred times a multiply.
template <typename T>
struct Sv2Result {
  T smax, smin;
  T smin_rel;  // relative error bound of smin in units of T's roundoff (smax: 8)
};
template <typename T>
Sv2Result<T> Sv2Full(T a, T b, T c, T d) {
  const T s1 = a + d, d1 = c - b, s2 = a - d, d2 = b + c;
  const T p = std::sqrt(s1 * s1 + d1 * d1), q = std::sqrt(s2 * s2 + d2 * d2);
  const T smax = (p + q) / 2;
  const T ad = a * d, bc = b * c, det = ad - bc;
  const T smin = smax > 0 ? std::abs(det) / smax : T(0);
  // det: 3 roundings on |ad| + |bc|; the division and smax: 10 more relative.
  const T rel = det != 0 ? 3 * (std::abs(ad) + std::abs(bc)) / std::abs(det) + 10 : std::numeric_limits<T>::infinity();
  return {smax, smin, rel};
}
template <typename T>
std::pair<T, T> Sv2(T a, T b, T c, T d) {
  const Sv2Result<T> r = Sv2Full(a, b, c, d);
  return {r.smax, r.smin};
}

// Proved singular-value bounds of the exact product of a region's layers,
// where layer k is `M[k]` (given, computed) with ||M_exact - M[k]||_F <= eps[k].
struct ProductBounds {
  double sigma_max_upper = 0, sigma_min_lower = 0;
  double sigma_max_lower = 0, sigma_min_upper = 0;  // the other sides (for witnesses of this pattern)
  double sigma_max = 0, sigma_min = 0;              // of the computed product
  double error = 0;                                 // ||G_exact - G||_2 bound (Weyl)
  Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
  // Per layer k (for first-order bounds of changed layers): |S_{k+1}|, |Q_k|,
  // their smallest singular values, and the Weyl terms |S_{k+1}| eps_k |Q_k|.
  std::vector<double> nS, nQ, sS_min, sQ_min, first;
  std::vector<Eigen::Matrix2d> S, Q;  // S_{k+1}, Q_k themselves (rounded to double)
  double higher = 0;                  // higher orders and rounding of the whole product
  double higher_any = 0;              // ... of any sub-product (factors below 1 counted as 1)
};

// G_exact = prod (M_k + D_k) = G + sum_k S_{k+1} D_k Q_k + (higher orders), with
// S_{k+1} = M_{D-1} ... M_{k+1} and Q_k = M_{k-1} ... M_0. Two bounds, the better
// one kept: Weyl, |sigma_i(G_exact) - sigma_i(G)| <= sum_k |S_{k+1}| eps_k |Q_k|;
// and relative, each term written as G (Q_k^{-1} M_k^{-1} D_k Q_k) or
// (S_{k+1} D_k M_k^{-1} S_{k+1}^{-1}) G, whichever of kappa(Q_k), kappa(S_{k+1}) is
// smaller, so that G_exact = (I + E_L) G (I + E_R) - E_L G E_R (+ higher orders)
// and sigma_min(G_exact) >= sigma_min(G) (1 - |E_L|)(1 - |E_R|) - |E_L| |E_R| sigma_max(G):
// tight for ill-conditioned G whose layers are well conditioned.
ProductBounds BoundProduct(const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps) {
  const size_t D = M.size();
  thread_local std::vector<Mat2L> prefix, suffix;
  prefix.resize(D + 1);
  suffix.resize(D + 1);
  prefix[0].setIdentity();
  for (size_t k = 0; k < D; ++k) prefix[k + 1] = M[k]->cast<Ld>() * prefix[k];
  suffix[D].setIdentity();
  for (size_t k = D; k-- > 0;) suffix[k] = suffix[k + 1] * M[k]->cast<Ld>();
  // Norms and condition numbers in double (their rounding is covered by `slack`).
  auto sv = [](const Mat2L& X) {
    return Sv2<double>(static_cast<double>(X(0, 0)), static_cast<double>(X(0, 1)), static_cast<double>(X(1, 0)),
                       static_cast<double>(X(1, 1)));
  };
  const double slack = 1 + 1e-10;
  ProductBounds out;
  out.nS.resize(D);
  out.nQ.resize(D);
  out.sS_min.resize(D);
  out.sQ_min.resize(D);
  out.first.resize(D);
  out.S.resize(D);
  out.Q.resize(D);
  double first = 0, rounding = 0, e_left = 0, e_right = 0, x = 0, prod_norms = 1, prod_any = 1;
  for (size_t k = 0; k < D; ++k) {
    const auto [nS, sSmin] = sv(suffix[k + 1]);
    const auto [nQ, sQmin] = sv(prefix[k]);
    const auto [nM, sMmin] = Sv2<double>((*M[k])(0, 0), (*M[k])(0, 1), (*M[k])(1, 0), (*M[k])(1, 1));
    out.S[k] = suffix[k + 1].cast<double>();
    out.Q[k] = prefix[k].cast<double>();
    out.nS[k] = nS * slack;
    out.nQ[k] = nQ * slack;
    out.sS_min[k] = sSmin / slack;
    out.sQ_min[k] = sQmin / slack;
    out.first[k] = nS * eps[k] * nQ * slack;
    first += out.first[k];
    rounding += nS * nM * nQ;
    prod_norms *= (nM * slack + eps[k]);
    prod_any *= std::max(1.0, nM * slack + eps[k]);
    x += nM > 0 ? eps[k] / (nM / slack) : kInf;
    const double kS = sSmin > 0 ? nS / sSmin : kInf;
    const double kQ = sQmin > 0 ? nQ / sQmin : kInf;
    const double inv = sMmin > 0 ? 1.0 / sMmin : kInf;
    if (kS < kQ)
      e_left += kS * eps[k] * inv;
    else
      e_right += kQ * eps[k] * inv;
  }
  first *= slack;
  e_left *= slack;
  e_right *= slack;
  // Higher orders: prod (|M| + eps) (e^x - 1 - x) <= prod (|M| + eps) x^2 for x <= 1.
  const double higher = x <= 1 ? prod_norms * x * x * slack : kInf;
  // Long-double rounding of the products: each step's error is carried by the factors around it.
  rounding = static_cast<double>(GammaLd(4)) * rounding * (1 + 1e-6) + 1e-300;
  out.higher = higher + rounding;
  out.higher_any =
      (x <= 1 ? prod_any * x * x * slack : kInf) + rounding * prod_any / std::max(prod_norms, 1e-300) + 1e-300;
  out.error = Up(first + higher + rounding, 8);
  const Mat2L& G = prefix[D];
  out.G = G.cast<double>();
  const Sv2Result<Ld> g = Sv2Full<Ld>(G(0, 0), G(0, 1), G(1, 0), G(1, 1));
  const Ld smax_ld = g.smax, smin_ld = g.smin;
  // Closed forms in long double (relative errors 8 u_ld, smin_rel u_ld), then to double.
  const Ld rel = 8 * kUnitRoundoffLd, rel_min = std::min<Ld>(g.smin_rel * kUnitRoundoffLd, 1);
  const double smax = static_cast<double>(smax_ld * (1 + rel)) * (1 + 2 * u);      // >= sigma_max(G_ld)
  const double smin = static_cast<double>(smin_ld * (1 - rel_min)) * (1 - 2 * u);  // <= sigma_min(G_ld)
  out.sigma_max = static_cast<double>(smax_ld);
  out.sigma_min = static_cast<double>(smin_ld);
  const double smin_g = smin - rounding, smax_g = smax + rounding;  // of the exact product of the M's
  const double smax_lo = static_cast<double>(smax_ld * (1 - rel)) * (1 - 2 * u) - rounding;
  const double smin_hi = static_cast<double>(smin_ld * (1 + rel_min)) * (1 + 2 * u) + rounding;
  double upper = smax_g + first + higher, lower = smin_g - first - higher;
  double upper_min = smin_hi + first + higher, lower_max = smax_lo - first - higher;
  if (e_left < 1 && e_right < 1) {
    // sigma_i((I + E_L) G (I + E_R) - E_L G E_R) lies within the factors (1 -+ e_L)(1 -+ e_R).
    const double grow = (1 + e_left) * (1 + e_right), shrink = (1 - e_left) * (1 - e_right);
    const double cross = e_left * e_right * smax_g;
    upper = std::min(upper, smax_g * grow + cross + higher);
    lower = std::max(lower, smin_g * shrink - cross - higher);
    upper_min = std::min(upper_min, smin_hi * grow + cross + higher);
    lower_max = std::max(lower_max, smax_lo * shrink - cross - higher);
  }
  out.sigma_max_upper = Up(upper, 8);
  out.sigma_min_lower = std::max(0.0, RoundDown(lower, 8));
  out.sigma_min_upper = Up(upper_min, 8);
  out.sigma_max_lower = std::max(0.0, RoundDown(lower_max, 8));
  return out;
}

// A quick Weyl-only version of BoundProduct in double (Frobenius norms):
// looser, a screen for flip sets that cannot matter.
ProductBounds BoundProductFast(const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps) {
  const size_t D = M.size();
  thread_local std::vector<Eigen::Matrix2d> prefix, suffix;
  prefix.resize(D + 1);
  suffix.resize(D + 1);
  prefix[0].setIdentity();
  for (size_t k = 0; k < D; ++k) prefix[k + 1] = *M[k] * prefix[k];
  suffix[D].setIdentity();
  for (size_t k = D; k-- > 0;) suffix[k] = suffix[k + 1] * *M[k];
  double first = 0, rounding = 0, x = 0, prod = 1;
  for (size_t k = 0; k < D; ++k) {
    const double nS = suffix[k + 1].norm(), nQ = prefix[k].norm(), nM = M[k]->norm();
    first += nS * eps[k] * nQ;
    rounding += nS * nM * nQ;
    prod *= std::max(1.0, nM + eps[k]);
    x += nM > 0 ? eps[k] / nM : kInf;
  }
  ProductBounds out;
  out.G = prefix[D];
  // Each 2 x 2 product step rounds by gamma_2 |M| |P| (Frobenius), carried by the factors around it.
  out.error = Up((first + Gamma(4) * rounding) * (1 + 1e-10) + (x <= 1 ? prod * x * x : kInf), 8);
  const auto [smax, smin] = SingularValues2(out.G);
  out.sigma_max = smax;
  out.sigma_min = smin;
  out.sigma_max_upper = Up(smax * (1 + 16 * u) + out.error, 2);
  out.sigma_min_lower = RoundDown(smin * (1 - 16 * u) - out.error, 2);
  return out;
}

// A monotone layer applied to a batch of regions; splits them along the
// hidden units' zero lines. Returns the regions after the layer. Its products
// run on the fixed-order kernels (src/fixed_order_product.h): the widest
// vectors, no packing for the 32 x 2 x 2 products of every cell at every
// sublayer (Eigen's GEMM packed both operands of each), and the same bits on
// every CPU; every rounding bound here holds for any summation order.
class MonStep {
 public:
  MonStep(const Context& ctx, int layer)
      : ctx_(ctx), k_(layer), L_(ctx.net->mon_layers()[layer]), w_(ctx.w->mon[layer]) {}

  std::vector<Region> Run(std::vector<Region> regions) {
    const int n = static_cast<int>(L_.U.cols());
    const int m = L_.hidden();
    regions_ = std::move(regions);
    // Hidden columns: value (U c + b), e1, e2 (unit tangents of the layer input).
    Eigen::MatrixXd Y(n, 3 * regions_.size());
    const double nU = w_.U_frobenius, nb = w_.b_frobenius;
    for (size_t i = 0; i < regions_.size(); ++i) {
      Region& g = regions_[i];
      Y.col(3 * i) = g.c;
      Y.col(3 * i + 1) = Eigen::Vector2d::UnitX();
      Y.col(3 * i + 2) = Eigen::Vector2d::UnitY();
      g.columns = 3;
      g.ec_u = Up(w_.U * g.c.norm() + Gamma(n + 2) * (nU * g.c.norm() + nb));
      g.el_u = Up(w_.U * std::sqrt(2.0));  // U e_c is a column of U: exact, but U itself is rounded
      g.ec_z = g.ev_z = g.el_z = g.e_z_sq = g.el_z_sq = 0;
    }
    Remap(&H_, &buffers_[0], L_.hidden(), Y.cols());
    FixedOrderProduct(L_.U, Y, H_);  // products with the unit vectors are exact
    for (size_t i = 0; i < regions_.size(); ++i) H_.col(3 * i) += L_.b;
    offsets_.assign(regions_.size(), 0);
    for (size_t i = 0; i < regions_.size(); ++i) offsets_[i] = static_cast<int>(3 * i);
    for (size_t j = 0; j < L_.units.size(); ++j) Sublayer(static_cast<int>(j));
    Output(m);
    return std::move(regions_);
  }

 private:
  void Sublayer(int j) {
    const int off = L_.offsets[j], nj = L_.units[j];
    // Lipschitz bound of this sublayer's pre-activation in the layer input: the
    // input's own error moves the exact pre-activation by at most lp_ * error.
    lp_ = j == 0 ? w_.U_norm_upper : Up(w_.U_norm_upper + w_.C_norm_upper[j] * lp_);
    if (j > 0) {
      const int offp = L_.offsets[j - 1], np = L_.units[j - 1];
      // Norms of the previous sublayer's (masked) columns, before the product.
      zprev_norms_ = ColumnNormsUpper(H_.middleRows(offp, np));
      FixedOrderProduct(L_.C[j], H_.middleRows(offp, np), H_.middleRows(off, nj), ProductUpdate::kAdd);
      const double nC = w_.C_frobenius[j];
      const Eigen::VectorXd npre = ColumnNormsUpper(H_.middleRows(off, nj));
      for (size_t i = 0; i < regions_.size(); ++i) {
        Region& g = regions_[i];
        const int o = offsets_[i];
        const double nzc = zprev_norms_(o), nze = std::hypot(zprev_norms_(o + 1), zprev_norms_(o + 2));
        const double npc = npre(o), npe = std::hypot(npre(o + 1), npre(o + 2));
        g.ec_z = Up(g.ec_u + w_.C_norm_upper[j] * g.ec_z + (w_.C[j] + Gamma(np + 2) * nC) * nzc + u * npc);
        g.ev_z = Up(w_.C_norm_upper[j] * g.ev_z);
        g.el_z = Up(g.el_u + w_.C_norm_upper[j] * g.el_z + (Gamma(np + 2) * nC + w_.C[j]) * nze + u * npe);
        for (Ambiguous& a : g.ambiguous) {
          if (a.column < 0) continue;
          const int col = o + a.column;
          a.et_z = Up(w_.C_norm_upper[j] * a.et_z + (Gamma(np + 2) * nC + w_.C[j]) * zprev_norms_(col) + u * npre(col));
        }
      }
    } else {
      for (Region& g : regions_) {
        g.ec_z = g.ec_u;
        g.ev_z = 0;
        g.el_z = g.el_u;
      }
    }
    // Classify, split, record ambiguous units, per region.
    std::vector<Region> next;
    std::vector<int> parent;              // next[i] came from regions_[parent[i]]
    std::vector<char> masks;              // next[i]'s mask of this sublayer at [i * nj, (i + 1) * nj) (1 = keep)
    std::vector<std::vector<int>> fresh;  // next[i]'s new ambiguous units (indices into its list)
    next.reserve(regions_.size());
    parent.reserve(regions_.size());
    fresh.reserve(regions_.size());
    masks.reserve(regions_.size() * nj);
    for (size_t i = 0; i < regions_.size(); ++i) Classify(static_cast<int>(i), j, &next, &parent, &masks, &fresh);
    // New column layout: each region's columns plus one impulse per new ambiguous unit.
    std::vector<int> new_offsets(next.size());
    int cols = 0;
    for (size_t i = 0; i < next.size(); ++i) {
      new_offsets[i] = cols;
      cols += next[i].columns + static_cast<int>(fresh[i].size());
    }
    Eigen::Map<Eigen::MatrixXd> H(nullptr, 0, 0);
    Remap(&H, &buffers_[1], H_.rows(), cols);
    for (size_t i = 0; i < next.size(); ++i) {
      Region& g = next[i];
      const int o = new_offsets[i], pc = g.columns;
      H.middleCols(o, pc) = H_.middleCols(offsets_[parent[i]], pc);
      // Masks: rows of units that are off (decided, or ambiguous with baseline off).
      for (int r = 0; r < nj; ++r)
        if (!masks[i * nj + r]) H.row(off + r).segment(o, pc).setZero();
      for (int idx : fresh[i]) {
        Ambiguous& a = g.ambiguous[idx];
        a.column = g.columns++;
        H.col(o + a.column).setZero();
        H(a.unit, o + a.column) = 1.0;  // z_unit += 1 after the unit's own relu
        a.et_z = 0;
        a.et_z_sq = 0;
      }
    }
    std::swap(buffers_[0], buffers_[1]);
    Remap(&H_, &buffers_[0], H.rows(), H.cols());
    regions_.swap(next);
    offsets_.swap(new_offsets);
    // Errors of this sublayer's activations enter the output's V product.
    for (Region& g : regions_) {
      g.e_z_sq += g.ec_z * g.ec_z;  // ec_z now holds constant + relaxation parts (see Classify)
      g.el_z_sq += g.el_z * g.el_z;
      for (Ambiguous& a : g.ambiguous)
        if (a.column >= 0) a.et_z_sq += a.et_z * a.et_z;
    }
  }

  // Rigorous ranges lo <= form_r <= hi over the inflated cell, for every unit r
  // of the sublayer at once (see RangeOver: the same bounds, batched).
  void Ranges(const Eigen::Ref<const Eigen::VectorXd>& pc, const Eigen::MatrixXd& Px, const ConvexCell& cell,
              Eigen::VectorXd* lo, Eigen::VectorXd* hi) {
    // One pass per unit over the vertices, in registers. The arithmetic is
    // that of the batched form it replaced, operation for operation (value
    // 0 + p0 dx + p1 dy + c as FixedOrderProduct sums, its magnitudes the
    // same way, min/max as std::min/std::max in vertex order), so the bounds
    // are bit for bit the same; it only skips the temporaries (this runs for
    // every cell at every sublayer: ~20% of the enumeration as matrices).
    const int nv = static_cast<int>(cell.vertices.size());
    dv_.resize(4, nv);  // dx, dy, |dx|, |dy|
    for (int v = 0; v < nv; ++v) {
      const Eigen::Vector2d d = cell.vertices[v] - ctx_.x0;
      dv_.col(v) << d(0), d(1), std::abs(d(0)), std::abs(d(1));
    }
    // Differences, products and sums: gamma_4 of the magnitudes; then the
    // rounding of value -/+ error itself.
    const double g4 = Gamma(4) * (1 + 4 * u), grow = 1 + 4 * u, tiny = std::numeric_limits<double>::denorm_min() * 16;
    const double inflation = cell.inflation * (1 + 8 * u);
    const Eigen::Index rows = Px.rows();
    lo->resize(rows);
    hi->resize(rows);
    // Vertex-major, units innermost: the unit loop runs over contiguous
    // columns and vectorizes (the lanes are different units: same bits).
    const double* p0 = Px.data();
    const double* p1 = Px.data() + rows;
    const double* c = pc.data();
    double* l = lo->data();
    double* h = hi->data();
    for (int v = 0; v < nv; ++v) {
      const double dx = dv_(0, v), dy = dv_(1, v), adx = dv_(2, v), ady = dv_(3, v);
      for (Eigen::Index r = 0; r < rows; ++r) {
        double val = 0;
        val += p0[r] * dx;
        val += p1[r] * dy;
        val += c[r];
        double err = 0;
        err += std::abs(p0[r]) * adx;
        err += std::abs(p1[r]) * ady;
        err += std::abs(c[r]);
        err = (g4 * err + u * std::abs(val)) * grow + tiny;
        const double vl = val - err, vh = val + err;
        l[r] = v == 0 ? vl : std::min(l[r], vl);
        h[r] = v == 0 ? vh : std::max(h[r], vh);
      }
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double slack = std::sqrt(p0[r] * p0[r] + p1[r] * p1[r]) * inflation + tiny;
      const double vl = l[r] - slack, vh = h[r] + slack;
      // The final subtraction/addition: one more relative u.
      l[r] = vl - u * std::abs(vl);
      h[r] = vh + u * std::abs(vh);
    }
  }

  // One region at sublayer j: its children (itself if no unit's line crosses it).
  void Classify(int i, int j, std::vector<Region>* next, std::vector<int>* parent, std::vector<char>* masks,
                std::vector<std::vector<int>>* fresh) {
    const int off = L_.offsets[j], nj = L_.units[j];
    Region& g = regions_[i];
    const int o = offsets_[i];
    // Pre-activations as functions of x: value + (Pe A) (x - x0).
    const auto pc = H_.col(o).segment(off, nj);
    const auto Pe = H_.block(off, o + 1, nj, 2);
    px_.resize(nj, 2);
    FixedOrderProduct(Pe, g.A, px_);
    const double nA = g.A.norm(), npe = Pe.norm();
    // |pre(exact layer on the form) - form| <= e_pre on the cell (the value recursion);
    // |pre(exact layer on the exact input) - form| <= tol (what decides a unit's sign).
    const double e_pre = Up(g.ec_z + g.ev_z + g.R * (g.el_z * nA + Gamma(3) * npe * nA), 6);
    const double tol = Up(e_pre + lp_ * g.error, 2);
    auto form = [&](int r) { return AffineFunction2{pc(r), px_.row(r).transpose(), ctx_.x0}; };
    Ranges(pc, px_, g.cell, &lo_, &hi_);
    // Units whose line crosses the cell beyond the error bound: split there
    // (the cell is copied only then: most cells cross no line of a sublayer).
    cells_.clear();
    bool was_split = false;
    for (int r = 0; r < nj; ++r) {
      if (!(lo_(r) < -tol && hi_(r) > tol)) continue;
      if (cells_.empty()) cells_.push_back(g.cell);
      const AffineFunction2 f = form(r);
      split_.clear();
      for (auto& c : cells_) {
        if (cells_.size() > 1) {
          const auto [clo, chi] = RangeOver(f, c);
          if (!(clo < -tol && chi > tol)) {
            split_.push_back(std::move(c));
            continue;
          }
        }
        CellSplit s = SplitCell(c, f);
        was_split = true;
        if (s.nonnegative) split_.push_back(std::move(*s.nonnegative));
        if (s.nonpositive) split_.push_back(std::move(*s.nonpositive));
      }
      cells_.swap(split_);
    }
    const size_t parent_columns = static_cast<size_t>(g.columns);
    const size_t children = was_split ? cells_.size() : 1;
    for (size_t q = 0; q < children; ++q) {
      // The last child takes the parent's state; the others copy it.
      Region child = q + 1 == children ? std::move(g) : g;
      if (was_split) {
        child.cell = std::move(cells_[q]);
        child.R = RadiusAbout(child.cell, ctx_.x0);
        PruneDecided(&child);
        Ranges(pc, px_, child.cell, &lo_, &hi_);
      }
      const size_t mask_at = masks->size();
      masks->resize(mask_at + nj, 1);
      std::vector<int> created;
      double dev2 = 0;
      for (int r = 0; r < nj; ++r) {
        const double lo = lo_(r), hi = hi_(r);
        if (lo > tol) continue;  // on on the whole cell
        if (hi < -tol) {         // off
          (*masks)[mask_at + r] = 0;
          continue;
        }
        Ambiguous a;
        a.layer = k_;
        a.sublayer = j;
        a.unit = off + r;
        a.on = lo >= -tol || (hi > tol && hi >= -lo);  // mostly positive: keep the unit's form
        if (!a.on) (*masks)[mask_at + r] = 0;
        // relu deviation from the chosen pattern, on the inflated cell.
        const double dev = a.on ? std::max(0.0, -lo) : std::max(0.0, hi);
        dev2 += dev * dev;
        a.r = Pe.row(r);
        a.r_error = child.el_z;
        a.form = form(r);
        a.tolerance = tol;
        a.cross_begin = static_cast<int>(child.cross.size());
        for (size_t b = 0; b < child.ambiguous.size(); ++b) {
          const Ambiguous& x = child.ambiguous[b];
          if (x.column < 0 || x.pruned) continue;  // other layers, or decided here
          child.cross.push_back({static_cast<int>(b), H_(off + r, o + x.column), x.et_z});
        }
        a.cross_end = static_cast<int>(child.cross.size());
        created.push_back(static_cast<int>(child.ambiguous.size()));
        child.ambiguous.push_back(std::move(a));
      }
      // ec_z carries the constant part and the relaxations of this sublayer
      // onwards (both enter the next sublayer and V through ||.||_2).
      child.ec_z = Up(child.ec_z + child.ev_z + std::sqrt(dev2));
      child.ev_z = 0;
      child.columns = static_cast<int>(parent_columns);
      next->push_back(std::move(child));
      parent->push_back(i);
      fresh->push_back(std::move(created));
    }
  }

  // Ambiguous units that a smaller cell decides (in the baseline's direction) need no flips there.
  static void PruneDecided(Region* g) {
    for (Ambiguous& a : g->ambiguous) {
      if (a.pruned) continue;
      const auto [lo, hi] = RangeOver(a.form, g->cell);
      if ((a.on && lo > a.tolerance) || (!a.on && hi < -a.tolerance)) a.pruned = true;
    }
  }

  void Output(int m) {
    Eigen::MatrixXd Out(L_.V.rows(), H_.cols());
    FixedOrderProduct(L_.V, H_, Out);
    const Eigen::VectorXd ncol = ColumnNormsUpper(H_);
    const double nV = w_.V_frobenius;
    const double mu = L_.mu;
    for (size_t i = 0; i < regions_.size(); ++i) {
      Region& g = regions_[i];
      const int o = offsets_[i];
      Eigen::Matrix2d J;
      J.col(0) = mu * Eigen::Vector2d::UnitX() + Out.col(o + 1);
      J.col(1) = mu * Eigen::Vector2d::UnitY() + Out.col(o + 2);
      const double nze = std::hypot(ncol(o + 1), ncol(o + 2));
      const double eJ = Up(w_.V_norm_upper * std::sqrt(g.el_z_sq) + (Gamma(m + 2) * nV + w_.V) * nze +
                               (w_.mu + 2 * u * mu) * std::sqrt(2.0) + 2 * u * J.norm(),
                           6);
      const Eigen::Vector2d c_new = mu * g.c + Out.col(o) + L_.by;
      const double nA = g.A.norm();
      const double local_c = w_.V_norm_upper * std::sqrt(g.e_z_sq) + (Gamma(m + 2) * nV + w_.V) * ncol(o) +
                             (w_.mu + 2 * u * mu) * g.c.norm() + u * L_.by.norm() + 2 * u * c_new.norm();
      const double local_l = g.R * (eJ * nA + Gamma(3) * J.norm() * nA);
      g.error = Up(w_.nu_upper * g.error + Up(local_c + local_l, 6), 4);
      g.c = c_new;
      g.A = J * g.A;
      g.layers.push_back({J, eJ, true, k_});
      for (Ambiguous& a : g.ambiguous) {
        if (a.column < 0) continue;
        a.s = Out.col(o + a.column);
        a.s_error = Up(w_.V_norm_upper * std::sqrt(a.et_z_sq) + (Gamma(m + 2) * nV + w_.V) * ncol(o + a.column) +
                           2 * u * a.s.norm(),
                       6);
        a.column = -1;
      }
      g.columns = 3;
    }
    Remap(&H_, &buffers_[0], 0, 0);
  }

  const Context& ctx_;
  const int k_;
  const MonLayer& L_;
  const MonWeightError& w_;
  std::vector<Region> regions_;
  std::vector<int> offsets_;
  // The hidden columns of every region (value, tangents, impulses), over
  // two buffers that only grow (no allocation per sublayer).
  static void Remap(Eigen::Map<Eigen::MatrixXd>* m, std::vector<double>* buffer, Eigen::Index rows, Eigen::Index cols) {
    if (buffer->size() < static_cast<size_t>(rows * cols)) buffer->resize(static_cast<size_t>(rows * cols));
    new (m) Eigen::Map<Eigen::MatrixXd>(buffer->data(), rows, cols);
  }
  static thread_local std::vector<double> buffers_[2];
  Eigen::Map<Eigen::MatrixXd> H_{nullptr, 0, 0};
  double lp_ = 0;
  // Scratch of Classify / Ranges (reused: no allocation per region).
  Eigen::MatrixXd px_, dv_;
  Eigen::VectorXd lo_, hi_;
  std::vector<ConvexCell> cells_, split_;
  Eigen::VectorXd zprev_norms_;
};

thread_local std::vector<double> MonStep::buffers_[2];

// The layer Jacobian with the units of `flip` (ambiguous units of that layer,
// in creation order) flipped: J + sum_u s_u eps_u, eps_u = (1 - 2 d_u) p_u',
// p_u' = r_u + sum_{earlier v in flip} c_uv eps_v.
Approx2 FlippedLayer(const LayerJacobian& layer, const std::vector<Ambiguous>& amb,
                     const std::vector<Region::Cross>& cross, const std::vector<int>& flip) {
  Approx2 J{layer.J, layer.error};
  thread_local std::vector<Eigen::RowVector2d> eps;
  thread_local std::vector<double> eps_err;
  eps.resize(flip.size());
  eps_err.resize(flip.size());
  for (size_t a = 0; a < flip.size(); ++a) {
    const Ambiguous& x = amb[flip[a]];
    Eigen::RowVector2d p = x.r;
    double pe = x.r_error;
    for (int q = x.cross_begin; q < x.cross_end; ++q) {
      const Region::Cross& cq = cross[q];
      const auto it = std::find(flip.begin(), flip.begin() + static_cast<std::ptrdiff_t>(a), cq.from);
      if (it == flip.begin() + static_cast<std::ptrdiff_t>(a)) continue;
      const size_t b = static_cast<size_t>(it - flip.begin());
      p += cq.c * eps[b];
      pe += std::abs(cq.c) * eps_err[b] + cq.error * (eps[b].norm() + eps_err[b]) +
            2 * u * std::abs(cq.c) * eps[b].norm();
    }
    eps[a] = x.on ? Eigen::RowVector2d(-p) : p;
    eps_err[a] = Up(pe + 2 * u * p.norm());
    J.m += x.s * eps[a];
    J.e += x.s.norm() * eps_err[a] + x.s_error * (eps[a].norm() + eps_err[a]) + 2 * u * x.s.norm() * eps[a].norm();
  }
  J.e = Up(J.e + 2 * u * J.m.norm(), 4);
  return J;
}

// Keeps the `n` best records by `key` (larger is better).
// (Insertion, not std::stable_sort: its temporary buffer ignores the
// over-alignment of Eigen's fixed-size members.)
template <typename Key>
void Keep(std::vector<RegionRecord>* list, const RegionRecord& r, int n, Key key) {
  size_t pos = list->size();
  while (pos > 0 && key(r) > key((*list)[pos - 1])) --pos;
  if (static_cast<int>(pos) >= n) return;
  list->insert(list->begin() + static_cast<std::ptrdiff_t>(pos), r);
  if (static_cast<int>(list->size()) > n) list->pop_back();
}

class Finisher {
 public:
  Finisher(const Context& ctx, const Normalization& normalization, const RegionEnumerationResult::Raster& raster,
           RegionTile* out)
      : ctx_(ctx), normalization_(normalization), raster_(raster), out_(out) {}

  // Every final region of a batch: baselines first (they set the thresholds
  // the flip sets must beat to matter), then the flips.
  void FinishAll(const std::vector<Region>& regions) {
    const size_t n = regions.size();
    base_.resize(n);
    geo_.resize(n);
    for (size_t i = 0; i < n; ++i) Baseline(regions[i], &base_[i], &geo_[i]);
    for (size_t i = 0; i < n; ++i) Flip(regions[i], base_[i], geo_[i]);
  }

 private:
  struct Geometry {
    double spread = 0, max_dist = 0;
    double velocity = kInf;  // proved sup of (r + ...) factor for the baseline pattern (see Baseline)
    bool meets = false;      // the image may meet B(c, r)
    bool inside = false;     // ... and lies inside it: the whole cell is in X'
  };

  // Bound on the distance between the exact image of a cell of `g` (inflated
  // by `inflation`, |x - x0| <= R on it) and the convex hull of its computed
  // vertex images c + A (v - x0): the form's error, the inflation through A,
  // the rounding of the images.
  double ImageSpread(const Region& g, double inflation, double R) const {
    return Up(g.error + g.A.norm() * inflation +
                  Gamma(6) * (g.c.norm() + g.A.norm() * (R + ctx_.x0.norm()) + ctx_.center.norm()),
              4);
  }

  void Baseline(const Region& g, ProductBounds* base, Geometry* geo) {
    ++out_->regions;
    // Image of the cell: z = c + A (v - x0) at its vertices, within `spread` of the exact image.
    double dmax = 0;
    z_.clear();
    for (const auto& v : g.cell.vertices) {
      z_.push_back(g.c + g.A * (v - ctx_.x0));
      dmax = std::max(dmax, (z_.back() - ctx_.center).norm());
    }
    geo->spread = ImageSpread(g, g.cell.inflation, g.R);
    geo->meets = !ProvablyMisses(z_, geo->spread);
    geo->inside = Up(dmax * (1 + 4 * u) + geo->spread) < ctx_.radius;
    geo->max_dist = std::min(ctx_.radius, Up(dmax + geo->spread));
    AddAreas(g, *geo);
    M_.clear();
    eps_.clear();
    for (const auto& l : g.layers) {
      M_.push_back(&l.J);
      eps_.push_back(l.error);
    }
    *base = BoundProduct(M_, eps_);
    out_->max_jacobian_error = std::max(out_->max_jacobian_error, base->error);
    // Velocity of the baseline pattern: |G^{-1}(z* - z)| <= |G^{-1}(z* - c)| + |G^{-1}(c - z)|
    // <= r / sigma_min + max over the image's vertices of |G^{-1}(c - z_v)| (convex in z),
    // G^{-1} = adj(G) / det(G) in long double, plus the image's spread and the
    // distance of the exact inverse: |G_ex^{-1} - G^{-1}| <= E / (sigma_min_lo sigma_min).
    geo->velocity = Velocity(*base, *geo);
    out_->sigma_max_hull_upper = std::max(out_->sigma_max_hull_upper, base->sigma_max_upper);
    if (geo->meets) {
      out_->sigma_max_upper = std::max(out_->sigma_max_upper, base->sigma_max_upper);
      out_->sigma_min_lower = std::min(out_->sigma_min_lower, base->sigma_min_lower);
      out_->velocity_upper = std::max(out_->velocity_upper, geo->velocity);
    }
  }

  // The cell's share of the coverage sums (RegionEnumerationResult::x_prime_area_upper):
  // its part E of the domain's partition lies in C = cell ⊕ B(inflation), and |g - form| <= error on C. A cell whose
  // image misses the ball adds area(C) outside X'; one inside it adds area(C)
  // to X'; one across its boundary adds, to X', area(cell ∩ {|form - c| <= r + error})
  // + area(C) - area(cell), and outside X', area(C) - area(cell ∩ {|form - c| <= r - error})
  // (that ellipse lies in X' and in C).
  void AddAreas(const Region& g, const Geometry& geo) {
    const double full = InflatedConvexAreaUpper(g.cell.vertices, g.cell.inflation);
    double in_ball = full, outside = 0;
    if (!geo.meets) {
      in_ball = 0;
      outside = full;
    } else if (!geo.inside) {
      const double r_in = RoundDown(ctx_.radius - g.error, 1), r_out = Up(ctx_.radius + g.error, 1);
      const EllipseCellImage image(g.cell.vertices, g.A, g.c, ctx_.x0, ctx_.center);
      const auto inner = image.Area(r_in), outer = image.Area(r_out);
      const double cell_lo = ProvedConvexArea(g.cell.vertices).lo;
      if (outer) in_ball = std::min(full, Up(outer->hi + Up(full - cell_lo, 1), 1));
      // (o < 0 ? 0 : o), not max(0, o): a NaN must reach the sum, which is then no bound.
      const double o = inner ? Up(full - inner->lo, 1) : full;
      outside = o < 0 ? 0.0 : o;
    }
    out_->x_prime_area_upper = Up(out_->x_prime_area_upper + in_ball, 1);
    out_->outside_area_upper = Up(out_->outside_area_upper + outside, 1);
  }

  // Proved sup over z in the cell's image (and the ball) and |z* - c| < r of
  // |G^{-1}(z* - z)| for the pattern bounded by `pb`: the smaller of
  // (r + max |z - c|) / sigma_min and r / sigma_min + max over the image's vertices
  // of |G^{-1}(c - z_v)| (convex in z), with G^{-1} = adj(G) / det(G) in long double,
  // the image's spread and |G_ex^{-1} - G^{-1}| <= E / (sigma_min_lo sigma_min). Uses z_.
  double Velocity(const ProductBounds& pb, const Geometry& geo) const {
    if (!(pb.sigma_min_lower > 0)) return kInf;
    double v = Up((ctx_.radius + geo.max_dist) / pb.sigma_min_lower);
    if (!(pb.error < pb.sigma_min)) return v;
    const Mat2L Gl = pb.G.cast<Ld>();
    const Ld det = Gl(0, 0) * Gl(1, 1) - Gl(0, 1) * Gl(1, 0);
    if (det == 0) return v;
    const Ld rel =
        (3 * (std::abs(Gl(0, 0) * Gl(1, 1)) + std::abs(Gl(0, 1) * Gl(1, 0))) / std::abs(det) + 8) * kUnitRoundoffLd;
    double worst = 0, wmax = 0;
    for (const auto& zv : z_) {
      const Eigen::Matrix<Ld, 2, 1> w = (ctx_.center - zv).cast<Ld>();
      const Ld a = (Gl(1, 1) * w(0) - Gl(0, 1) * w(1)) / det, b = (-Gl(1, 0) * w(0) + Gl(0, 0) * w(1)) / det;
      worst = std::max(worst, static_cast<double>(std::sqrt(a * a + b * b) * (1 + rel)));
      wmax = std::max(wmax, (ctx_.center - zv).norm());
    }
    const double inv_norm = 1 / pb.sigma_min_lower;
    const double inv_dev = pb.error / (pb.sigma_min_lower * RoundDown(pb.sigma_min, 2));
    const double tight =
        Up(ctx_.radius * inv_norm +
               Up(worst * (1 + 4 * u) + inv_norm * (geo.spread + Gamma(4) * (wmax + ctx_.center.norm())) +
                  inv_dev * (wmax + geo.spread)),
           4);
    return std::min(v, tight);
  }

  void Flip(const Region& g, const ProductBounds& base, const Geometry& geo) {
    // z_: the cell's image (Velocity uses it).
    z_.clear();
    for (const auto& v : g.cell.vertices) z_.push_back(g.c + g.A * (v - ctx_.x0));
    const bool meets = geo.meets;
    const double max_dist = geo.max_dist;
    M_.clear();
    eps_.clear();
    for (const auto& l : g.layers) {
      M_.push_back(&l.J);
      eps_.push_back(l.error);
    }
    double smin_lo = base.sigma_min_lower, smax_up = base.sigma_max_upper;
    double velocity = geo.velocity;  // baseline; flips: fb.xp_velocity
    // Flips of ambiguous units, over sets whose units can be near zero together.
    std::vector<int>& live = live_;
    live.clear();
    for (size_t q = 0; q < g.ambiguous.size(); ++q)
      if (!g.ambiguous[q].pruned) live.push_back(static_cast<int>(q));
    out_->ambiguous += static_cast<int64_t>(live.size());
    double smax_hull = smax_up;
    if (!live.empty()) {
      const FlipBounds fb = Flips(g, live, M_, eps_, base, geo);
      velocity = std::max(velocity, fb.xp_velocity);
      smin_lo = std::min(smin_lo, fb.xp_sigma_min_lower);
      smax_up = std::max(smax_up, fb.xp_sigma_max_upper);
      smax_hull = std::max(smax_hull, fb.sigma_max_upper);
    }
    out_->sigma_max_hull_upper = std::max(out_->sigma_max_hull_upper, smax_hull);
    RegionRecord rec;
    rec.G = base.G;
    rec.c = g.c;
    rec.x0 = ctx_.x0;
    rec.sigma_min = base.sigma_min;
    rec.sigma_max = base.sigma_max;
    rec.max_distance = max_dist;
    rec.velocity_bound = velocity;
    rec.sigma_min_lower = smin_lo;
    rec.sigma_max_upper = smax_up;
    rec.meets_ball = meets;
    rec.jacobian_error = base.error;
    rec.sigma_min_upper = base.sigma_min_upper;
    rec.sigma_max_lower = base.sigma_max_lower;
    const int n = ctx_.options.candidates;
    auto keep = [&](std::vector<RegionRecord>* list, auto key) {
      if (static_cast<int>(list->size()) < n || key(rec) > key(list->back())) {
        if (rec.polygon.empty()) {
          rec.polygon = g.cell.vertices;
          for (int q : live) {
            const Ambiguous& a = g.ambiguous[q];
            AffineFunction2 f = a.form;  // oriented: baseline holds where f > tolerance
            if (!a.on) {
              f.value = -f.value;
              f.gradient = -f.gradient;
            }
            rec.undecided.push_back({f, a.tolerance});
          }
        }
        Keep(list, rec, n, key);
      }
    };
    keep(&out_->max_sigma_max_hull, [](const RegionRecord& r) { return r.sigma_max; });
    if (!meets) return;
    ++out_->regions_x_prime;
    out_->sigma_min_lower = std::min(out_->sigma_min_lower, smin_lo);
    out_->sigma_max_upper = std::max(out_->sigma_max_upper, smax_up);
    out_->velocity_upper = std::max(out_->velocity_upper, velocity);
    out_->kappa_upper = std::max(out_->kappa_upper, smin_lo > 0 ? Up(smax_up / smin_lo) : kInf);
    keep(&out_->min_sigma_min, [](const RegionRecord& r) { return -r.sigma_min; });
    keep(&out_->max_sigma_max, [](const RegionRecord& r) { return r.sigma_max; });
    keep(&out_->max_velocity, [](const RegionRecord& r) { return r.velocity_bound; });
    Rasterize(g, smin_lo);
  }

  // True when the convex hull of z, inflated by `spread`, provably misses the
  // open ball B(center, radius): a separating direction n with
  // n . (z_v - center) >= radius + spread for every vertex (|n| = 1 rounded up).
  bool ProvablyMisses(const std::vector<Eigen::Vector2d>& z, double spread) const {
    // Candidate direction: towards the nearest vertex or edge point.
    Eigen::Vector2d best = Eigen::Vector2d::Zero();
    double best_d = kInf;
    const size_t n = z.size();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d a = z[i] - ctx_.center, b = z[(i + 1) % n] - ctx_.center;
      const Eigen::Vector2d d = b - a;
      const double t = d.squaredNorm() > 0 ? std::clamp(-a.dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      const Eigen::Vector2d p = a + t * d;
      if (p.norm() < best_d) {
        best_d = p.norm();
        best = p;
      }
    }
    if (!(best_d > ctx_.radius)) return false;
    const Eigen::Vector2d dir = best / best_d;
    const double len_up = Up(dir.norm());
    const double need = Up(ctx_.radius + spread, 2);
    for (const auto& zi : z) {
      const Eigen::Vector2d a = zi - ctx_.center;
      const double s = dir.dot(a);
      const double err = Gamma(4) * (std::abs(dir.x() * a.x()) + std::abs(dir.y() * a.y())) +
                         Gamma(2) * (zi.cwiseAbs() + ctx_.center.cwiseAbs()).norm();
      if (!(RoundDown(s - err, 2) / len_up >= need)) return false;
    }
    return true;
  }

  // False when no point of the cell where every flip of `cs` (f <= t) is
  // possible maps into B(c, r): the cell is clipped by the constraints (each
  // shifted by its gradient times the cell's inflation, so that the clipped
  // polygon, inflated, still covers every such point: verify/convex_cell.h)
  // and the clipped part's image is tested against the ball exactly as a
  // whole cell's is. True (the flips count) whenever that is not proved.
  bool FlipsMayMeetBall(const Region& g, const std::vector<std::pair<AffineFunction2, double>>& cs) const {
    if (geo_now_->inside) return true;
    ConvexCell part = g.cell;
    for (const auto& [f, t] : cs) {
      const double shift = Up(t + f.gradient.norm() * (1 + 2 * u) * part.inflation, 4);
      AffineFunction2 h = f;
      h.value = std::nextafter(f.value - shift, -kInf);  // <= f.value - shift exactly
      CellSplit s = SplitCell(part, h);
      if (!s.nonpositive) return false;  // h > 0 on the polygon: f > t on the inflated part
      part = std::move(*s.nonpositive);
    }
    std::vector<Eigen::Vector2d> z;
    z.reserve(part.vertices.size());
    for (const auto& v : part.vertices) z.push_back(g.c + g.A * (v - ctx_.x0));
    return !ProvablyMisses(z, ImageSpread(g, part.inflation, RadiusAbout(part, ctx_.x0)));
  }

  struct FlipBounds {
    double sigma_max_upper = 0;                                // over the whole cell (the hull)
    double xp_sigma_min_lower = kInf, xp_sigma_max_upper = 0;  // flips possible in X' only
    double xp_velocity = 0;
  };

  FlipBounds Flips(const Region& g, const std::vector<int>& live, const std::vector<const Eigen::Matrix2d*>& M,
                   const std::vector<double>& eps, const ProductBounds& base, const Geometry& geo) {
    const bool meets = geo.meets;
    const double max_dist = geo.max_dist;
    geo_now_ = &geo;
    FlipBounds fb;
    const size_t k = live.size();
    // Pairwise compatibility: both units can be on their other side at one point.
    std::vector<char>& ok_flat = ok_;  // k x k, row-major (scratch member)
    ok_flat.assign(k * k, 1);
    auto ok = [&](size_t a, size_t b) -> char& { return ok_flat[a * k + b]; };
    auto flip_form = [&](const Ambiguous& a) {
      // Flippable where pre_exact has the other sign: baseline on -> form <= tol; off -> -form <= tol.
      AffineFunction2 f = a.form;
      if (!a.on) {
        f.value = -f.value;
        f.gradient = -f.gradient;
      }
      return f;
    };
    auto constraint = [&](size_t a) {
      const Ambiguous& x = g.ambiguous[live[a]];
      return std::pair<AffineFunction2, double>{flip_form(x), x.tolerance};
    };
    for (size_t a = 0; a < k; ++a)
      for (size_t b = a + 1; b < k; ++b) {
        const std::array<std::pair<AffineFunction2, double>, 2> pair = {constraint(a), constraint(b)};
        ok(a, b) = ok(b, a) = JointlyFeasible(g.cell, pair.data(), pair.size());
      }
    // Triples, on demand (Helly: pairs and triples with the cell refute any set).
    std::map<std::array<int, 3>, bool> triples;
    auto triple_ok = [&](int a, int b, int c) {
      std::array<int, 3> key{a, b, c};
      std::sort(key.begin(), key.end());
      auto it = triples.find(key);
      if (it != triples.end()) return it->second;
      const std::array<std::pair<AffineFunction2, double>, 3> three = {constraint(key[0]), constraint(key[1]),
                                                                       constraint(key[2])};
      const bool f = JointlyFeasible(g.cell, three.data(), three.size());
      triples.emplace(key, f);
      return f;
    };
    // Enumerate compatible sets (cliques) depth-first, each set once.
    std::vector<int> set;
    int64_t visited = 0;
    bool overflow = false;
    std::vector<Approx2> flipped(g.layers.size());
    std::function<void(size_t)> dfs = [&](size_t start) {
      for (size_t a = start; a < k && !overflow; ++a) {
        bool compatible = true;
        for (int b : set) compatible &= ok(a, static_cast<size_t>(b)) != 0;
        for (size_t p = 0; p < set.size() && compatible; ++p)
          for (size_t q = p + 1; q < set.size() && compatible; ++q)
            compatible &= triple_ok(static_cast<int>(a), set[p], set[q]);
        if (!compatible) continue;
        set.push_back(static_cast<int>(a));
        if (++visited > ctx_.options.max_flip_sets) {
          overflow = true;
          return;
        }
        Evaluate(g, live, set, M, eps, base, meets, max_dist, constraint, &fb);
        dfs(a + 1);
        set.pop_back();
      }
    };
    dfs(0);
    out_->flip_sets += visited;
    if (overflow) {
      // Too many patterns: every layer pattern has mu_k <= sigma(J_k) <= nu_k (BiLipNet construction).
      ++out_->fallback;
      double mu = 1, nu = 1;
      for (int q = 0; q < ctx_.net->depth(); ++q) {
        mu *= ctx_.net->mon_layers()[q].mu - ctx_.w->mon[q].mu;
        nu *= ctx_.w->mon[q].nu_upper;
      }
      const double lo = RoundDown(mu, 2 * ctx_.net->depth() + 2), hi = Up(nu, 2 * ctx_.net->depth() + 2);
      fb.sigma_max_upper = std::max(fb.sigma_max_upper, hi);
      if (meets) {
        fb.xp_sigma_min_lower = std::min(fb.xp_sigma_min_lower, lo);
        fb.xp_sigma_max_upper = std::max(fb.xp_sigma_max_upper, hi);
        fb.xp_velocity = std::max(fb.xp_velocity, Up((ctx_.radius + max_dist) / lo));
      }
    }
    return fb;
  }

  // Bounds of one flip set (indices into `live`).
  template <typename Constraint>
  void Evaluate(const Region& g, const std::vector<int>& live, const std::vector<int>& set,
                const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps, const ProductBounds& base,
                bool meets, double max_dist, const Constraint& constraint, FlipBounds* fb) {
    // Layers touched by the set (scratch members: no allocation per set).
    std::vector<int>& layers = layers_;
    layers.clear();
    for (int a : set) {
      const int L = g.ambiguous[live[a]].layer;
      if (std::find(layers.begin(), layers.end(), L) == layers.end()) layers.push_back(L);
    }
    std::vector<const Eigen::Matrix2d*>& Mf = Mf_;
    std::vector<double>& ef = ef_;
    Mf = M;
    ef = eps;
    std::vector<Approx2>& storage = storage_;
    storage.resize(layers.size());
    std::vector<size_t>& changed = changed_;
    std::vector<double>& delta = delta_;  // ||J'_exact - J_exact|| bounds of the changed layers
    changed.clear();
    delta.clear();
    for (size_t t = 0; t < layers.size(); ++t) {
      std::vector<int>& flip = flip_;
      flip.clear();
      for (int a : set)
        if (g.ambiguous[live[a]].layer == layers[t]) flip.push_back(live[a]);
      std::sort(flip.begin(), flip.end());  // creation order = sublayer order
      size_t pos = 0;
      while (!(g.layers[pos].mon && g.layers[pos].layer == layers[t])) ++pos;
      storage[t] = FlippedLayer(g.layers[pos], g.ambiguous, g.cross, flip);
      Mf[pos] = &storage[t].m;
      ef[pos] = storage[t].e;
      changed.push_back(pos);
      delta.push_back(Up((storage[t].m - g.layers[pos].J).norm() + storage[t].e + eps[pos]));
    }
    // Cheap screen, one changed layer t: G_S,exact - G_exact = S_ex (J'_t,ex - J_t,ex) Q_ex
    // exactly, with |S_ex| <= |S_{t+1}| + (sum_{j>t} Weyl_j) / sigma_min(Q_{t+1}) + h.o.
    // (S_ex - S = sum_j S_{j+1} D_j M_{j-1..t+1}, and |M_{j-1..t+1}| <= |Q_j| / sigma_min(Q_{t+1}))
    // and |Q_ex| alike. Several changed layers: always the precise bound.
    double up_crude = kInf, lo_crude = -kInf;
    if (changed.size() == 1) {
      // G_S = G + S (J'_t - J_t) Q, all factors computed: its singular values lie
      // within the errors of G, of S and Q (first order, as above: S_ex - S =
      // sum_{j>t} S_{j+1} D_j M_{j-1..t+1} with |M_{j-1..t+1}| <= |Q_j| / sigma_min(Q_{t+1}))
      // and of J'_t - J_t; the rounding of the 2 x 2 products and sums.
      const size_t t = changed[0], D = M.size();
      double after = 0, before = 0;
      for (size_t q = t + 1; q < D; ++q) after += base.first[q];
      for (size_t q = 0; q < t; ++q) before += base.first[q];
      const double eS = (t + 1 < D ? after / base.sQ_min[t + 1] : 0.0) + base.higher_any;
      const double eQ = (t > 0 ? before / base.sS_min[t - 1] : 0.0) + base.higher_any;
      const Eigen::Matrix2d dJ = storage[0].m - g.layers[t].J;
      const double ndJ = dJ.norm() * (1 + 4 * u), edJ = storage[0].e + eps[t] + 2 * u * ndJ;
      const Eigen::Matrix2d GS = base.G + base.S[t] * dJ * base.Q[t];
      const double nS = base.nS[t], nQ = base.nQ[t];
      const double direct = nS * ndJ * nQ;
      const double err = Up(base.error + (nS + eS) * (ndJ + edJ) * (nQ + eQ) - direct * (1 - 8 * u) +
                                Gamma(8) * (direct + base.G.norm() + GS.norm()),
                            8);
      const auto [smax, smin] = SingularValues2(GS);
      up_crude = Up(smax * (1 + 16 * u) + err, 2);
      lo_crude = RoundDown(smin * (1 - 16 * u) - err, 2);
      crude_.G = GS;
      crude_.sigma_min = smin;
      crude_.error = err;
    } else {
      // Several changed layers: the product in double with its Weyl bound.
      crude_ = BoundProductFast(Mf, ef);
      up_crude = crude_.sigma_max_upper;
      lo_crude = crude_.sigma_min_lower;
    }
    crude_.sigma_min_lower = std::max(0.0, lo_crude);
    // A set matters only if it can move an aggregate: beyond what the tile's
    // regions (baselines included) already contribute and beyond the sampled hints.
    const double hull_max = std::max(ctx_.sigma_max_hull_hint, out_->sigma_max_hull_upper);
    const double xp_max = std::max(ctx_.sigma_max_hint, out_->sigma_max_upper);
    const double xp_min = std::min(ctx_.sigma_min_hint, out_->sigma_min_lower);
    const double xp_vel = std::max(ctx_.velocity_hint, out_->velocity_upper);
    const bool matters_max = up_crude > hull_max || (meets && up_crude > xp_max);
    // The simple velocity bound first; the tight one (long double) only where it could matter.
    double vel = meets && lo_crude > 0 ? Up((ctx_.radius + max_dist) / lo_crude) : meets ? kInf : 0.0;
    if (meets && vel > xp_vel) vel = Velocity(crude_, *geo_now_);
    const bool matters_min = meets && (lo_crude < xp_min || vel > xp_vel);
    double up = up_crude, lo = std::max(0.0, lo_crude);
    if (matters_max || matters_min) {
      const ProductBounds pb = BoundProduct(Mf, ef);
      ++out_->flip_sets_precise;
      up = pb.sigma_max_upper;
      lo = pb.sigma_min_lower;
      if (meets) vel = Velocity(pb, *geo_now_);
    }
    fb->sigma_max_upper = std::max(fb->sigma_max_upper, up);
    // For X' the set counts only if its flips can happen at a point of X' (the
    // cell's image near the ball): refuted against any half-plane containing the ball.
    if (!meets) return;
    const bool extreme = up > xp_max || lo < xp_min || vel > xp_vel;
    if (!extreme) {  // moves nothing: the aggregates already cover it
      fb->xp_sigma_max_upper = std::max(fb->xp_sigma_max_upper, up);
      fb->xp_sigma_min_lower = std::min(fb->xp_sigma_min_lower, lo);
      fb->xp_velocity = std::max(fb->xp_velocity, vel);
      return;
    }
    cs_.clear();
    for (int a : set) cs_.push_back(constraint(static_cast<size_t>(a)));
    if (!FlipsMayMeetBall(g, cs_)) return;
    fb->xp_sigma_max_upper = std::max(fb->xp_sigma_max_upper, up);
    fb->xp_sigma_min_lower = std::min(fb->xp_sigma_min_lower, lo);
    fb->xp_velocity = std::max(fb->xp_velocity, vel);
  }

  void Rasterize(const Region& g, double sigma_min_lower) {
    if (raster_.nx == 0) return;
    // Pixel centres (world) inside the cell polygon (model): approximate, for figures only.
    Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
    std::vector<Eigen::Vector2d> w;
    for (const auto& v : g.cell.vertices) {
      w.push_back(normalization_.ToWorld(Eigen::VectorXd(v)));
      lo = lo.cwiseMin(w.back());
      hi = hi.cwiseMax(w.back());
    }
    const Eigen::Vector2d step((raster_.hi.x() - raster_.lo.x()) / raster_.nx,
                               (raster_.hi.y() - raster_.lo.y()) / raster_.ny);
    const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - raster_.lo.x()) / step.x() - 0.5)));
    const int i1 = std::min(raster_.nx - 1, static_cast<int>(std::ceil((hi.x() - raster_.lo.x()) / step.x() - 0.5)));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - raster_.lo.y()) / step.y() - 0.5)));
    const int j1 = std::min(raster_.ny - 1, static_cast<int>(std::ceil((hi.y() - raster_.lo.y()) / step.y() - 0.5)));
    const size_t n = w.size();
    for (int jj = j0; jj <= j1; ++jj)
      for (int ii = i0; ii <= i1; ++ii) {
        const Eigen::Vector2d p(raster_.lo.x() + (ii + 0.5) * step.x(), raster_.lo.y() + (jj + 0.5) * step.y());
        bool inside = n >= 3;
        for (size_t q = 0; q < n && inside; ++q) {
          const Eigen::Vector2d a = w[q], b = w[(q + 1) % n];
          inside = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x() >= 0;
        }
        if (inside) out_->raster.push_back({jj * raster_.nx + ii, sigma_min_lower});
      }
  }

  const Context& ctx_;
  const Normalization& normalization_;
  const RegionEnumerationResult::Raster& raster_;
  RegionTile* out_;
  std::vector<std::pair<AffineFunction2, double>> cs_;
  std::vector<ProductBounds> base_;
  ProductBounds crude_;
  const Geometry* geo_now_ = nullptr;
  std::vector<int> layers_, flip_;
  std::vector<char> ok_;   // Flips: pairwise compatibility of the live units
  std::vector<int> live_;  // Flip: the cell's ambiguous units not pruned
  std::vector<const Eigen::Matrix2d*> Mf_;
  std::vector<double> ef_, delta_;
  std::vector<Approx2> storage_;
  std::vector<size_t> changed_;
  std::vector<Geometry> geo_;
  std::vector<Eigen::Vector2d> z_;
  std::vector<const Eigen::Matrix2d*> M_;
  std::vector<double> eps_;
};

// The network from layer `from` on, for a batch of regions. Batches larger
// than kChunk continue in chunks, one after another: memory stays bounded by
// the chunk, and each chunk's products are still wide enough for GEMM.
constexpr size_t kChunk = 1024;

bool Process(const Context& ctx, const Normalization& normalization, const RegionEnumerationResult::Raster& raster,
             std::vector<Region> regions, int from, std::atomic<int64_t>* budget,
             std::chrono::steady_clock::time_point deadline, RegionTile* out) {
  const BiLipNet& net = *ctx.net;
  for (int k = from; k < net.depth(); ++k) {
    if (regions.size() > kChunk) {
      for (size_t at = 0; at < regions.size(); at += kChunk) {
        std::vector<Region> chunk(std::make_move_iterator(regions.begin() + static_cast<std::ptrdiff_t>(at)),
                                  std::make_move_iterator(regions.begin() + static_cast<std::ptrdiff_t>(std::min(
                                                                                regions.size(), at + kChunk))));
        if (!Process(ctx, normalization, raster, std::move(chunk), k, budget, deadline, out)) return false;
      }
      return true;
    }
    for (Region& g : regions) ApplyUni(net.uni_layers()[k], ctx.w->uni[k], 2 * k, &g);
    const int64_t before = static_cast<int64_t>(regions.size());
    regions = MonStep(ctx, k).Run(std::move(regions));
    const int64_t grown = static_cast<int64_t>(regions.size()) - before;
    if (budget->fetch_sub(grown) - grown < 0 || std::chrono::steady_clock::now() > deadline) {
      out->complete = false;
      return false;
    }
  }
  for (Region& g : regions) ApplyUni(net.uni_layers()[net.depth()], ctx.w->uni[net.depth()], 2 * net.depth(), &g);
  Finisher(ctx, normalization, raster, out).FinishAll(regions);
  return true;
}

// Whole-network pass of one tile.
void ProcessTile(const Context& ctx, const Normalization& normalization, const RegionEnumerationResult::Raster& raster,
                 const ConvexCell& tile, std::atomic<int64_t>* budget, std::chrono::steady_clock::time_point deadline,
                 RegionTile* out) {
  Region start;
  start.cell = tile;
  start.R = RadiusAbout(tile, ctx.x0);
  start.c = ctx.x0;  // the input itself: y(x) = x0 + I (x - x0), exact
  start.A.setIdentity();
  std::vector<Region> regions;
  regions.push_back(std::move(start));
  Process(ctx, normalization, raster, std::move(regions), 0, budget, deadline, out);
}

}  // namespace

bool RegionEnumerationOptions::IsValid(std::string* error) const {
  if (!(tiles_per_axis >= 1 && tiles_per_axis <= 1024))
    return Invalid(error, "RegionEnumerationOptions::tiles_per_axis must be in [1, 1024]");
  if (!(max_regions >= 1)) return Invalid(error, "RegionEnumerationOptions::max_regions must be >= 1");
  if (!(time_limit_seconds > 0)) return Invalid(error, "RegionEnumerationOptions::time_limit_seconds must be > 0");
  if (!(max_flip_sets >= 0)) return Invalid(error, "RegionEnumerationOptions::max_flip_sets must be >= 0");
  if (!(candidates >= 1)) return Invalid(error, "RegionEnumerationOptions::candidates must be >= 1");
  if (!(raster >= 0 && raster <= 4096)) return Invalid(error, "RegionEnumerationOptions::raster must be in [0, 4096]");
  if (!(tile_shard.count >= 1 && tile_shard.index >= 1 && tile_shard.index <= tile_shard.count))
    return Invalid(error, "RegionEnumerationOptions::tile_shard needs 1 <= index <= count");
  return true;
}

std::pair<double, double> SingularValues2(const Eigen::Matrix2d& G) {
  return Sv2<double>(G(0, 0), G(0, 1), G(1, 0), G(1, 1));
}

RegionEnumerationResult EnumerateRegions(const ReluBiLipNetEnclosure& enclosure,
                                         const std::vector<Eigen::Vector2d>& domain_world,
                                         const Normalization& normalization, const Eigen::Vector2d& center,
                                         double radius, const RegionEnumerationOptions& options) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(enclosure.net().dim() == 2);
  DC_THROW_UNLESS(!domain_world.empty());
  DC_THROW_UNLESS(radius > 0);
  const auto start = std::chrono::steady_clock::now();
  const BiLipNet& net = enclosure.net();
  RegionEnumerationResult result;

  // The domain in model coordinates: the exact image of each world vertex is
  // within its normalisation error of the computed one.
  ConvexCell domain;
  double rho0 = 0;
  std::vector<Eigen::Vector2d> model;
  Eigen::Vector2d wlo = domain_world[0], whi = domain_world[0];
  for (const auto& v : domain_world) {
    model.push_back(normalization.ToModel(Eigen::VectorXd(v)));
    rho0 = std::max(rho0, NormalizationError(normalization, v));
    wlo = wlo.cwiseMin(v);
    whi = whi.cwiseMax(v);
  }
  domain.vertices = ConvexPosition(model);
  domain.inflation = Up(rho0);

  // Sampling pre-pass: attained values the flip screens compare against.
  Context ctx;
  ctx.net = &net;
  ctx.w = &enclosure.weights();
  ctx.center = center;
  ctx.radius = radius;
  ctx.options = options;
  {
    const int S = 64;
    PointBatch x(2, S * S), y;
    Eigen::MatrixXd J;
    Eigen::Vector2d mlo = domain.vertices[0], mhi = domain.vertices[0];
    for (const auto& v : domain.vertices) {
      mlo = mlo.cwiseMin(v);
      mhi = mhi.cwiseMax(v);
    }
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S; ++j)
        x.col(i * S + j) = mlo + Eigen::Vector2d((i + 0.5) / S * (mhi - mlo).x(), (j + 0.5) / S * (mhi - mlo).y());
    net.EvaluateWithJacobian(x, &y, &J);
    for (int q = 0; q < S * S; ++q) {
      bool inside = true;  // in the domain polygon (approximate: hints only)
      for (size_t e = 0; e < domain.vertices.size() && inside && domain.vertices.size() >= 3; ++e) {
        const Eigen::Vector2d a = domain.vertices[e], b = domain.vertices[(e + 1) % domain.vertices.size()];
        inside = (b - a).x() * (x.col(q) - a).y() - (b - a).y() * (x.col(q) - a).x() >= 0;
      }
      if (!inside) continue;
      ++result.sampled.points;
      const Eigen::Map<const Eigen::Matrix2d> G(J.col(q).data());
      const auto [smax, smin] = SingularValues2(G);
      ctx.sigma_max_hull_hint = std::max(ctx.sigma_max_hull_hint, smax);
      const double d = (y.col(q) - center).norm();
      if (d >= radius) continue;
      ++result.sampled.points_x_prime;
      ctx.sigma_max_hint = std::max(ctx.sigma_max_hint, smax);
      ctx.sigma_min_hint = std::min(ctx.sigma_min_hint, smin);
      // An attained value (hints must not exceed the final bounds): the goal
      // c +- r u, u the direction G^{-1} stretches most.
      if (smin > 0) {
        const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G, Eigen::ComputeFullU);
        const Eigen::Matrix2d Gi = G.inverse();
        for (double sign : {1.0, -1.0}) {
          const Eigen::Vector2d f = Gi * (center + sign * radius * svd.matrixU().col(1) - y.col(q));
          ctx.velocity_hint = std::max(ctx.velocity_hint, f.norm() * (1 - 1e-9));
          result.sampled.velocity = std::max(result.sampled.velocity, f.norm());
          result.sampled.velocity_world =
              std::max(result.sampled.velocity_world, f.cwiseQuotient(normalization.scale.head<2>()).norm());
        }
      }
    }
    result.sampled.sigma_min = std::isfinite(ctx.sigma_min_hint) ? ctx.sigma_min_hint : 0.0;
    result.sampled.sigma_max = ctx.sigma_max_hint;
    result.sampled.sigma_max_hull = ctx.sigma_max_hull_hint;
  }

  // Tiles: the domain cut by a grid of axis-parallel lines (model coordinates).
  Eigen::Vector2d lo = domain.vertices[0], hi = domain.vertices[0];
  for (const auto& v : domain.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const int T = options.tiles_per_axis;
  std::vector<ConvexCell> tiles{domain};
  for (int axis = 0; axis < 2; ++axis)
    for (int t = 1; t < T; ++t) {
      const double at = lo(axis) + (hi(axis) - lo(axis)) * t / T;
      AffineFunction2 f;
      f.value = -at;
      f.gradient(axis) = 1.0;
      std::vector<ConvexCell> next;
      for (auto& c : tiles) {
        CellSplit s = SplitCell(c, f);
        if (s.nonnegative) next.push_back(std::move(*s.nonnegative));
        if (s.nonpositive) next.push_back(std::move(*s.nonpositive));
      }
      tiles.swap(next);
    }
  if (options.raster > 0) {
    result.raster.lo = wlo;
    result.raster.hi = whi;
    result.raster.nx = result.raster.ny = options.raster;
    result.raster.sigma_min.assign(static_cast<size_t>(options.raster) * options.raster,
                                   std::numeric_limits<double>::quiet_NaN());
  }
  std::vector<RegionTile> parts(tiles.size());
  result.tiles_total = static_cast<int>(tiles.size());
  // Tiles another process enumerated (the shards of a split run) are taken as
  // they are; they must be this domain's tiles, each once.
  std::vector<char> given(tiles.size(), 0);
  if (options.precomputed_tiles)
    for (const RegionTile& p : *options.precomputed_tiles) {
      if (p.index < 0 || p.index >= result.tiles_total || given[p.index])
        ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) + " is not one of the " +
                       std::to_string(result.tiles_total) + " tiles, or given twice");
      for (const auto& px : p.raster)
        if (px.first < 0 || static_cast<size_t>(px.first) >= result.raster.sigma_min.size())
          ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) + " has raster pixel " +
                         std::to_string(px.first) + " outside the " + std::to_string(result.raster.sigma_min.size()) +
                         "-pixel raster");
      // Its records' cells lie in this tile (a tile relabelled with another's
      // index would stand for a tile it is not; the cells are computed, so
      // the margin is a thousandth of the tile, far above their rounding).
      const ConvexCell& cell = tiles[static_cast<size_t>(p.index)];
      const size_t nv = cell.vertices.size();
      double diameter = 0;
      for (const auto& a : cell.vertices)
        for (const auto& b : cell.vertices) diameter = std::max(diameter, (a - b).norm());
      const double margin = cell.inflation + 1e-3 * diameter + 1e-12;
      for (const auto* list : {&p.min_sigma_min, &p.max_sigma_max, &p.max_sigma_max_hull, &p.max_velocity})
        for (const RegionRecord& r : *list)
          for (const Eigen::Vector2d& v : r.polygon) {
            bool inside = true;
            for (size_t k = 0; nv >= 3 && k < nv && inside; ++k) {
              const Eigen::Vector2d a = cell.vertices[k], e = cell.vertices[(k + 1) % nv] - a;
              const double cross = e.x() * (v.y() - a.y()) - e.y() * (v.x() - a.x());
              inside = !(cross < -margin * e.norm());
            }
            if (!inside)
              ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) +
                             ": a record's cell lies outside this tile (a relabelled or edited tile)");
          }
      given[p.index] = 1;
      parts[p.index] = p;
    }
  std::atomic<int64_t> budget{options.max_regions};
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(options.time_limit_seconds));
  std::mutex progress_mutex;  // the progress display only: results do not depend on it
  int64_t tiles_done = 0, regions_done = 0;
  tbb::parallel_for(size_t{0}, tiles.size(), [&](size_t t) {
    parts[t].index = static_cast<int>(t);
    if (given[t]) return;
    if (!options.tile_shard.Contains(static_cast<int>(t))) {
      parts[t].complete = false;  // another shard's: nothing is known of it here
      return;
    }
    Context local = ctx;
    // Forms are written about the tile's centre: small |x - x0| keeps the bounds small.
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const auto& v : tiles[t].vertices) sum += v;
    local.x0 = sum / static_cast<double>(tiles[t].vertices.size());
    ProcessTile(local, normalization, result.raster, tiles[t], &budget, deadline, &parts[t]);
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      regions_done += parts[t].regions;
      ProgressUpdate u{"local constants (tiles)", ++tiles_done, static_cast<int64_t>(tiles.size()), NAN, NAN};
      u.count = regions_done;
      u.count_name = "regions";
      options.progress(u);
    }
  });

  // Merge in tile order: the result does not depend on thread timing.
  result.complete = true;
  result.sigma_min_lower = kInf;
  const int n = options.candidates;
  for (const RegionTile& p : parts) {
    result.complete &= p.complete;
    result.regions += p.regions;
    result.regions_x_prime += p.regions_x_prime;
    result.ambiguous_units += p.ambiguous;
    result.flip_sets += p.flip_sets;
    result.flip_sets_precise += p.flip_sets_precise;
    result.fallback_regions += p.fallback;
    result.max_jacobian_error = std::max(result.max_jacobian_error, p.max_jacobian_error);
    result.sigma_min_lower = std::min(result.sigma_min_lower, p.sigma_min_lower);
    result.sigma_max_upper = std::max(result.sigma_max_upper, p.sigma_max_upper);
    result.sigma_max_hull_upper = std::max(result.sigma_max_hull_upper, p.sigma_max_hull_upper);
    result.velocity_factor_upper = std::max(result.velocity_factor_upper, p.velocity_upper);
    result.kappa_region_upper = std::max(result.kappa_region_upper, p.kappa_upper);
    result.x_prime_area_upper = Up(result.x_prime_area_upper + p.x_prime_area_upper, 1);
    result.outside_area_upper = Up(result.outside_area_upper + p.outside_area_upper, 1);
    for (const auto& r : p.min_sigma_min) Keep(&result.min_sigma_min, r, n, [](const auto& a) { return -a.sigma_min; });
    for (const auto& r : p.max_sigma_max) Keep(&result.max_sigma_max, r, n, [](const auto& a) { return a.sigma_max; });
    for (const auto& r : p.max_sigma_max_hull)
      Keep(&result.max_sigma_max_hull, r, n, [](const auto& a) { return a.sigma_max; });
    for (const auto& r : p.max_velocity)
      Keep(&result.max_velocity, r, n, [](const auto& a) { return a.velocity_bound; });
    for (const auto& [pixel, value] : p.raster) {
      double& cell = result.raster.sigma_min[pixel];
      cell = std::isnan(cell) ? value : std::min(cell, value);
    }
  }
  if (options.keep_tiles)
    for (size_t t = 0; t < parts.size(); ++t)
      if (!given[t] && options.tile_shard.Contains(static_cast<int>(t))) result.tiles.push_back(parts[t]);
  if (!result.complete) {
    // Incomplete: nothing is proved about cells never reached.
    result.sigma_min_lower = 0;
    result.sigma_max_upper = kInf;
    result.sigma_max_hull_upper = kInf;
    result.velocity_factor_upper = kInf;
    result.kappa_region_upper = kInf;
    result.x_prime_area_upper = kInf;
    result.outside_area_upper = kInf;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace diffeocert::verify
