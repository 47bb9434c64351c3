#include <diffeocert/verify/weight_error.h>

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>

#include <diffeocert/src/accurate_product.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/norm_bound.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

using Ld = long double;
using MatLd = MatrixX<Ld>;

// Sum of squares by pairwise summation: relative error <= gamma_{ceil(log2 N)+1}.
Ld PairwiseSquares(const Ld* p, Eigen::Index n) {
  if (n <= 8) {
    Ld s = 0;
    for (Eigen::Index i = 0; i < n; ++i) s += p[i] * p[i];
    return s;
  }
  const Eigen::Index h = n / 2;
  return PairwiseSquares(p, h) + PairwiseSquares(p + h, n - h);
}

// A long-double value with a bound on its distance to the exact value.
struct Tracked {
  MatLd v;
  Ld e = 0;  // ||exact - v||_2 <= e
};

// A double matrix (a Cayley output or a block of one: the engine's own
// weights) with a bound on its distance to the exact value.
struct TrackedDouble {
  Eigen::MatrixXd v;
  Ld e = 0;      // ||exact - v||_2 <= e
  Ld norm2 = 0;  // an upper bound of ||v||_2
};

struct TrackedScalar {
  Ld v = 0;
  Ld e = 0;  // |exact - v| <= e
};

// Frobenius norm, rounded up (its own relative error is < 1e-15 in long double).
Ld NormUp(const MatLd& m) {
  const Ld s = m.size() ? PairwiseSquares(m.data(), m.size()) : 0;
  return std::sqrt(s) * (1 + 1e-15L);
}

// The product of two double matrices in long double: the error-free split
// product (src/accurate_product.h: three double GEMMs on the fixed-order
// kernels, error ~1e-20 relative; an x87 long double GEMM cost more), its two
// parts summed once in long double. Propagated errors use spectral bounds
// (near-orthogonal factors have norm ~1, not sqrt(n)).
Tracked Product(const TrackedDouble& a, const TrackedDouble& b) {
  Tracked out;
  const AccurateMatrix p = AccurateProduct(a.v, b.v);
  out.v = p.hi.cast<Ld>() + p.lo.cast<Ld>();
  const Ld round = static_cast<Ld>(p.err) + kUnitRoundoffLd * NormUp(out.v);
  out.e = a.norm2 * b.e + a.e * b.norm2 + a.e * b.e + round;
  return out;
}

Tracked Scale(const TrackedScalar& s, const Tracked& a) {
  Tracked out;
  out.v = s.v * a.v;
  const Ld na = NormUp(a.v);
  out.e = std::fabs(s.v) * a.e + s.e * (na + a.e) + kUnitRoundoffLd * std::fabs(s.v) * na;
  return out;
}

Tracked Combine(const Tracked& a, const Tracked& b, Ld sign) {
  Tracked out;
  out.v = a.v + sign * b.v;
  out.e = a.e + b.e + kUnitRoundoffLd * NormUp(out.v);
  return out;
}

double NormF(const Eigen::MatrixXd& m) { return FrobeniusNormUpper(m); }

// The least x with x <= a + b x, rounded up (b < 1/2; +inf otherwise): a bound
// that holds for a quantity bounded in terms of itself.
double FixedPointBound(double a, double b) {
  if (!(b < 0.5)) return std::numeric_limits<double>::infinity();
  return RoundUp(a / RoundDown(1 - b, 2), 4);
}

// An upper bound of the residual ||R - M D||_F (||R - D M||_F with d_on_left)
// of a solve D ~ M^{-1} R, for M = I + Z_hi + E with ||E||_F <= m_lo: E = R -
// D - Z_hi D in double (a fixed-order product; gamma_(k+4) of the magnitudes
// covers the product and the two differences). It ran in single precision
// while Eigen's double GEMM was the alternative (half its time); the
// fixed-order kernel's AVX-512 double product is faster than that, and its
// bound 1e9 times smaller.
double SolveResidualBound(const Eigen::MatrixXd& R, const Eigen::MatrixXd& D, const Eigen::MatrixXd& Z_hi, double m_lo,
                          bool d_on_left) {
  const double nD = NormF(D), k = static_cast<double>(Z_hi.rows());
  Eigen::MatrixXd E = R - D;
  if (d_on_left)
    FixedOrderProduct(D, Z_hi, E, ProductUpdate::kSubtract);
  else
    FixedOrderProduct(Z_hi, D, E, ProductUpdate::kSubtract);
  return RoundUp(
      NormF(E) + Gamma(k + 4) * (NormF(R) + nD + NormF(Z_hi) * nD) + (m_lo + kUnitRoundoff * NormF(Z_hi)) * nD, 8);
}

