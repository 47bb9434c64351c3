#include "verify/relu_sweep.h"

#include <algorithm>
#include <cmath>

#include "src/accurate_product.h"
#include "src/error.h"
#include "verify/rounding.h"

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

// The sweep's state between layers: K sub-intervals, each an affine form in
// the layer's input space with an error bound.
// jacobian_products: what one layer did to one piece.
struct LayerRecord {
  Eigen::Matrix2d J = Eigen::Matrix2d::Identity();  // computed Jacobian of the piece's pattern
  double J_error = 0;     // ||J_exact - J||_F bound
  bool stable = true;     // the pattern holds on the whole error tube
  double lipschitz = 1;   // fallback when not stable (nu_k)
  double delta = 0;       // the layer's own error (the exact layer on the computed input)
};

struct State {
  Eigen::MatrixXd c, l;      // n x K
  Eigen::VectorXd t_mid, h;  // K
  Eigen::VectorXd error;     // K: |exact - form| <= error
  // jacobian_products only: the error entering layer 0, and one record per layer.
  std::vector<double> input_delta;
  std::vector<std::vector<LayerRecord>> history;
  bool track() const { return !history.empty(); }
  int K() const { return static_cast<int>(t_mid.size()); }
  // An error injected at the current layer's input (a re-centring rounding).
  void Inject(int k, double e) {
    if (!track()) return;
    if (history[k].empty()) input_delta[k] += e;
    else history[k].back().delta += e;
  }
};

// The tighter bound of jacobian_products from a piece's records (see SweepOptions).
double BackwardErrorBound(double input_delta, const std::vector<LayerRecord>& records) {
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();  // product of the later layers' Jacobians
  double dev = 0;    // ||P_exact - P||_F
  double scale = 1;  // factors of unstable layers
  double total = 0;
  auto factor = [&] { return scale * (RoundUp(P.norm(), 6) + dev); };
  for (auto it = records.rbegin(); it != records.rend(); ++it) {
    total += it->delta * factor();
    if (it->stable) {
      const double nP = RoundUp(P.norm(), 6), nJ = RoundUp(it->J.norm(), 6);
      dev = dev * (nJ + it->J_error) + nP * it->J_error + 4 * kUnitRoundoff * nP * nJ;
      P = P * it->J;
    } else {
      scale = factor() * it->lipschitz;
      P.setIdentity();
      dev = 0;
    }
  }
  total += input_delta * factor();
  return RoundUp(total, static_cast<int>(2 * records.size() + 8));
}

// Error of fl(A v + b) against A_exact v + b for v = c + s l, |s| <= h, where
// ||A_exact - A||_2 <= w_A. Returns a bound on the 2-norm over all s.
inline double ProductError(double normA_F, double w_A, int inner, double nc, double nl, double h,
                           double nb) {
  return Gamma(inner + 2) * (normA_F * nc + nb) + w_A * nc + h * (Gamma(inner + 1) * normA_F * nl + w_A * nl);
}

void ApplyUniSound(const UniLayer& L, double w_R, State* s) {
  const int n = static_cast<int>(L.R.rows());
  const double nR = L.R.norm() * (1 + 1e-15), nb = L.b.norm() * (1 + 1e-15);
  const Eigen::VectorXd nc = s->c.colwise().norm(), nl = s->l.colwise().norm();
  Eigen::MatrixXd c = L.R * s->c;
  c.colwise() += L.b;
  s->l = L.R * s->l;
  s->c.swap(c);
  for (int k = 0; k < s->K(); ++k) {  // ||R_exact||_2 = 1: input error passes unchanged
    const double delta = RoundUp(ProductError(nR, w_R, n, nc(k), nl(k), s->h(k), nb), 4);
    s->error(k) = RoundUp(s->error(k) + delta, 4);
    if (s->track()) {
      LayerRecord r;
      r.J = L.R;  // affine everywhere: always stable
      r.J_error = w_R * std::sqrt(2.0);
      r.delta = delta;
      s->history[k].push_back(r);
    }
  }
}

// Splits sub-interval columns of every matrix in `cols` (affine forms
// c + s l stored as pairs) according to `pieces`: for each new interval, its
// parent column and its offset o (new centre = parent centre + o).
struct NewInterval {
  int parent;
  double offset;
  double h;
};

