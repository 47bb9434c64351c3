#include <diffeocert/verify/relu_sweep.h>

#include <algorithm>
#include <cmath>

#include <diffeocert/src/accurate_product.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/norm_bound.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

// The sweep's state between layers: K sub-intervals, each an affine form in
// the layer's input space with an error bound.
// jacobian_products: what one layer did to one piece.
struct LayerRecord {
  Eigen::Matrix2d J = Eigen::Matrix2d::Identity();  // computed Jacobian of the piece's pattern
  double J_error = 0;                               // ||J_exact - J||_F bound
  bool stable = true;                               // the pattern holds on the whole error tube
  double lipschitz = 1;                             // fallback when not stable (nu_k)
  double delta = 0;                                 // the layer's own error (the exact layer on the computed input)
};

// Everything one piece (sub-interval) carries. A split copies it as a unit
// (PieceBatch::Split), so no per-piece quantity can be left behind.
struct PieceState {
  double t_mid = 0, h = 0;  // the piece is [t_mid - h, t_mid + h]
  double error = 0;         // |exact - form| <= error at the current layer's input
  // jacobian_products only: the error entering layer 0, and one record per layer.
  double input_delta = 0;
  std::vector<LayerRecord> history;
  // Inside a monotone layer (2-norm bounds over all hidden units, see ApplyMonSound):
  double e_u = 0;                                 // the U x + b part
  double e_z_prev = 0;                            // z_{j-1}
  double e_z_sq = 0;                              // sum_j e_{z_j}^2
  double e_shift = 0;                             // rounding of centre shifts, added to all hidden quantities
  double e_pre = 0;                               // the current sublayer's pre-activation
  double et_pre = 0, et_z_prev = 0, et_z_sq = 0;  // the same for the tangents (jacobian_products)
  bool stable = true;                             // no unit can change sign on the error tube
};

// Splits sub-interval columns: for each new interval, its parent column and
// its offset o (new centre = parent centre + o).
struct NewInterval {
  int parent;
  double offset;
  double h;
};

// The sweep's state: K pieces, each an affine form c + (t - t_mid) l in the
// current layer's input space, and (inside a monotone layer) the hidden forms
// Pc + s Pl and the tangent columns P1, P2. Matrices hold one column per piece;
// the hidden forms side by side, P = [Pc | Pl], so that each sublayer's
// coupling product is one GEMM (the weight matrix packed once, not twice).
struct PieceBatch {
  std::vector<PieceState> pieces;
  Eigen::MatrixXd c, l;    // n x K
  Eigen::MatrixXd P;       // m x 2K inside a monotone layer: [Pc | Pl]
  Eigen::MatrixXd P1, P2;  // m x K inside a monotone layer (jacobian_products)
  bool track = false;      // jacobian_products
  int K() const { return static_cast<int>(pieces.size()); }
  auto Pc() { return P.leftCols(P.cols() / 2); }
  auto Pl() { return P.rightCols(P.cols() / 2); }

  // An error injected at the current layer's input (a re-centring rounding).
  static void Inject(PieceState* p, double e) {
    if (p->history.empty())
      p->input_delta += e;
    else
      p->history.back().delta += e;
  }