// The double-precision Cayley output Q (as the engine computed it) with a
// bound on ||Q - cayley_exact((s/||F||) F)||_2, from residuals: with
// Z = kappa (G - G^T) + kappa^2 H^T H of the raw matrix F = [G; H],
// (I+Z) Q_top = I - Z and Q_bot (I+Z) = -2 kappa H, and ||(I+Z)^{-1}||_2 <= 1
// (sym(I+Z) = I + kappa^2 H^T H >= I), so ||Q_top - Q_top_exact|| <=
// ||(I+Z) Q_top - (I-Z)|| and likewise for Q_bot. The residuals are formed
// with near-exact products (above); kappa = s / ||F|| in long double from an
// exact sum of the squares (float32 squares are exact in double).
TrackedDouble CheckedScaledCayley(const Eigen::MatrixXd& F_in, double s_in, const Eigen::MatrixXd& Q_double) {
  const bool transposed = F_in.cols() > F_in.rows();
  const Eigen::MatrixXd F = transposed ? Eigen::MatrixXd(F_in.transpose()) : F_in;
  const Eigen::MatrixXd Q = transposed ? Eigen::MatrixXd(Q_double.transpose()) : Q_double;
  const Eigen::Index m = F.rows(), n = F.cols();
  // kappa: squares summed with TwoSum (error ~ N u^2), then sqrt/division in long double.
  double sum = 0, comp = 0;
  for (Eigen::Index i = 0; i < F.size(); ++i) {
    const double x = F.data()[i] * F.data()[i];  // exact for float32 entries; else one rounding
    const double t = sum + x;
    const double z = t - sum;
    comp += (sum - (t - z)) + (x - z);
    sum = t;
  }
  const Ld ss = static_cast<Ld>(sum) + static_cast<Ld>(comp);
  const Ld kappa_ld = static_cast<Ld>(s_in) / std::sqrt(ss);
  // Relative error of kappa: the squares (u each if F is not float32), the
  // compensated sum (~N u^2), the conversion, sqrt and division (~3 u_ld).
  const double rel_kappa = Gamma(static_cast<double>(F.size())) * Gamma(static_cast<double>(F.size())) +
                           8 * static_cast<double>(kUnitRoundoffLd) +
                           (F.cast<float>().cast<double>() == F ? 0.0 : 2 * kUnitRoundoff);
  const double k_hi = static_cast<double>(kappa_ld);
  const double k_lo = static_cast<double>(kappa_ld - static_cast<Ld>(k_hi));
  const Ld k2_ld = kappa_ld * kappa_ld;
  const double k2_hi = static_cast<double>(k2_ld);
  const double k2_lo = static_cast<double>(k2_ld - static_cast<Ld>(k2_hi));
  const Eigen::MatrixXd G = F.topRows(n), H = F.bottomRows(m - n);
  // G - G^T = D + D_lo exactly (TwoSum's error term): D_lo is zero for
  // float32 entries of similar size, not for float64 or mixed magnitudes.
  const Eigen::MatrixXd Gt = G.transpose();
  const Eigen::MatrixXd D = G - Gt;
  Eigen::MatrixXd D_lo(n, n);
  for (Eigen::Index i = 0; i < D.size(); ++i) {
    const double a = G.data()[i], b = -Gt.data()[i], sd = D.data()[i];
    const double bv = sd - a;
    D_lo.data()[i] = (a - (sd - bv)) + (b - bv);
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  // Z = kappa D + kappa^2 Y with Y = H^T H, as Z_hi + Z_lo +- z_err.
  AccurateMatrix Y;
  if (m > n)
    Y = AccurateProduct(H.transpose(), H);
  else
    Y = {Eigen::MatrixXd::Zero(n, n), Eigen::MatrixXd::Zero(n, n), 0.0};
  Eigen::MatrixXd Z_hi(n, n), Z_lo(n, n);
  double z_round = 0;
  for (Eigen::Index i = 0; i < Z_hi.size(); ++i) {
    // kappa D: TwoProd (fma) exact; kappa^2 Y_hi likewise; the rest in plain arithmetic.
    const double d = D.data()[i], dl = D_lo.data()[i], y = Y.hi.data()[i], yl = Y.lo.data()[i];
    const double p1 = k_hi * d, e1 = std::fma(k_hi, d, -p1);
    const double p2 = k2_hi * y, e2 = std::fma(k2_hi, y, -p2);
    const double hi = p1 + p2;
    const double bv = hi - p1;
    const double e3 = (p1 - (hi - bv)) + (p2 - bv);  // TwoSum
    const double small = e1 + e2 + e3 + k_lo * d + k2_lo * y + k2_hi * yl + k_hi * dl;
    // Seven terms: gamma_7 < 8u of their magnitudes; the products of two
    // low parts (k_lo dl, k2_lo yl) are left out and added whole.
    z_round += (std::abs(e1) + std::abs(e2) + std::abs(e3) + std::abs(k_lo * d) + std::abs(k2_lo * y) +
                std::abs(k2_hi * yl) + std::abs(k_hi * dl)) *
                   8 * kUnitRoundoff +
               std::abs(k2_lo * yl) + std::abs(k_lo * dl);
    Z_hi.data()[i] = hi;
    Z_lo.data()[i] = small;
  }
  // |Z_exact - (Z_hi + Z_lo)|_F: kappa's error, Y's error, the roundings above.
  const double z_err =
      RoundUp(rel_kappa * (k_hi * (NormF(D) + NormF(D_lo)) + 2 * k2_hi * (NormF(Y.hi) + NormF(Y.lo))) * 1.01 +
                  (k2_hi * (1 + 2 * rel_kappa)) * Y.err + z_round,
              8);
  // Residual of the top block: R_t = Q_t - I + Z (Q_t + I).
  const Eigen::MatrixXd Qt = Q.topRows(n);
  // Qt + I exactly as QI + QI_lo (TwoSum on the diagonal).
  Eigen::MatrixXd QI = Qt + I, QI_lo = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double a = Qt(i, i), sd = QI(i, i), bv = sd - a;
    QI_lo(i, i) = (a - (sd - bv)) + (1.0 - bv);
  }
  // (Z_hi + Z_lo)(QI + QI_lo) in one near-exact product (the low parts cost no GEMM).
  const AccurateMatrix P = AccurateProduct(Z_hi, Z_lo, QI, QI_lo);
  // R_t = (Q_t - I) + Z (Q_t + I), summed error-free per entry (TwoSum) so
  // that only rounding of the ~1e-14 result and of the small terms remains.
  // ||Q_t + I||_2 <= ||Q_t||_2 + 1 <= 2 + ||Q_t - Q_t,exact||, the bound being
  // computed (solved for below), and <= its Frobenius norm (Q_t + I = QI + QI_lo
  // exactly), far smaller when Z is huge (scales of 1e30: Q_t ~ -I).
  const double nQI_frobenius = RoundUp(NormF(QI) + NormF(QI_lo), 2);
  const Eigen::MatrixXd& Pc = P.lo;
  Eigen::MatrixXd Rt(n, n);
  double rt_round2 = 0;
  for (Eigen::Index i = 0; i < Rt.size(); ++i) {
    const Eigen::Index r = i % n, c = i / n;
    // Q_t - I exactly as a + a_lo.
    const double q = Qt.data()[i], a = r == c ? q - 1.0 : q;
    double a_lo = 0;  // TwoSum(q, -1): q - 1 = a + a_lo exactly
    if (r == c) {
      const double bv0 = a - q;
      a_lo = (q - (a - bv0)) + (-1.0 - bv0);
    }
    const double b = P.hi.data()[i];
    const double sm = a + b, bv = sm - a, e = (a - (sm - bv)) + (b - bv);
    const double small = e + a_lo + Pc.data()[i];
    const double res = sm + small;
    Rt.data()[i] = res;
    const double re =
        kUnitRoundoff * std::abs(res) + 3 * kUnitRoundoff * (std::abs(e) + std::abs(a_lo) + std::abs(Pc.data()[i]));
    rt_round2 += re * re;
  }
  // Without Z's own error, which scales with ||Q_t + I||.
  const double err_t = RoundUp(std::sqrt(rt_round2) + P.err, 6);
  // Q_t - Q_t,exact = M^{-1} R_t,exact with M = I + Z_exact and ||M^{-1}|| <= 1:
  // for any D, ||M^{-1} R|| <= ||D|| + ||R - M D|| (the residual bounded
  // below). D = X R with X = (Q_t + I) / 2, the engine's own (I + Z)^{-1}
  // (Q_t = 2 (I + Z)^{-1} - I): one fixed-order product instead of an LU
  // factorisation and solve. Where Z is huge (weight scales of 1e30, Q_t ~ -I)
  // that X cancels to nothing, and the LU solve takes over (below).
  // beta >= ||M^{-1}||_2: 1 always; far less when Z is large (weight scales
  // of 1e30), from an approximate inverse X: ||M^{-1}|| <= ||X|| / (1 - ||I - X M||).
  double beta = 1;
  // The inverse is formed only where it can help: X M = I - E with ||E|| <= delta < 1 gives
  // ||X||_F >= (1 - delta) ||M^{-1}||_F >= (1 - delta) n / ||M||_F (as n = tr(M M^{-1}) <=
  // ||M||_F ||M^{-1}||_F), so beta's ||X||_F / (1 - delta) is >= 1 when ||M||_F <= n.
  const double m_norm_upper = RoundUp(NormF(I + Z_hi) + NormF(Z_lo) + z_err, 4);
  const bool large_z = m_norm_upper > static_cast<double>(n);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  if (large_z) lu.compute(I + Z_hi);
  const Eigen::MatrixXd X_engine = large_z ? Eigen::MatrixXd() : Eigen::MatrixXd(0.5 * QI);  // exact scaling
  if (large_z) {
    const Eigen::MatrixXd X = lu.inverse();
    const double nX = NormF(X);
    const double delta =
        RoundUp(NormF(I - X - X * Z_hi) +
                    Gamma(static_cast<double>(n) + 2) * (nX * NormF(Z_hi) + nX + std::sqrt(static_cast<double>(n))) +
                    nX * (NormF(Z_lo) + z_err),
                6);
    if (delta < 0.5) beta = std::min(1.0, RoundUp(nX / RoundDown(1 - delta, 2), 4));
  }
  Eigen::MatrixXd Dt(n, n);
  if (large_z)
    Dt = lu.solve(Rt);
  else
    FixedOrderProduct(X_engine, Rt, Dt);
  const double nD = NormF(Dt);
  const double m_lo = NormF(Z_lo) + z_err;  // ||M - (I + Z_hi)||_F
  // ||R - M D|| for D = fl(X R): X's own residual is the one just formed,
  // (Q_t - I) + Z (Q_t + I) = 2 (M X - I) + M QI_lo, so ||I - M X||_F <= eta =
  // (||R_t,exact|| + ||M|| ||QI_lo||) / 2, and R - M D = (I - M X) R - M E1 with
  // ||E1||_F <= gamma_n ||X||_F ||R||_F (the product's rounding): no product
  // needed (the LU's D has no such X: a residual product there). The floors:
  // halving a subnormal QI entry, and underflow in the product (n x n entries,
  // each off by < n 2^-1074).
  const double nRt = NormF(Rt), nX = large_z ? 0.0 : NormF(X_engine), gn = Gamma(static_cast<double>(n));
  const double tiny = static_cast<double>(n) * static_cast<double>(n) * std::numeric_limits<double>::denorm_min();
  const double eta =
      RoundUp((nRt + err_t + z_err * nQI_frobenius + m_norm_upper * NormF(QI_lo)) / 2 + m_norm_upper * tiny, 6);
  const double e1 = RoundUp(gn * nX * nRt + tiny, 3);
  const double et_res =
      large_z ? SolveResidualBound(Rt, Dt, Z_hi, m_lo, /*d_on_left=*/false) : RoundUp(eta * nRt + m_norm_upper * e1, 6);
  // ||M^{-1} R_exact|| <= ||Dt|| + ||M^{-1} (Rt - M Dt)|| + ||M^{-1} (R_exact - Rt)||, the last with
  // Z's error z_err ||Q_t + I||: et <= a + b et when ||Q_t + I|| <= 2 + et.
  const double et = std::min(RoundUp(nD + beta * (err_t + z_err * nQI_frobenius + et_res), 6),
                             FixedPointBound(nD + beta * (err_t + 2 * z_err + et_res), beta * z_err));
  double e2 = et * et;
  if (m > n) {
    // R_b = Q_b + Q_b Z + 2 kappa H (= (Q_b - Q_b,exact) M), summed error-free.
    const Eigen::MatrixXd Qb = Q.bottomRows(m - n);
    const AccurateMatrix B = AccurateProduct(Qb, Eigen::MatrixXd(), Z_hi, Z_lo);
    Eigen::MatrixXd K_hi(H.rows(), H.cols()), K_lo(H.rows(), H.cols());
    for (Eigen::Index i = 0; i < H.size(); ++i) {
      const double h2 = 2 * H.data()[i];  // exact
      K_hi.data()[i] = k_hi * h2;
      K_lo.data()[i] = std::fma(k_hi, h2, -K_hi.data()[i]) + k_lo * h2;
    }
    const double k_err = 2 * kUnitRoundoff * NormF(K_lo) + rel_kappa * 1.01 * NormF(K_hi);
    const Eigen::MatrixXd Bc = B.lo + K_lo;
    Eigen::MatrixXd Rb(Qb.rows(), Qb.cols());
    double rb_round2 = 0;
    for (Eigen::Index i = 0; i < Rb.size(); ++i) {
      const double a = Qb.data()[i], b = B.hi.data()[i], c = K_hi.data()[i];
      const double s1 = a + b, bv1 = s1 - a, e1 = (a - (s1 - bv1)) + (b - bv1);
      const double s2 = s1 + c, bv2 = s2 - s1, e2v = (s1 - (s2 - bv2)) + (c - bv2);
      const double small = e1 + e2v + Bc.data()[i];
      const double res = s2 + small;
      Rb.data()[i] = res;
      const double re =
          kUnitRoundoff * std::abs(res) + 3 * kUnitRoundoff * (std::abs(e1) + std::abs(e2v) + std::abs(Bc.data()[i]));
      rb_round2 += re * re;
    }
    // Without Z's own error, which scales with ||Q_b|| (below).
    const double err_b =
        RoundUp(std::sqrt(rb_round2) + B.err + k_err + 3 * kUnitRoundoff * (NormF(B.lo) + NormF(K_lo)), 6);
    // Q_b - Q_b,exact = R_b M^{-1}: D_b = R_b X (or the transposed solve, with the same factors).
    Eigen::MatrixXd Db(Rb.rows(), n);
    if (large_z) {
      const Eigen::MatrixXd DbT = lu.transpose().solve(Rb.transpose());
      Db = DbT.transpose();
    } else {
      FixedOrderProduct(Rb, X_engine, Db);
    }
    const double nDb = NormF(Db);
    // R_b - D_b M = R_b (I - X M) - E2 M, and I - X M = M^{-1} (I - M X) M:
    // ||I - X M||_F <= beta eta ||M||, ||E2||_F <= gamma_n ||R_b||_F ||X||_F.
    const double nRb = NormF(Rb);
    const double e_db = RoundUp(gn * nRb * nX + static_cast<double>(Rb.rows()) * tiny, 3);
    const double eb_res = large_z ? SolveResidualBound(Rb, Db, Z_hi, m_lo, /*d_on_left=*/true)
                                  : RoundUp(nRb * beta * eta * m_norm_upper + e_db * m_norm_upper, 6);
    // Z's error enters as z_err ||Q_b||, with ||Q_b|| <= ||Q_b||_F and <= 1 + eb.
    const double eb = std::min(RoundUp(nDb + beta * (err_b + z_err * NormF(Qb) + eb_res), 6),
                               FixedPointBound(nDb + beta * (err_b + z_err + eb_res), beta * z_err));
    e2 += eb * eb;
  }
  TrackedDouble out{Q_double, static_cast<Ld>(RoundUp(std::sqrt(e2), 4))};
  out.norm2 = 1 + out.e;  // the exact Cayley output has orthonormal columns
  return out;
}