void GatherShift(const std::vector<NewInterval>& pieces, Eigen::MatrixXd* c, Eigen::MatrixXd* l) {
  Eigen::MatrixXd nc(c->rows(), static_cast<Eigen::Index>(pieces.size()));
  Eigen::MatrixXd nl(l->rows(), static_cast<Eigen::Index>(pieces.size()));
  for (size_t i = 0; i < pieces.size(); ++i) {
    nc.col(i) = c->col(pieces[i].parent) + pieces[i].offset * l->col(pieces[i].parent);
    nl.col(i) = l->col(pieces[i].parent);
  }
  c->swap(nc);
  l->swap(nl);
}

// Y += A X with a bound, per column, on the rounding of the product A X
// (not of the addition): plain GEMM with gamma_k ||A||_F ||x|| or, when
// `accurate`, error-free split GEMMs with u ||(A X)_col|| + err.
template <typename Block>
Eigen::VectorXd AddProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& X, bool accurate, Block Y) {
  Eigen::VectorXd bound(X.cols());
  if (!accurate) {
    Y.noalias() += A * X;
    const double g = Gamma(static_cast<double>(A.cols()) + 1) * A.norm() * (1 + 1e-15);
    const Eigen::VectorXd nx = X.colwise().norm();
    for (Eigen::Index k = 0; k < X.cols(); ++k) bound(k) = g * nx(k);
    return bound;
  }
  const AccurateMatrix P = AccurateProduct(A, X);
  const Eigen::MatrixXd R = P.Rounded();  // one rounding per entry
  Y += R;
  const Eigen::VectorXd nr = R.colwise().norm();
  for (Eigen::Index k = 0; k < X.cols(); ++k) bound(k) = RoundUp(2 * u * nr(k) + P.err, 4);
  return bound;
}

void GatherCopy(const std::vector<NewInterval>& pieces, Eigen::MatrixXd* m) {
  Eigen::MatrixXd out(m->rows(), static_cast<Eigen::Index>(pieces.size()));
  for (size_t i = 0; i < pieces.size(); ++i) out.col(i) = m->col(pieces[i].parent);
  m->swap(out);
}

template <typename T>
void GatherVector(const std::vector<NewInterval>& pieces, std::vector<T>* v) {
  std::vector<T> out(pieces.size());
  for (size_t i = 0; i < pieces.size(); ++i) out[i] = (*v)[pieces[i].parent];
  v->swap(out);
}

void GatherVector(const std::vector<NewInterval>& pieces, Eigen::VectorXd* v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(pieces.size()));
  for (size_t i = 0; i < pieces.size(); ++i) out(i) = (*v)(pieces[i].parent);
  v->swap(out);
}

