#include "verify/weight_error.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "src/cayley.h"
#include "src/error.h"
#include "verify/rounding.h"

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
  Ld e = 0;       // ||exact - v||_2 <= e
  Ld norm2 = -1;  // an upper bound of ||v||_2 (< 0: use the Frobenius norm)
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

Ld Norm2(const Tracked& t) { return t.norm2 >= 0 ? t.norm2 : NormUp(t.v); }

// Propagated errors use spectral bounds (near-orthogonal factors have norm
// ~1, not sqrt(n)); the product's own rounding uses Frobenius norms.
Tracked Product(const Tracked& a, const Tracked& b) {
  Tracked out;
  out.v = a.v * b.v;
  const Ld na = NormUp(a.v), nb = NormUp(b.v);
  const Ld sa = Norm2(a), sb = Norm2(b);
  const Ld round = GammaLd(static_cast<Ld>(a.v.cols())) * na * nb;
  out.e = sa * b.e + a.e * sb + a.e * b.e + round;
  out.norm2 = sa * sb + round;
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


// The double-precision Cayley output Q (as the engine computed it) with a
// bound on ||Q - cayley_exact((s/||F||) F)||_2, from residuals: with
// Z = G - G^T + H^T H of the exact scaled matrix, (I+Z) Q_top = I - Z and
// Q_bot (I+Z) = -2H, and ||(I+Z)^{-1}||_2 <= 1 (sym(I+Z) = I + H^T H >= I), so
// ||Q_top - Q_top_exact|| <= ||(I+Z) Q_top - (I-Z)|| and likewise for Q_bot.
Tracked CheckedScaledCayley(const Eigen::MatrixXd& F_in, double s_in, const Eigen::MatrixXd& Q_double) {
  const bool transposed = F_in.cols() > F_in.rows();
  const MatLd F = transposed ? MatLd(F_in.transpose().cast<Ld>()) : MatLd(F_in.cast<Ld>());
  const MatLd Q = transposed ? MatLd(Q_double.transpose().cast<Ld>()) : MatLd(Q_double.cast<Ld>());
  const Eigen::Index m = F.rows(), n = F.cols();
  // kappa = s / ||F||: pairwise sum (exact inputs), sqrt and division.
  const Ld ss = PairwiseSquares(F.data(), F.size());
  const Ld rel = GammaLd(std::ceil(std::log2(static_cast<Ld>(F.size()) + 1)) + 4);
  TrackedScalar kappa{static_cast<Ld>(s_in) / std::sqrt(ss), 0};
  kappa.e = std::fabs(kappa.v) * rel;
  const Tracked W = Scale(kappa, Tracked{F, 0});
  const Tracked G{W.v.topRows(n), W.e}, H{W.v.bottomRows(m - n), W.e};
  const Tracked Gt{G.v.transpose(), G.e}, Ht{H.v.transpose(), H.e};
  Tracked Z = Combine(G, Gt, -1);
  if (m > n) Z = Combine(Z, Product(Ht, H), +1);
  const MatLd I = MatLd::Identity(n, n);
  const MatLd Qt = Q.topRows(n);
  const MatLd QtI = Qt + I;
  const MatLd Rt = Qt - I + Z.v * QtI;
  const Ld nZ = NormUp(Z.v), nQtI = NormUp(QtI);
  const Ld g = GammaLd(static_cast<Ld>(n + 3));
  Ld e2 = 0;
  // ||Q_top + I||_2 <= 2 + ||Q_top - Q_top_exact||; use the cruder Frobenius
  // bound where that is smaller, i.e. never for large n.
  const Ld et = NormUp(Rt) + g * (NormUp(Qt) + std::sqrt(static_cast<Ld>(n)) + nZ * nQtI) + Z.e * std::min<Ld>(nQtI, 3);
  e2 += et * et;
  if (m > n) {
    const MatLd Qb = Q.bottomRows(m - n);
    const MatLd Rb = Qb + Qb * Z.v + 2 * H.v;
    const Ld nQb = NormUp(Qb);
    const Ld eb = NormUp(Rb) + g * (nQb * (std::sqrt(static_cast<Ld>(n)) + nZ) + 2 * NormUp(H.v)) +
                  Z.e * std::min<Ld>(nQb, 2) + 2 * H.e;
    e2 += eb * eb;
  }
  Tracked out{transposed ? MatLd(Q.transpose()) : Q, std::sqrt(e2) * (1 + 1e-15L)};
  out.norm2 = 1 + out.e;  // the exact Cayley output has orthonormal columns
  return out;
}

// Bound on ||W_exact - W_double||_2 <= ||W_double - W_ld||_F + e.
double Distance(const Eigen::MatrixXd& w_double, const Tracked& w_ld) {
  const MatLd d = w_double.cast<Ld>() - w_ld.v;
  return static_cast<double>((NormUp(d) + w_ld.e) * (1 + 1e-12L)) + 1e-300;
}

double NormUpD(const Eigen::MatrixXd& m) { return RoundUp(m.norm(), static_cast<int>(m.size()) + 2); }

}  // namespace

