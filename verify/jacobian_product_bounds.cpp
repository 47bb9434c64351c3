#include <diffeocert/verify/jacobian_product_bounds_internal.h>

#include <Eigen/Dense>
#include <algorithm>

#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/region_enumeration.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify::regions {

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

}  // namespace diffeocert::verify::regions

namespace diffeocert::verify {

std::pair<double, double> SingularValues2(const Eigen::Matrix2d& G) {
  return regions::Sv2<double>(G(0, 0), G(0, 1), G(1, 0), G(1, 1));
}

}  // namespace diffeocert::verify