  // Replaces the pieces by `children` (inside a monotone layer): every column
  // and every per-piece quantity follows its parent; forms are re-centred by
  // the child's offset and the re-centring's rounding is added to the errors:
  // the rounding of c + o l is one fused operation per entry, <= u (|c| + |o| |l|),
  // and t_mid is rounded too (the form's centre moves by <= u |t_mid| along l).
  void Split(const std::vector<NewInterval>& children) {
    const Eigen::VectorXd nxc = ColumnNormsUpper(c), nxl = ColumnNormsUpper(l);
    const Eigen::Index K0 = K();
    // The hidden forms' norms ([Pc | Pl], 2K) only of the parents that are
    // re-centred (most pieces pass unsplit).
    Eigen::VectorXd np = Eigen::VectorXd::Zero(2 * K0);
    for (const NewInterval& ch : children) {
      if (ch.offset == 0 || np(ch.parent) > 0) continue;
      np(ch.parent) = FrobeniusNormUpper(P.col(ch.parent));
      np(K0 + ch.parent) = FrobeniusNormUpper(P.col(K0 + ch.parent));
    }
    GatherShift(children, &c, &l);
    GatherShiftStacked(children, &P);
    if (track) {
      GatherCopy(children, &P1);
      GatherCopy(children, &P2);
    }
    std::vector<PieceState> next;
    next.reserve(children.size());
    for (const NewInterval& ch : children) {
      const PieceState& p = pieces[ch.parent];
      PieceState q = p;
      const double o = std::abs(ch.offset);
      q.t_mid = p.t_mid + ch.offset;
      q.h = ch.h;
      // An unsplit piece (offset 0) keeps its forms exactly: c + 0 l = c, t_mid + 0 = t_mid.
      const double t_round = u * std::abs(q.t_mid);
      const double x_shift = o > 0 ? u * (nxc(ch.parent) + o * nxl(ch.parent)) + 2 * t_round * nxl(ch.parent) : 0.0;
      q.error = p.error + x_shift;
      const double npc = np(ch.parent), npl = np(K0 + ch.parent);
      const double hidden_shift = o > 0 ? u * (npc + o * npl) + 2 * t_round * npl : 0.0;
      q.e_shift = p.e_shift + hidden_shift;
      q.e_pre = p.e_pre + (q.e_shift - p.e_shift);
      // The re-centring of the layer input is an error entering this layer.
      if (track) Inject(&q, q.error - p.error);
      next.push_back(std::move(q));
    }
    pieces.swap(next);
  }

  // Drops the pieces with keep[k] == 0 between layers (the cutoff), in order.
  void Keep(const std::vector<char>& keep) {
    Eigen::Index to = 0;
    for (Eigen::Index k = 0; k < K(); ++k) {
      if (!keep[static_cast<size_t>(k)]) continue;
      if (to != k) {
        c.col(to) = c.col(k);
        l.col(to) = l.col(k);
        pieces[static_cast<size_t>(to)] = std::move(pieces[static_cast<size_t>(k)]);
      }
      ++to;
    }
    c.conservativeResize(Eigen::NoChange, to);
    l.conservativeResize(Eigen::NoChange, to);
    pieces.resize(static_cast<size_t>(to));
  }

 private:
  static void GatherShift(const std::vector<NewInterval>& ch, Eigen::MatrixXd* c, Eigen::MatrixXd* l) {
    Eigen::MatrixXd nc(c->rows(), static_cast<Eigen::Index>(ch.size()));
    Eigen::MatrixXd nl(l->rows(), static_cast<Eigen::Index>(ch.size()));
    for (size_t i = 0; i < ch.size(); ++i) {
      nc.col(i) = c->col(ch[i].parent) + ch[i].offset * l->col(ch[i].parent);
      nl.col(i) = l->col(ch[i].parent);
    }
    c->swap(nc);
    l->swap(nl);
  }
  // GatherShift for [c | l] side by side in one matrix (same operations per entry).
  static void GatherShiftStacked(const std::vector<NewInterval>& ch, Eigen::MatrixXd* cl) {
    const Eigen::Index K0 = cl->cols() / 2, K1 = static_cast<Eigen::Index>(ch.size());
    Eigen::MatrixXd out(cl->rows(), 2 * K1);
    for (Eigen::Index i = 0; i < K1; ++i) {
      const Eigen::Index p = ch[static_cast<size_t>(i)].parent;
      out.col(i) = cl->col(p) + ch[static_cast<size_t>(i)].offset * cl->col(K0 + p);
      out.col(K1 + i) = cl->col(K0 + p);
    }
    cl->swap(out);
  }
  static void GatherCopy(const std::vector<NewInterval>& ch, Eigen::MatrixXd* m) {
    Eigen::MatrixXd out(m->rows(), static_cast<Eigen::Index>(ch.size()));
    for (size_t i = 0; i < ch.size(); ++i) out.col(i) = m->col(ch[i].parent);
    m->swap(out);
  }
};