WeightErrorBounds BoundWeightErrors(const BiLipNet& net) {
  WeightErrorBounds out;
  const BiLipNetParams& p = net.params();
  for (int k = 0; k <= net.depth(); ++k) {
    const Tracked R = CheckedScaledCayley(p.uni[k].W, p.uni[k].a, net.uni_layers()[k].R);
    out.uni.push_back({Distance(net.uni_layers()[k].R, R)});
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
    if (!(gam.v > gam.e)) ThrowInternal("layer nu - mu too small for a sound bound");
    // sqrt is 1/(2 sqrt(x))-Lipschitz away from 0: |sqrt(a) - sqrt(b)| <= |a-b| / sqrt(min).
    const Ld gmin = gam.v - gam.e;
    TrackedScalar s2{std::sqrt(2 * gam.v), 2 * gam.e / std::sqrt(2 * gmin) + rel * std::sqrt(2 * gam.v)};
    TrackedScalar sh{std::sqrt(gam.v / 2), (gam.e / 2) / std::sqrt(gmin / 2) + rel * std::sqrt(gam.v / 2)};
    w.mu = static_cast<double>(std::fabs(static_cast<Ld>(L.mu) - mu.v) + mu.e) * (1 + 1e-12) + 1e-300;
    w.nu_upper = static_cast<double>((nu.v + nu.e) * (1 + 1e-15L));

    const Tracked QT = CheckedScaledCayley(mp.Fq, mp.fq, ScaledCayley<double>(mp.Fq, mp.fq));
    const int n = static_cast<int>(mp.by.size());
    Tracked S{MatLd(n, L.hidden()), 0};
    Ld s_err2 = 0;
    Tracked AT_prev;
    w.C.assign(L.units.size(), 0.0);
    w.C_norm_upper.assign(L.units.size(), 0.0);
    for (size_t j = 0; j < L.units.size(); ++j) {
      const int nj = L.units[j], off = L.offsets[j];
      const Tracked ABT = CheckedScaledCayley(mp.Fab[j], mp.fab[j], ScaledCayley<double>(mp.Fab[j], mp.fab[j]));
      Tracked AT{ABT.v.topRows(nj), ABT.e, ABT.norm2};  // blocks: norm <= the whole
      Tracked QTj{QT.v.middleCols(off, nj), QT.e, QT.norm2};
      Tracked ST = Product(QTj, AT);
      if (j > 0) {
        Tracked BT{ABT.v.bottomRows(ABT.v.rows() - nj), ABT.e, ABT.norm2};
        Tracked QTp{QT.v.middleCols(L.offsets[j - 1], L.units[j - 1]), QT.e, QT.norm2};
        ST = Combine(ST, Product(QTp, BT), -1);
        Tracked BTt{BT.v.transpose(), BT.e, BT.norm2};
        const Tracked C = Scale(TrackedScalar{2, 0}, Product(BTt, AT_prev));
        w.C[j] = Distance(L.C[j], C);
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
    w.U_norm_upper = NormUpD(L.U) + w.U;
    w.V_norm_upper = NormUpD(L.V) + w.V;
    out.mon[k] = std::move(w);
  });
  for (const auto& w : out.mon) {
    out.max_error = std::max({out.max_error, w.U, w.V, w.mu});
    for (double c : w.C) out.max_error = std::max(out.max_error, c);
  }
  return out;
}

}  // namespace diffeocert::verify