void ApplyMonSound(const MonLayer& L, const MonWeightError& w, const SweepOptions& options, State* s,
                   SweepStats* stats) {
  const int n = static_cast<int>(L.U.cols());
  const int m = L.hidden();
  // Pre-activations start with U x + b for all sublayers at once.
  Eigen::MatrixXd Pc = L.U * s->c, Pl = L.U * s->l;
  Pc.colwise() += L.b;
  const double nU = L.U.norm() * (1 + 1e-15), nbias = L.b.norm() * (1 + 1e-15);
  int K = s->K();
  // jacobian_products: the pattern's Jacobian from the unit tangents e1, e2
  // (P1 = U e1, P2 = U e2 onwards) and a bound of their rounding (Frobenius
  // over both tangents); `stable`: no unit can change sign on the tube of
  // radius s->error around the piece.
  const bool track = s->track();
  Eigen::MatrixXd P1, P2;
  Eigen::VectorXd et_pre, et_z_sq;
  std::vector<char> stable;
  if (track) {
    P1 = L.U.col(0).replicate(1, K);  // U e_c is a column of U: no rounding
    P2 = L.U.col(1).replicate(1, K);
    et_pre = Eigen::VectorXd::Constant(K, w.U * std::sqrt(2.0));
    et_z_sq = Eigen::VectorXd::Zero(K);
    stable.assign(K, 1);
  }
  Eigen::VectorXd et_z_prev = Eigen::VectorXd::Zero(K);
  // Per sub-interval error bounds of hidden quantities (2-norms):
  Eigen::VectorXd e_u(K);       // the U x + b part (whole vector)
  Eigen::VectorXd e_z_prev = Eigen::VectorXd::Zero(K);  // z_{j-1}
  Eigen::VectorXd e_z_sq = Eigen::VectorXd::Zero(K);    // sum_j e_{z_j}^2
  Eigen::VectorXd e_shift = Eigen::VectorXd::Zero(K);   // rounding of centre shifts, added to all hidden
  {
    const Eigen::VectorXd nc = s->c.colwise().norm(), nl = s->l.colwise().norm();
    for (int k = 0; k < K; ++k) e_u(k) = ProductError(nU, w.U, n, nc(k), nl(k), s->h(k), nbias);
  }
  for (size_t j = 0; j < L.units.size(); ++j) {
    const int off = L.offsets[j], nj = L.units[j];
    Eigen::VectorXd e_pre = e_u + e_shift;
    if (j > 0) {
      const int offp = L.offsets[j - 1], np = L.units[j - 1];
      const Eigen::VectorXd nzc = Pc.middleRows(offp, np).colwise().norm();
      const Eigen::VectorXd nzl = Pl.middleRows(offp, np).colwise().norm();
      const bool accurate = options.accurate_products;
      const Eigen::VectorXd rc = AddProduct(L.C[j], Pc.middleRows(offp, np), accurate, Pc.middleRows(off, nj));
      const Eigen::VectorXd rl = AddProduct(L.C[j], Pl.middleRows(offp, np), accurate, Pl.middleRows(off, nj));
      const double nC = L.C[j].norm() * (1 + 1e-15);
      const Eigen::VectorXd npc = Pc.middleRows(off, nj).colwise().norm();
      const Eigen::VectorXd npl = Pl.middleRows(off, nj).colwise().norm();
      for (int k = 0; k < K; ++k)
        e_pre(k) += w.C_norm_upper[j] * e_z_prev(k) + rc(k) + w.C[j] * nzc(k) +
                    s->h(k) * (rl(k) + w.C[j] * nzl(k)) + u * (npc(k) + s->h(k) * npl(k));
      if (track) {
        const Eigen::VectorXd nt = (P1.middleRows(offp, np).colwise().squaredNorm() +
                                    P2.middleRows(offp, np).colwise().squaredNorm()).cwiseSqrt();
        P1.middleRows(off, nj).noalias() += L.C[j] * P1.middleRows(offp, np);
        P2.middleRows(off, nj).noalias() += L.C[j] * P2.middleRows(offp, np);
        const Eigen::VectorXd ntn = (P1.middleRows(off, nj).colwise().squaredNorm() +
                                     P2.middleRows(off, nj).colwise().squaredNorm()).cwiseSqrt();
        for (int k = 0; k < K; ++k)
          et_pre(k) = w.U * std::sqrt(2.0) + w.C_norm_upper[j] * et_z_prev(k) +
                      (Gamma(np + 2) * nC + w.C[j]) * nt(k) + u * ntn(k);
      }
    }
    // Sign changes inside a sub-interval: split at the root, or bound.
    std::vector<NewInterval> pieces;
    pieces.reserve(K);
    bool any_split = false;
    std::vector<double> roots;
    for (int k = 0; k < K; ++k) {
      const double h = s->h(k);
      auto pc = Pc.col(k).segment(off, nj), pl = Pl.col(k).segment(off, nj);
      const double scale = pc.cwiseAbs().maxCoeff() + h * pl.cwiseAbs().maxCoeff();
      const double tau = options.relax_tolerance * scale;
      roots.clear();
      for (int i = 0; i < nj; ++i) {
        const double r = h * std::abs(pl(i));
        const double lo = pc(i) - r, hi = pc(i) + r;
        if (lo < 0 && hi > 0 && std::min(hi, -lo) > tau) roots.push_back(-pc(i) / pl(i));
      }
      if (roots.empty()) {
        pieces.push_back({k, 0.0, h});
        continue;
      }
      any_split = true;
      std::sort(roots.begin(), roots.end());
      double left = -h;
      auto emit = [&](double right) {
        if (!(right > left)) return;
        const double o = 0.5 * (left + right);
        // Inflate so that pieces cover the parent despite rounding of o and t_mid.
        const double hh = 0.5 * (right - left) * (1 + 8 * u) + 4 * u * (std::abs(s->t_mid(k)) + h);
        pieces.push_back({k, o, hh});
        left = right;
      };
      for (double r : roots)
        if (r > left + 4 * u * h && r < h - 4 * u * h) emit(r);
      emit(h);
    }
    if (any_split) {
      const int K_new = static_cast<int>(pieces.size());
      if (stats) stats->splits += K_new - K;
      // Shift every stored form to the new centres; the rounding of c + o l is
      // one fused operation per entry: <= u (|c| + |o| |l|).
      Eigen::VectorXd nxc = s->c.colwise().norm(), nxl = s->l.colwise().norm();
      Eigen::VectorXd npc = Pc.colwise().norm(), npl = Pl.colwise().norm();
      GatherShift(pieces, &s->c, &s->l);
      GatherShift(pieces, &Pc, &Pl);
      if (track) {
        GatherCopy(pieces, &P1);
        GatherCopy(pieces, &P2);
        GatherVector(pieces, &et_pre);
        GatherVector(pieces, &et_z_prev);
        GatherVector(pieces, &et_z_sq);
        GatherVector(pieces, &stable);
        GatherVector(pieces, &s->history);
        GatherVector(pieces, &s->input_delta);
      }
      State next;
      next.t_mid.resize(K_new);
      next.h.resize(K_new);
      next.error.resize(K_new);
      Eigen::VectorXd n_e_u(K_new), n_e_z_prev(K_new), n_e_z_sq(K_new), n_e_shift(K_new);
      for (int i = 0; i < K_new; ++i) {
        const int p = pieces[i].parent;
        const double o = std::abs(pieces[i].offset);
        next.t_mid(i) = s->t_mid(p) + pieces[i].offset;
        next.h(i) = pieces[i].h;
        // t_mid is rounded too: the form's centre moves by <= u |t_mid| along l.
        const double t_round = u * std::abs(next.t_mid(i));
        const double x_shift = u * (nxc(p) + o * nxl(p)) + (o > 0 ? 2 * t_round * nxl(p) : 0.0);
        next.error(i) = s->error(p) + x_shift;
        const double hidden_shift = u * (npc(p) + o * npl(p)) + (o > 0 ? 2 * t_round * npl(p) : 0.0);
        n_e_u(i) = e_u(p);
        n_e_z_prev(i) = e_z_prev(p);
        n_e_z_sq(i) = e_z_sq(p);
        n_e_shift(i) = e_shift(p) + hidden_shift;
      }
      Eigen::VectorXd n_e_pre(K_new);
      for (int i = 0; i < K_new; ++i) n_e_pre(i) = e_pre(pieces[i].parent) + (n_e_shift(i) - e_shift(pieces[i].parent));
      if (track)  // the re-centring of the layer input is an error entering this layer
        for (int i = 0; i < K_new; ++i) s->Inject(i, next.error(i) - s->error(pieces[i].parent));
      s->t_mid.swap(next.t_mid);
      s->h.swap(next.h);
      s->error.swap(next.error);
      e_u.swap(n_e_u);
      e_z_prev.swap(n_e_z_prev);
      e_z_sq.swap(n_e_z_sq);
      e_shift.swap(n_e_shift);
      e_pre.swap(n_e_pre);
      K = K_new;
    }
    // relu: active units keep their form, inactive ones are 0, the rest get
    // the cheaper of the two with its deviation bounded.
    for (int k = 0; k < K; ++k) {
      const double h = s->h(k);
      auto pc = Pc.col(k).segment(off, nj);
      auto pl = Pl.col(k).segment(off, nj);
      double dev2 = 0;
      // Stable: the range clears zero by the computation error plus the
      // pre-activation's gradient times the tube radius.
      const double tube = track ? s->error(k) : 0.0;
      const double grad_err = track ? et_pre(k) : 0.0;
      for (int i = 0; i < nj; ++i) {
        const double r = h * std::abs(pl(i));
        const double lo = pc(i) - r, hi = pc(i) + r;
        if (track && stable[k]) {
          const double g = std::hypot(P1(off + i, k), P2(off + i, k)) + grad_err;
          const double margin = RoundUp(e_pre(k) + g * tube, 4);
          if (!(lo > margin || hi < -margin)) stable[k] = 0;
        }
        if (lo >= 0) continue;
        if (hi <= 0) {
          pc(i) = 0;
          pl(i) = 0;
          if (track) P1(off + i, k) = P2(off + i, k) = 0;
          continue;
        }
        if (stats) ++stats->relaxed_units;
        if (hi <= -lo) {  // mostly negative: use 0, deviation <= hi
          dev2 += hi * hi;
          pc(i) = 0;
          pl(i) = 0;
        } else {  // mostly positive: keep, deviation <= -lo
          dev2 += lo * lo;
        }
      }
      // relu is 1-Lipschitz per component: the pre-activation error carries over.
      const double e_z = RoundUp(e_pre(k) + std::sqrt(dev2), 4);
      e_z_prev(k) = e_z;
      e_z_sq(k) += e_z * e_z;
    }
    if (track)  // masks of stable units are exact: z_j's tangent error is the pre-activation's
      for (int k = 0; k < K; ++k) {
        et_z_prev(k) = RoundUp(et_pre(k), 4);
        et_z_sq(k) += et_z_prev(k) * et_z_prev(k);
      }
  }
  // y = mu x + V z + by.
  const Eigen::VectorXd nxc = s->c.colwise().norm(), nxl = s->l.colwise().norm();
  const Eigen::VectorXd nzc = Pc.colwise().norm(), nzl = Pl.colwise().norm();
  Eigen::MatrixXd yc = L.mu * s->c, yl = L.mu * s->l;
  const Eigen::VectorXd rvc = AddProduct(L.V, Pc, options.accurate_products, yc.leftCols(yc.cols()));
  const Eigen::VectorXd rvl = AddProduct(L.V, Pl, options.accurate_products, yl.leftCols(yl.cols()));
  yc.colwise() += L.by;
  const double nV = L.V.norm() * (1 + 1e-15), nby = L.by.norm() * (1 + 1e-15);
  const Eigen::VectorXd nyc = yc.colwise().norm(), nyl = yl.colwise().norm();
  for (int k = 0; k < K; ++k) {
    const double h = s->h(k);
    // Hidden errors (all sublayers) propagate through V_exact; mu and V rounding;
    // the sums' roundings; then the input error through the layer's Lipschitz bound.
    const double e_hidden = w.V_norm_upper * std::sqrt(e_z_sq(k) + (e_shift(k) * e_shift(k)));
    const double local = RoundUp(e_hidden + rvc(k) + w.V * nzc(k) + h * (rvl(k) + w.V * nzl(k)) + u * nby +
                                     (w.mu + 2 * u * L.mu) * (nxc(k) + h * nxl(k)) + 2 * u * (nyc(k) + h * nyl(k)),
                                 6);
    s->error(k) = RoundUp(w.nu_upper * s->error(k) + local, 6);
    if (track) {
      LayerRecord r;
      r.delta = local;
      r.lipschitz = w.nu_upper;
      r.stable = stable[k];
      // J = mu I + V [Z1 Z2]: the exact one differs by the tangents' and weights' errors.
      r.J.col(0) = L.mu * Eigen::Vector2d::UnitX() + L.V * P1.col(k);
      r.J.col(1) = L.mu * Eigen::Vector2d::UnitY() + L.V * P2.col(k);
      const double nz = std::hypot(P1.col(k).norm(), P2.col(k).norm());
      r.J_error = RoundUp(w.V_norm_upper * std::sqrt(et_z_sq(k)) + (Gamma(m + 2) * nV + w.V) * nz +
                              (w.mu + 2 * u * L.mu) * std::sqrt(2.0) + 2 * u * r.J.norm(),
                          6);
      s->history[k].push_back(r);
      if (stats) ++(r.stable ? stats->stable_layers : stats->unstable_layers);
    }
  }
  s->c.swap(yc);
  s->l.swap(yl);
}

}  // namespace