// The tighter bound of jacobian_products from a piece's records (see SweepOptions).
double BackwardErrorBound(double input_delta, const std::vector<LayerRecord>& records) {
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();  // product of the later layers' Jacobians
  double dev = 0;                                   // ||P_exact - P||_F
  double scale = 1;                                 // factors of unstable layers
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
inline double ProductError(double normA_F, double w_A, int inner, double nc, double nl, double h, double nb) {
  return Gamma(inner + 2) * (normA_F * nc + nb) + w_A * nc + h * (Gamma(inner + 1) * normA_F * nl + w_A * nl);
}

void ApplyUniSound(const UniLayer& L, const UniWeightError& w, PieceBatch* s) {
  const int n = static_cast<int>(L.R.rows());
  const double w_R = w.R, nR = w.R_frobenius, nb = w.b_frobenius;
  const Eigen::VectorXd nc = ColumnNormsUpper(s->c), nl = ColumnNormsUpper(s->l);
  Eigen::MatrixXd c = L.R * s->c;
  c.colwise() += L.b;
  s->l = L.R * s->l;
  s->c.swap(c);
  for (int k = 0; k < s->K(); ++k) {  // ||R_exact||_2 = 1: input error passes unchanged
    PieceState& p = s->pieces[k];
    const double delta = RoundUp(ProductError(nR, w_R, n, nc(k), nl(k), p.h, nb), 4);
    p.error = RoundUp(p.error + delta, 4);
    if (s->track) {
      LayerRecord r;
      r.J = L.R;  // affine everywhere: always stable
      r.J_error = w_R * std::sqrt(2.0);
      r.delta = delta;
      p.history.push_back(r);
    }
  }
}

// Y += A X with a bound, per column, on the rounding of the product A X
// (not of the addition): plain GEMM with gamma_k ||A||_F ||x|| (a_frobenius
// >= ||A||_F, x_norms >= the columns' norms) or, when `accurate`, error-free
// split GEMMs with u ||(A X)_col|| + err. X may be other rows of Y's matrix.
template <typename XBlock, typename YBlock>
Eigen::VectorXd AddProduct(const Eigen::MatrixXd& A, double a_frobenius, const Eigen::MatrixBase<XBlock>& X,
                           const Eigen::VectorXd& nx, bool accurate, YBlock Y) {
  Eigen::VectorXd bound(X.cols());
  if (!accurate) {
    FixedOrderProduct(A, X, Y, ProductUpdate::kAdd);
    const double g = Gamma(static_cast<double>(A.cols()) + 1) * a_frobenius;
    for (Eigen::Index k = 0; k < X.cols(); ++k) bound(k) = g * nx(k);
    return bound;
  }
  const AccurateMatrix P = AccurateProduct(A, Eigen::MatrixXd(X));
  const Eigen::MatrixXd R = P.Rounded();  // one rounding per entry
  Y += R;
  const Eigen::VectorXd nr = ColumnNormsUpper(R);
  for (Eigen::Index k = 0; k < X.cols(); ++k) bound(k) = RoundUp(2 * u * nr(k) + P.err, 4);
  return bound;
}

void ApplyMonSound(const MonLayer& L, const MonWeightError& w, const SweepOptions& options, PieceBatch* s,
                   SweepStats* stats) {
  const int n = static_cast<int>(L.U.cols());
  const int m = L.hidden();
  // Pre-activations start with U x + b for all sublayers at once.
  {
    const int K = s->K();
    s->P.resize(m, 2 * K);
    FixedOrderProduct(L.U, s->c, s->Pc());
    FixedOrderProduct(L.U, s->l, s->Pl());
    s->Pc().colwise() += L.b;
  }
  const double nU = w.U_frobenius, nbias = w.b_frobenius;
  // jacobian_products: the pattern's Jacobian from the unit tangents e1, e2
  // (P1 = U e1, P2 = U e2 onwards) and a bound of their rounding (Frobenius
  // over both tangents); `stable`: no unit can change sign on the tube of
  // radius `error` around the piece.
  const bool track = s->track;
  {
    const int K = s->K();
    if (track) {
      s->P1 = L.U.col(0).replicate(1, K);  // U e_c is a column of U: no rounding
      s->P2 = L.U.col(1).replicate(1, K);
    }
    const Eigen::VectorXd nc = ColumnNormsUpper(s->c), nl = ColumnNormsUpper(s->l);
    for (int k = 0; k < K; ++k) {
      PieceState& p = s->pieces[k];
      p.e_u = ProductError(nU, w.U, n, nc(k), nl(k), p.h, nbias);
      p.e_z_prev = p.e_z_sq = p.e_shift = 0;
      p.et_pre = w.U * std::sqrt(2.0);
      p.et_z_prev = p.et_z_sq = 0;
      p.stable = true;
    }
  }
  std::vector<double> roots;
  std::vector<NewInterval> children;
  for (size_t j = 0; j < L.units.size(); ++j) {
    const int off = L.offsets[j], nj = L.units[j];
    for (PieceState& p : s->pieces) p.e_pre = p.e_u + p.e_shift;
    if (j > 0) {
      const int offp = L.offsets[j - 1], np = L.units[j - 1];
      // Value and slope columns ([Pc | Pl], 2K) in one product; bounds per column.
      const int K = s->K();
      const Eigen::VectorXd nz = ColumnNormsUpper(s->P.middleRows(offp, np));
      const Eigen::VectorXd r = AddProduct(L.C[j], w.C_frobenius[j], s->P.middleRows(offp, np), nz,
                                           options.accurate_products, s->P.middleRows(off, nj));
      const double nC = w.C_frobenius[j];
      const Eigen::VectorXd npre = ColumnNormsUpper(s->P.middleRows(off, nj));
      for (int k = 0; k < K; ++k) {
        PieceState& p = s->pieces[k];
        p.e_pre += w.C_norm_upper[j] * p.e_z_prev + r(k) + w.C[j] * nz(k) + p.h * (r(K + k) + w.C[j] * nz(K + k)) +
                   u * (npre(k) + p.h * npre(K + k));
      }
      if (track) {
        const Eigen::VectorXd nt = StackedColumnNormsUpper(s->P1.middleRows(offp, np), s->P2.middleRows(offp, np));
        FixedOrderProduct(L.C[j], s->P1.middleRows(offp, np), s->P1.middleRows(off, nj), ProductUpdate::kAdd);
        FixedOrderProduct(L.C[j], s->P2.middleRows(offp, np), s->P2.middleRows(off, nj), ProductUpdate::kAdd);
        const Eigen::VectorXd ntn = StackedColumnNormsUpper(s->P1.middleRows(off, nj), s->P2.middleRows(off, nj));
        for (int k = 0; k < s->K(); ++k) {
          PieceState& p = s->pieces[k];
          p.et_pre = w.U * std::sqrt(2.0) + w.C_norm_upper[j] * p.et_z_prev + (Gamma(np + 2) * nC + w.C[j]) * nt(k) +
                     u * ntn(k);
        }
      }
    }
    // Sign changes inside a sub-interval: split at the root, or bound.
    children.clear();
    bool any_split = false;
    for (int k = 0; k < s->K(); ++k) {
      const PieceState& p = s->pieces[k];
      const double h = p.h;
      auto pc = s->P.col(k).segment(off, nj), pl = s->P.col(s->K() + k).segment(off, nj);
      const double scale = pc.cwiseAbs().maxCoeff() + h * pl.cwiseAbs().maxCoeff();
      const double tau = options.relax_tolerance * scale;
      roots.clear();
      for (int i = 0; i < nj; ++i) {
        const double r = h * std::abs(pl(i));
        const double lo = pc(i) - r, hi = pc(i) + r;
        if (lo < 0 && hi > 0 && std::min(hi, -lo) > tau) roots.push_back(-pc(i) / pl(i));
      }
      if (roots.empty()) {
        children.push_back({k, 0.0, h});
        continue;
      }
      any_split = true;
      std::sort(roots.begin(), roots.end());
      double left = -h;
      auto emit = [&](double right) {
        if (!(right > left)) return;
        const double o = 0.5 * (left + right);
        // Inflate so that pieces cover the parent despite rounding of o and t_mid.
        const double hh = 0.5 * (right - left) * (1 + 8 * u) + 4 * u * (std::abs(p.t_mid) + h);
        children.push_back({k, o, hh});
        left = right;
      };
      for (double r : roots)
        if (r > left + 4 * u * h && r < h - 4 * u * h) emit(r);
      emit(h);
    }
    if (any_split) {
      if (stats) stats->splits += static_cast<int64_t>(children.size()) - s->K();
      s->Split(children);
    }
    // relu: active units keep their form, inactive ones are 0, the rest get
    // the cheaper of the two with its deviation bounded.
    for (int k = 0; k < s->K(); ++k) {
      PieceState& p = s->pieces[k];
      const double h = p.h;
      auto pc = s->P.col(k).segment(off, nj);
      auto pl = s->P.col(s->K() + k).segment(off, nj);
      double dev2 = 0;
      // Stable: the range clears zero by the computation error plus the
      // pre-activation's gradient times the tube radius.
      const double tube = track ? p.error : 0.0;
      const double grad_err = track ? p.et_pre : 0.0;
      for (int i = 0; i < nj; ++i) {
        const double r = h * std::abs(pl(i));
        const double lo = pc(i) - r, hi = pc(i) + r;
        if (track && p.stable) {
          const double g = std::hypot(s->P1(off + i, k), s->P2(off + i, k)) + grad_err;
          const double margin = RoundUp(p.e_pre + g * tube, 4);
          if (!(lo > margin || hi < -margin)) p.stable = false;
        }
        if (lo >= 0) continue;
        if (hi <= 0) {
          pc(i) = 0;
          pl(i) = 0;
          if (track) s->P1(off + i, k) = s->P2(off + i, k) = 0;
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
      const double e_z = RoundUp(p.e_pre + std::sqrt(dev2), 4);
      p.e_z_prev = e_z;
      p.e_z_sq += e_z * e_z;
      if (track) {  // masks of stable units are exact: z_j's tangent error is the pre-activation's
        p.et_z_prev = RoundUp(p.et_pre, 4);
        p.et_z_sq += p.et_z_prev * p.et_z_prev;
      }
    }
  }
  // y = mu x + V z + by.
  const int K = s->K();
  const Eigen::VectorXd nxc = ColumnNormsUpper(s->c), nxl = ColumnNormsUpper(s->l);
  // [yc | yl] = mu [c | l] + V [Pc | Pl], one product.
  const Eigen::VectorXd nz = ColumnNormsUpper(s->P);
  Eigen::MatrixXd y(s->c.rows(), 2 * K);
  y.leftCols(K) = L.mu * s->c;
  y.rightCols(K) = L.mu * s->l;
  const Eigen::VectorXd rv = AddProduct(L.V, w.V_frobenius, s->P, nz, options.accurate_products, y.leftCols(2 * K));
  Eigen::MatrixXd yc = y.leftCols(K), yl = y.rightCols(K);
  yc.colwise() += L.by;
  const double nV = w.V_frobenius, nby = w.by_frobenius;
  const Eigen::VectorXd nyc = ColumnNormsUpper(yc), nyl = ColumnNormsUpper(yl);
  for (int k = 0; k < K; ++k) {
    PieceState& p = s->pieces[k];
    const double h = p.h;
    // Hidden errors (all sublayers) propagate through V_exact; mu and V rounding;
    // the sums' roundings; then the input error through the layer's Lipschitz bound.
    const double e_hidden = w.V_norm_upper * std::sqrt(p.e_z_sq + (p.e_shift * p.e_shift));
    const double local = RoundUp(e_hidden + rv(k) + w.V * nz(k) + h * (rv(K + k) + w.V * nz(K + k)) + u * nby +
                                     (w.mu + 2 * u * L.mu) * (nxc(k) + h * nxl(k)) + 2 * u * (nyc(k) + h * nyl(k)),
                                 6);
    p.error = RoundUp(w.nu_upper * p.error + local, 6);
    if (track) {
      LayerRecord r;
      r.delta = local;
      r.lipschitz = w.nu_upper;
      r.stable = p.stable;
      // J = mu I + V [Z1 Z2]: the exact one differs by the tangents' and weights' errors.
      r.J.col(0) = L.mu * Eigen::Vector2d::UnitX() + L.V * s->P1.col(k);
      r.J.col(1) = L.mu * Eigen::Vector2d::UnitY() + L.V * s->P2.col(k);
      const double nt = NormUpperFromSquares(s->P1.col(k).squaredNorm() + s->P2.col(k).squaredNorm(), 2.0 * m + 1);
      r.J_error = RoundUp(w.V_norm_upper * std::sqrt(p.et_z_sq) + (Gamma(m + 2) * nV + w.V) * nt +
                              (w.mu + 2 * u * L.mu) * std::sqrt(2.0) + 2 * u * r.J.norm(),
                          6);
      p.history.push_back(r);
      if (stats) ++(r.stable ? stats->stable_layers : stats->unstable_layers);
    }
  }
  s->c.swap(yc);
  s->l.swap(yl);
}

}  // namespace

std::vector<SegmentPiece> SweepSegment(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& a,
                                       const Eigen::Vector2d& b, double t_lo, double t_hi, double input_error,
                                       const SweepOptions& options, SweepStats* stats) {
  return SweepSegmentIntervals(net, weights, a, b, {{t_lo, t_hi}}, input_error, options, stats);
}

namespace {

// The forms of x(t) = a + t (b - a) on each interval, before the first layer.
PieceBatch InitialBatch(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const std::vector<std::pair<double, double>>& intervals, double input_error, bool track) {
  PieceBatch s;
  s.track = track;
  const Eigen::Vector2d d = b - a;
  const auto K = static_cast<Eigen::Index>(intervals.size());
  s.c.resize(2, K);
  s.l = d.replicate(1, K);
  for (Eigen::Index k = 0; k < K; ++k) {
    const auto [t_lo, t_hi] = intervals[static_cast<size_t>(k)];
    PieceState first;
    first.t_mid = 0.5 * (t_lo + t_hi);
    first.h = RoundUp(0.5 * (t_hi - t_lo), 3) + 2 * u * std::abs(first.t_mid);
    s.c.col(k) = a + first.t_mid * d;
    // Rounding of d = b - a (relative u) and of the centre a + t_mid d.
    first.error = RoundUp(input_error + u * d.norm() * (first.h + 2 * std::abs(first.t_mid)) +
                              2 * u * (a.norm() + std::abs(first.t_mid) * d.norm()),
                          4);
    if (s.track) first.input_delta = first.error;
    s.pieces.push_back(std::move(first));
  }
  return s;
}

// The cutoff's lower bound of |g_exact - center| over a piece with form
// c + s l (|s| <= h) and error bound `error` at the input of monotone layer k,
// rounded down at every step (0 when it proves nothing).
double CutoffLower(const SweepCutoff& cut, int k, const Eigen::Vector2d& c, const Eigen::Vector2d& l, double h,
                   double error) {
  const double apart = AffineSegmentDistance(c, l, h, cut.anchor[static_cast<size_t>(k)]).lower;
  const double dist = RoundDown(apart - RoundUp(error + cut.anchor_error[static_cast<size_t>(k)], 1), 1);
  return RoundDown(RoundDown(cut.mu_rest[static_cast<size_t>(k)] * dist, 1) - cut.delta, 1);
}

}  // namespace

std::vector<SegmentPiece> SweepSegmentIntervals(const BiLipNet& net, const WeightErrorBounds& weights,
                                                const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                                const std::vector<std::pair<double, double>>& intervals,
                                                double input_error, const SweepOptions& options, SweepStats* stats) {
  DC_THROW_UNLESS(net.dim() == 2);
  DC_THROW_UNLESS(!intervals.empty());
  for (const auto& [t_lo, t_hi] : intervals) DC_THROW_UNLESS(t_lo <= t_hi);
  DC_THROW_UNLESS(weights.mon.size() == net.mon_layers().size());
  const SweepCutoff* cut = options.cutoff;
  DC_THROW_UNLESS(!cut ||
                  (!options.jacobian_products && cut->anchor.size() == net.mon_layers().size() &&
                   cut->anchor_error.size() == cut->anchor.size() && cut->mu_rest.size() == cut->anchor.size()));
  PieceBatch s = InitialBatch(a, b, intervals, input_error, options.jacobian_products);
  std::vector<SegmentPiece> out;
  std::vector<char> keep;
  for (int k = 0; k < net.depth() && s.K() > 0; ++k) {
    ApplyUniSound(net.uni_layers()[k], weights.uni[k], &s);
    if (cut) {
      keep.assign(static_cast<size_t>(s.K()), 1);
      int64_t cut_here = 0;
      for (int i = 0; i < s.K(); ++i) {
        const PieceState& p = s.pieces[static_cast<size_t>(i)];
        const double lower = CutoffLower(*cut, k, s.c.col(i), s.l.col(i), p.h, p.error);
        if (!(lower > cut->threshold)) continue;
        out.push_back({p.t_mid, p.h, s.c.col(i), s.l.col(i), p.error, lower});
        keep[static_cast<size_t>(i)] = 0;
        ++cut_here;
      }
      if (cut_here > 0) {
        if (stats) stats->cut_pieces += cut_here;
        s.Keep(keep);
        if (s.K() == 0) break;
      }
    }
    ApplyMonSound(net.mon_layers()[k], weights.mon[k], options, &s, stats);
  }
  if (s.K() > 0) ApplyUniSound(net.uni_layers()[net.depth()], weights.uni[net.depth()], &s);
  out.reserve(out.size() + static_cast<size_t>(s.K()));
  for (int k = 0; k < s.K(); ++k) {
    const PieceState& p = s.pieces[k];
    // Both bounds are valid; keep the smaller.
    const double e = s.track ? std::min(p.error, BackwardErrorBound(p.input_delta, p.history)) : p.error;
    out.push_back({p.t_mid, p.h, s.c.col(k), s.l.col(k), e});
  }
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.t_mid < y.t_mid; });
  return out;
}