// Bound on ||W_exact - W_double||_2 <= ||W_double - W_ld||_F + e.
double Distance(const Eigen::MatrixXd& w_double, const Tracked& w_ld) {
  const MatLd d = w_double.cast<Ld>() - w_ld.v;
  return static_cast<double>((NormUp(d) + w_ld.e) * (1 + 1e-12L)) + 1e-300;
}

}  // namespace

namespace {
std::atomic<int64_t> weight_error_bound_computations{0};
}  // namespace

int64_t WeightErrorBoundComputations() { return weight_error_bound_computations.load(); }

WeightErrorBounds BoundWeightErrors(const BiLipNet& net) {
  ++weight_error_bound_computations;
  WeightErrorBounds out;
  const BiLipNetParams& p = net.params();
  for (int k = 0; k <= net.depth(); ++k) {
    const UniLayer& L = net.uni_layers()[k];
    // The checked output is the engine's own R: its bound is the distance itself.
    const TrackedDouble R = CheckedScaledCayley(p.uni[k].W, p.uni[k].a, L.R);
    out.uni.push_back({static_cast<double>(R.e * (1 + 1e-12L)) + 1e-300, NormF(L.R), FrobeniusNormUpper(L.b)});
    out.max_error = std::max(out.max_error, out.uni.back().R);
  }
  out.mon.resize(net.depth());
  // Layers are independent: bound them in parallel.
  tbb::parallel_for(0, net.depth(), [&](int k) {
    const MonLayerParams& mp = p.mon[k];
    const MonLayer& L = net.mon_layers()[k];
    MonWeightError w;
    // mu, nu: exp/pow in long double, relative error a few ulps of long double.
    const Ld rel = 16 * kUnitRoundoffLd;
    TrackedScalar mu, nu;
    if (p.variant == BiLipVariant::kLogMuLogTau) {
      mu.v = std::exp(static_cast<Ld>(mp.logmu));
      nu.v = mu.v * std::exp(static_cast<Ld>(mp.logtau));
    } else {
      nu.v = std::exp(static_cast<Ld>(mp.lognu));
      mu.v = nu.v / std::pow(static_cast<Ld>(p.tau), 1.0L / p.depth());
    }
    mu.e = mu.v * rel;
    nu.e = nu.v * rel;
    TrackedScalar gam{nu.v - mu.v, mu.e + nu.e + kUnitRoundoffLd * (nu.v + mu.v)};
    // nu = mu exactly (logtau = 0, or tau = 1): gam = 0 and the layer is affine.
    const bool exact_zero_gap = p.variant == BiLipVariant::kLogMuLogTau ? mp.logtau == 0.0 : p.tau == 1.0;
    TrackedScalar s2, sh;
    if (exact_zero_gap) {
      s2 = sh = TrackedScalar{0, 0};
    } else if (gam.v > gam.e) {
      // sqrt is 1/(2 sqrt(x))-Lipschitz away from 0: |sqrt(a) - sqrt(b)| <= |a-b| / sqrt(min).
      const Ld gmin = gam.v - gam.e;
      s2 = {std::sqrt(2 * gam.v), 2 * gam.e / std::sqrt(2 * gmin) + rel * std::sqrt(2 * gam.v)};
      sh = {std::sqrt(gam.v / 2), (gam.e / 2) / std::sqrt(gmin / 2) + rel * std::sqrt(gam.v / 2)};
    } else {
      // gam within its own rounding of 0: both the exact and the computed
      // square roots lie in [0, sqrt(2 (gam + e))], a bound on their distance.
      const Ld g_hi = std::max<Ld>(0, gam.v + gam.e), g = std::max<Ld>(0, gam.v);
      s2 = {std::sqrt(2 * g), std::sqrt(2 * g_hi) * (1 + rel)};
      sh = {std::sqrt(g / 2), std::sqrt(g_hi / 2) * (1 + rel)};
    }
    w.mu = static_cast<double>(std::fabs(static_cast<Ld>(L.mu) - mu.v) + mu.e) * (1 + 1e-12) + 1e-300;
    w.nu_upper = static_cast<double>((nu.v + nu.e) * (1 + 1e-15L));

    const TrackedDouble QT = CheckedScaledCayley(mp.Fq, mp.fq, L.QT);
    const int n = static_cast<int>(mp.by.size());
    Tracked S{MatLd(n, L.hidden()), 0};
    Ld s_err2 = 0;
    TrackedDouble AT_prev;
    w.C.assign(L.units.size(), 0.0);
    w.C_norm_upper.assign(L.units.size(), 0.0);
    for (size_t j = 0; j < L.units.size(); ++j) {
      const int nj = L.units[j], off = L.offsets[j];
      const TrackedDouble ABT = CheckedScaledCayley(mp.Fab[j], mp.fab[j], L.ABT[j]);
      TrackedDouble AT{ABT.v.topRows(nj), ABT.e, ABT.norm2};  // blocks: norm <= the whole
      TrackedDouble QTj{QT.v.middleCols(off, nj), QT.e, QT.norm2};
      Tracked ST = Product(QTj, AT);
      if (j > 0) {
        TrackedDouble BT{ABT.v.bottomRows(ABT.v.rows() - nj), ABT.e, ABT.norm2};
        TrackedDouble QTp{QT.v.middleCols(L.offsets[j - 1], L.units[j - 1]), QT.e, QT.norm2};
        ST = Combine(ST, Product(QTp, BT), -1);
        // ||C - C_exact|| <= ||C - 2 BT^T AT||_exact (near-exact product) + 2 (propagated Cayley errors).
        const AccurateMatrix BA =
            AccurateProduct(L.ABT[j].bottomRows(L.units[j - 1]).transpose(), L.ABT[j - 1].topRows(L.units[j - 1]));
        const Eigen::MatrixXd hi2 = 2 * BA.hi, lo2 = 2 * BA.lo;  // exact doubling
        const Eigen::MatrixXd d1 = L.C[j] - hi2;
        const double diff = RoundUp((d1 - lo2).norm() + 2 * kUnitRoundoff * (NormF(d1) + NormF(lo2)), 8);
        const double diff_round = kUnitRoundoff * (NormF(L.C[j]) + NormF(hi2));
        const double prop = 2 * static_cast<double>(BT.norm2 * AT_prev.e + BT.e * AT_prev.norm2 + BT.e * AT_prev.e);
        w.C[j] = RoundUp(diff + diff_round + 2 * BA.err + prop, 8);
        // ||C_exact||_2 <= 2 ||BT|| ||AT|| <= 2 (blocks of orthonormal-column matrices).
        w.C_norm_upper[j] = 2.0;
      }
      S.v.middleCols(off, nj) = ST.v;
      s_err2 += ST.e * ST.e;
      AT_prev = AT;
    }
    S.e = std::sqrt(s_err2) * (1 + 1e-15L);
    Tracked St{S.v.transpose(), S.e};
    const Tracked U = Scale(s2, St);
    const Tracked V = Scale(sh, S);
    w.U = Distance(L.U, U);
    w.V = Distance(L.V, V);
    w.U_frobenius = NormF(L.U);
    w.V_frobenius = NormF(L.V);
    w.b_frobenius = FrobeniusNormUpper(L.b);
    w.by_frobenius = FrobeniusNormUpper(L.by);
    for (const Eigen::MatrixXd& C : L.C) w.C_frobenius.push_back(NormF(C));
    w.U_norm_upper = w.U_frobenius + w.U;
    w.V_norm_upper = w.V_frobenius + w.V;
    out.mon[k] = std::move(w);
  });
  for (const auto& w : out.mon) {
    out.max_error = std::max({out.max_error, w.U, w.V, w.mu});
    for (double c : w.C) out.max_error = std::max(out.max_error, c);
  }
  return out;
}

}  // namespace diffeocert::verify