std::vector<SegmentPiece> SweepSegment(const BiLipNet& net, const WeightErrorBounds& weights,
                                       const Eigen::Vector2d& a, const Eigen::Vector2d& b, double t_lo,
                                       double t_hi, double input_error, const SweepOptions& options,
                                       SweepStats* stats) {
  DC_THROW_UNLESS(net.dim() == 2);
  DC_THROW_UNLESS(t_lo <= t_hi);
  DC_THROW_UNLESS(weights.mon.size() == net.mon_layers().size());
  State s;
  s.t_mid.resize(1);
  s.h.resize(1);
  s.error.resize(1);
  s.t_mid(0) = 0.5 * (t_lo + t_hi);
  s.h(0) = RoundUp(0.5 * (t_hi - t_lo), 3) + 2 * u * std::abs(s.t_mid(0));
  const Eigen::Vector2d d = b - a;
  s.c = a + s.t_mid(0) * d;
  s.l = d;
  // Rounding of d = b - a (relative u) and of the centre a + t_mid d.
  s.error(0) = RoundUp(input_error + u * d.norm() * (s.h(0) + 2 * std::abs(s.t_mid(0))) +
                           2 * u * (a.norm() + std::abs(s.t_mid(0)) * d.norm()),
                       4);
  if (options.jacobian_products) {
    s.input_delta.assign(1, s.error(0));
    s.history.assign(1, {});
  }
  for (int k = 0; k < net.depth(); ++k) {
    ApplyUniSound(net.uni_layers()[k], weights.uni[k].R, &s);
    ApplyMonSound(net.mon_layers()[k], weights.mon[k], options, &s, stats);
  }
  ApplyUniSound(net.uni_layers()[net.depth()], weights.uni[net.depth()].R, &s);
  std::vector<SegmentPiece> out(s.K());
  for (int k = 0; k < s.K(); ++k) {
    // Both bounds are valid; keep the smaller.
    const double e = s.track() ? std::min(s.error(k), BackwardErrorBound(s.input_delta[k], s.history[k])) : s.error(k);
    out[k] = {s.t_mid(k), s.h(k), s.c.col(k), s.l.col(k), e};
  }
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.t_mid < y.t_mid; });
  return out;
}