SweepCutoff MakeSweepCutoff(const BiLipNet& net, const WeightErrorBounds& weights, const Eigen::Vector2d& anchor,
                            const Eigen::Vector2d& center, double threshold) {
  DC_THROW_UNLESS(net.dim() == 2 && weights.mon.size() == net.mon_layers().size());
  SweepCutoff cut;
  cut.threshold = threshold;
  const int D = net.depth();
  // The anchor as a piece of width 0: no unit changes sign on it, so it stays one piece.
  PieceBatch s = InitialBatch(anchor, anchor, {{0.0, 0.0}}, 0.0, false);
  const SweepOptions plain;
  for (int k = 0; k < D; ++k) {
    ApplyUniSound(net.uni_layers()[k], weights.uni[k], &s);
    DC_THROW_UNLESS(s.K() == 1);
    cut.anchor.emplace_back(s.c.col(0));
    cut.anchor_error.push_back(s.pieces[0].error);
    ApplyMonSound(net.mon_layers()[k], weights.mon[k], plain, &s, nullptr);
  }
  ApplyUniSound(net.uni_layers()[D], weights.uni[D], &s);
  DC_THROW_UNLESS(s.K() == 1);
  const double off = (Eigen::Vector2d(s.c.col(0)) - center).norm();  // 3 roundings
  cut.delta = RoundUp(RoundUp(off, 3) + s.pieces[0].error, 1);
  // mu_rest_k = prod_{j >= k} (mu_j - |mu_j,exact - mu_j|), from the last layer back.
  cut.mu_rest.assign(static_cast<size_t>(D), 0.0);
  double mu = 1;
  for (int k = D - 1; k >= 0; --k) {
    mu = RoundDown(mu * std::max(0.0, RoundDown(net.mon_layers()[k].mu - weights.mon[k].mu, 1)), 1);
    cut.mu_rest[static_cast<size_t>(k)] = mu;
  }
  return cut;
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