SoundValue SoundEvaluate(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& x,
                         double input_error) {
  const auto pieces = SweepSegment(net, weights, x, x, 0.0, 0.0, input_error);
  SoundValue v{pieces[0].c, 0};
  for (const auto& p : pieces) {  // a point can sit on a kink: every piece covers it
    v.error = std::max(v.error, p.error + (p.c - v.value).norm() + p.h * p.l.norm());
  }
  v.error = RoundUp(v.error, 4);
  return v;
}

DistanceBounds AffineSegmentDistance(const Eigen::Vector2d& c, const Eigen::Vector2d& l, double h,
                                     const Eigen::Vector2d& z0) {
  DistanceBounds out;
  const Eigen::Vector2d p = c - z0;  // each entry: one rounding
  const double ll = l.squaredNorm();
  double s = 0;
  if (ll > 0 && h > 0) s = std::clamp(-p.dot(l) / ll, -h, h);
  out.argmin = s;
  const Eigen::Vector2d q = p + s * l;
  const double scale = c.norm() + std::abs(s) * l.norm() + z0.norm();
  // Upper: the exact |c + s l - z0| at this s.
  out.upper = RoundUp(q.norm() + Gamma(4) * scale, 6);
  // Lower: the exact minimum over |s| <= h is >= the distance to the line, and
  // equals an endpoint distance when the derivative at that endpoint points inward.
  const double ln = std::sqrt(ll);
  double lower_line = 0;
  if (ln > 0) {
    const double cross = l.x() * p.y() - l.y() * p.x();
    const double cross_err = Gamma(4) * (std::abs(l.x()) * (std::abs(c.y()) + std::abs(z0.y())) +
                                         std::abs(l.y()) * (std::abs(c.x()) + std::abs(z0.x())));
    lower_line = std::max(0.0, std::abs(cross) - cross_err) / (ln * (1 + Gamma(4)));
  } else {
    lower_line = RoundDown(std::max(0.0, p.norm() - Gamma(2) * (c.norm() + z0.norm())), 4);
  }
  double lower = lower_line;
  if (h == 0) {  // a single point: its distance, not the line's
    lower = std::max(lower, std::max(0.0, p.norm() * (1 - Gamma(2)) - Gamma(2) * (c.norm() + z0.norm())));
  }
  if (ln > 0 && h > 0) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector2d e = p + (sign * h) * l;
      const double e_err = Gamma(3) * scale + Gamma(3) * h * l.norm();
      const double slope = sign * e.dot(l);  // > 0: moving inward from this end increases |.|
      const double slope_err = Gamma(3) * (e.norm() + e_err) * ln + e_err * ln;
      if (slope < -slope_err) {  // derivative points outward: the minimum is at this end
        lower = std::max(lower, std::max(0.0, e.norm() * (1 - Gamma(3)) - e_err));
      }
    }
  }
  out.lower = RoundDown(lower, 4);
  return out;
}

}  // namespace diffeocert::verify
