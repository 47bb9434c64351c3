#include "train/bilipnet_gradient.h"

#include <tbb/parallel_for.h>

#include <Eigen/LU>
#include <cmath>

#include "src/error.h"

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ---------------------------------------------------------------------------
// Cayley map. For a tall W (m x k, m >= k), W = [G; H]:
//   Z = G - G^T + H^T H,  Zi = inv(I + Z),  C = [Zi (I - Z); -2 H Zi].
// Zi (I - Z) = Zi (2I - (I + Z)) = 2 Zi - I, which is cheaper and is what the
// reverse mode differentiates.
CayleyMap CayleyMap::Compute(const MatrixXd& F, double s) {
  CayleyMap c;
  c.norm = F.norm();
  DC_THROW_UNLESS(c.norm > 0 && std::isfinite(c.norm));
  c.transposed = F.cols() > F.rows();
  const double scale = s / c.norm;
  const MatrixXd W = c.transposed ? MatrixXd(scale * F.transpose()) : MatrixXd(scale * F);
  const int k = static_cast<int>(W.cols());
  const auto G = W.topRows(k);
  c.H = W.bottomRows(W.rows() - k);
  MatrixXd A = G - G.transpose();
  A.noalias() += c.H.transpose() * c.H;
  A.diagonal().array() += 1.0;
  // I + Z has eigenvalues with real part >= 1 (skew + PSD), so LU is safe.
  c.Zi = A.partialPivLu().inverse();
  MatrixXd tall(W.rows(), k);
  tall.topRows(k) = 2.0 * c.Zi;
  tall.topRows(k).diagonal().array() -= 1.0;
  tall.bottomRows(W.rows() - k).noalias() = -2.0 * c.H * c.Zi;
  if (c.transposed) c.C = tall.transpose();
  else c.C = std::move(tall);
  return c;
}

MatrixXd CayleyMap::Backward(const MatrixXd& F, double s, const MatrixXd& dC, double* ds) const {
  const MatrixXd dTall = transposed ? MatrixXd(dC.transpose()) : dC;
  const int k = static_cast<int>(Zi.rows());
  const auto dC1 = dTall.topRows(k);
  const auto dC2 = dTall.bottomRows(dTall.rows() - k);
  // C1 = 2 Zi - I, C2 = -2 H Zi.
  MatrixXd dZi = 2.0 * dC1;
  dZi.noalias() -= 2.0 * H.transpose() * dC2;
  MatrixXd dW(dTall.rows(), k);
  auto dH = dW.bottomRows(dTall.rows() - k);
  dH.noalias() = -2.0 * dC2 * Zi.transpose();
  // Zi = inv(A): dA = -Zi^T dZi Zi^T; A = I + Z.
  const MatrixXd tmp = Zi.transpose() * dZi;
  MatrixXd dZ;
  dZ.noalias() = -tmp * Zi.transpose();
  // Z = G - G^T + H^T H.
  dW.topRows(k) = dZ - dZ.transpose();
  const MatrixXd sym = dZ + dZ.transpose();
  dH.noalias() += H * sym;
  // W = (s / ||F||) F (in the tall orientation).
  const MatrixXd dWs = transposed ? MatrixXd(dW.transpose()) : dW;
  const double inner = (dWs.array() * F.array()).sum();
  *ds += inner / norm;
  return (s / norm) * dWs - (s * inner / (norm * norm * norm)) * F;
}

// ---------------------------------------------------------------------------
void WeightGradient::SetZero() {
  for (auto& u : uni) {
    u.dR.setZero();
    u.db.setZero();
  }
  for (auto& m : mon) {
    m.dmu = m.dc1 = m.dc2 = 0;
    m.dby.setZero();
    for (auto& x : m.dS) x.setZero();
    for (auto& x : m.dM) x.setZero();
    for (auto& x : m.db) x.setZero();
  }
}

WeightGradient& WeightGradient::operator+=(const WeightGradient& o) {
  DC_THROW_UNLESS(uni.size() == o.uni.size() && mon.size() == o.mon.size());
  for (size_t k = 0; k < uni.size(); ++k) {
    uni[k].dR += o.uni[k].dR;
    uni[k].db += o.uni[k].db;
  }
  for (size_t k = 0; k < mon.size(); ++k) {
    Mon& m = mon[k];
    const Mon& n = o.mon[k];
    m.dmu += n.dmu;
    m.dc1 += n.dc1;
    m.dc2 += n.dc2;
    m.dby += n.dby;
    for (size_t j = 0; j < m.dS.size(); ++j) {
      m.dS[j] += n.dS[j];
      m.dM[j] += n.dM[j];
      m.db[j] += n.db[j];
    }
  }
  return *this;
}

// ---------------------------------------------------------------------------
namespace {

void LayerBounds(const BiLipNetParams& p, int k, double* mu, double* nu) {
  *mu = p.LayerMu(k);
  *nu = p.LayerNu(k);
}

MonWeights ComputeMon(const BiLipNetParams& p, int k) {
  const MonLayerParams& m = p.mon[k];
  MonWeights w;
  LayerBounds(p, k, &w.mu, &w.nu);
  w.gam = w.nu - w.mu;
  DC_THROW_UNLESS(w.gam >= 0);
  w.c1 = std::sqrt(2.0 * w.gam);
  w.c2 = std::sqrt(0.5 * w.gam);
  w.q = CayleyMap::Compute(m.Fq, m.fq);
  const int L = static_cast<int>(p.units.size());
  int off = 0;
  for (int j = 0; j < L; ++j) {
    const int nj = p.units[j];
    w.offset.push_back(off);
    w.ab.push_back(CayleyMap::Compute(m.Fab[j], m.fab[j]));
    const MatrixXd& abt = w.ab[j].C;
    const auto AT = abt.topRows(nj);
    MatrixXd S = w.q.C.middleCols(off, nj) * AT;
    MatrixXd M;
    if (j > 0) {
      const int np = p.units[j - 1];
      const auto BT = abt.bottomRows(np);
      S.noalias() -= w.q.C.middleCols(w.offset[j - 1], np) * BT;
      const auto ATprev = w.ab[j - 1].C.topRows(np);
      M.noalias() = BT.transpose() * ATprev;
    }
    w.S.push_back(std::move(S));
    w.M.push_back(std::move(M));
    off += nj;
  }
  return w;
}

}  // namespace

DifferentiableBiLipNet::DifferentiableBiLipNet(const BiLipNetParams& params, bool parallel)
    : params_(params) {
  const int D = params_.depth();
  DC_THROW_UNLESS(D >= 1 && static_cast<int>(params_.uni.size()) == D + 1);
  DC_THROW_UNLESS(!params_.units.empty());
  uni_.resize(D + 1);
  mon_.resize(D);
  // Layers are independent: 2D + 1 tasks.
  auto task = [&](int t) {
    if (t <= D) uni_[t].r = CayleyMap::Compute(params_.uni[t].W, params_.uni[t].a);
    else mon_[t - D - 1] = ComputeMon(params_, t - D - 1);
  };
  if (parallel) {
    tbb::parallel_for(0, 2 * D + 1, task);
  } else {
    for (int t = 0; t < 2 * D + 1; ++t) task(t);
  }
}

void DifferentiableBiLipNet::Forward(const MatrixXd& x_in, MatrixXd* y, Tape* tape) const {
  DC_THROW_UNLESS(x_in.rows() == dim() && y != nullptr);
  const int D = depth();
  const int L = static_cast<int>(params_.units.size());
  if (tape) {
    tape->uni_in.resize(D + 1);
    tape->mon_in.resize(D);
    tape->z.assign(D, std::vector<MatrixXd>(L));
  }
  MatrixXd x = x_in;
  std::vector<MatrixXd> local_z(L);
  for (int k = 0; k <= D; ++k) {
    // uni_k: x <- R x + b.
    MatrixXd r;
    r.noalias() = uni_[k].r.C * x;
    r.colwise() += params_.uni[k].b;
    if (tape) tape->uni_in[k] = std::move(x);
    x = std::move(r);
    if (k == D) break;
    // mon_k.
    const MonWeights& w = mon_[k];
    std::vector<MatrixXd>& z = tape ? tape->z[k] : local_z;
    MatrixXd out = w.mu * x;
    out.colwise() += params_.mon[k].by;
    for (int j = 0; j < L; ++j) {
      MatrixXd pre;
      pre.noalias() = (w.c1 * w.S[j].transpose()) * x;
      if (j > 0) pre.noalias() += (2.0 * w.M[j]) * z[j - 1];
      pre.colwise() += params_.mon[k].b[j];
      z[j] = pre.cwiseMax(0.0);
      out.noalias() += (w.c2 * w.S[j]) * z[j];
    }
    if (tape) tape->mon_in[k] = std::move(x);
    x = std::move(out);
  }
  *y = std::move(x);
}

MatrixXd DifferentiableBiLipNet::Evaluate(const MatrixXd& x) const {
  MatrixXd y;
  Forward(x, &y, nullptr);
  return y;
}

WeightGradient DifferentiableBiLipNet::ZeroWeightGradient() const {
  const int n = dim();
  WeightGradient g;
  g.uni.resize(uni_.size());
  for (auto& u : g.uni) {
    u.dR = MatrixXd::Zero(n, n);
    u.db = VectorXd::Zero(n);
  }
  g.mon.resize(mon_.size());
  const int L = static_cast<int>(params_.units.size());
  for (auto& m : g.mon) {
    m.dby = VectorXd::Zero(n);
    for (int j = 0; j < L; ++j) {
      const int nj = params_.units[j];
      m.dS.push_back(MatrixXd::Zero(n, nj));
      m.dM.push_back(j > 0 ? MatrixXd::Zero(nj, params_.units[j - 1]) : MatrixXd());
      m.db.push_back(VectorXd::Zero(nj));
    }
  }
  return g;
}

void DifferentiableBiLipNet::Backward(const Tape& tape, const MatrixXd& dy, WeightGradient* grad,
                                      MatrixXd* dx_out) const {
  const int D = depth();
  const int L = static_cast<int>(params_.units.size());
  DC_THROW_UNLESS(grad != nullptr && static_cast<int>(tape.uni_in.size()) == D + 1);
  DC_THROW_UNLESS(dy.rows() == dim() && dy.cols() == tape.cols());
  MatrixXd d = dy;
  for (int k = D; k >= 0; --k) {
    // uni_k: y = R x + b.
    {
      const MatrixXd& x = tape.uni_in[k];
      WeightGradient::Uni& g = grad->uni[k];
      g.dR.noalias() += d * x.transpose();
      g.db += d.rowwise().sum();
      MatrixXd dx;
      dx.noalias() = uni_[k].r.C.transpose() * d;
      d = std::move(dx);
    }
    if (k == 0) break;
    // mon_{k-1}.
    const int km = k - 1;
    const MonWeights& w = mon_[km];
    const MatrixXd& x = tape.mon_in[km];
    const std::vector<MatrixXd>& z = tape.z[km];
    WeightGradient::Mon& g = grad->mon[km];
    MatrixXd dx = w.mu * d;
    g.dmu += (d.array() * x.array()).sum();
    g.dby += d.rowwise().sum();
    MatrixXd carry;  // dL/dz_j arriving from the pre-activation of sublayer j+1
    for (int j = L - 1; j >= 0; --j) {
      // out += c2 S_j z_j
      const MatrixXd G = d * z[j].transpose();
      g.dS[j] += w.c2 * G;
      g.dc2 += (w.S[j].array() * G.array()).sum();
      MatrixXd dp;
      dp.noalias() = (w.c2 * w.S[j].transpose()) * d;
      if (j < L - 1) dp += carry;
      // z_j = relu(pre): derivative 0 where z_j == 0 (relu'(0) = 0).
      dp = (z[j].array() > 0.0).select(dp, 0.0);
      g.db[j] += dp.rowwise().sum();
      // pre += c1 S_j^T x
      const MatrixXd Hm = x * dp.transpose();
      g.dS[j] += w.c1 * Hm;
      g.dc1 += (w.S[j].array() * Hm.array()).sum();
      dx.noalias() += (w.c1 * w.S[j]) * dp;
      // pre += 2 M_j z_{j-1}
      if (j > 0) {
        g.dM[j].noalias() += 2.0 * dp * z[j - 1].transpose();
        carry.noalias() = (2.0 * w.M[j].transpose()) * dp;
      }
    }
    d = std::move(dx);
  }
  if (dx_out) *dx_out = std::move(d);
}

BiLipNetParams DifferentiableBiLipNet::ParamGradient(const WeightGradient& grad,
                                                     bool parallel) const {
  const int D = depth();
  const int L = static_cast<int>(params_.units.size());
  BiLipNetParams out = params_;
  auto uni_task = [&](int k) {
    const UniLayerParams& p = params_.uni[k];
    UniLayerParams& o = out.uni[k];
    o.a = 0;
    o.W = uni_[k].r.Backward(p.W, p.a, grad.uni[k].dR, &o.a);
    o.b = grad.uni[k].db;
  };
  auto mon_task = [&](int k) {
    const MonLayerParams& p = params_.mon[k];
    const MonWeights& w = mon_[k];
    const WeightGradient::Mon& g = grad.mon[k];
    MonLayerParams& o = out.mon[k];
    o.by = g.dby;
    for (int j = 0; j < L; ++j) o.b[j] = g.db[j];
    // S_j = QT_j AT_j - QT_{j-1} BT_j,  M_j = BT_j^T AT_{j-1}.
    MatrixXd dQ = MatrixXd::Zero(w.q.C.rows(), w.q.C.cols());
    std::vector<MatrixXd> dABT(L);
    for (int j = 0; j < L; ++j) dABT[j] = MatrixXd::Zero(w.ab[j].C.rows(), w.ab[j].C.cols());
    for (int j = 0; j < L; ++j) {
      const int nj = params_.units[j];
      const MatrixXd& abt = w.ab[j].C;
      const auto AT = abt.topRows(nj);
      const auto QTj = w.q.C.middleCols(w.offset[j], nj);
      dQ.middleCols(w.offset[j], nj).noalias() += g.dS[j] * AT.transpose();
      dABT[j].topRows(nj).noalias() += QTj.transpose() * g.dS[j];
      if (j > 0) {
        const int np = params_.units[j - 1];
        const auto BT = abt.bottomRows(np);
        const auto QTp = w.q.C.middleCols(w.offset[j - 1], np);
        const auto ATprev = w.ab[j - 1].C.topRows(np);
        dQ.middleCols(w.offset[j - 1], np).noalias() -= g.dS[j] * BT.transpose();
        dABT[j].bottomRows(np).noalias() -= QTp.transpose() * g.dS[j];
        dABT[j].bottomRows(np).noalias() += ATprev * g.dM[j].transpose();
        dABT[j - 1].topRows(np).noalias() += BT * g.dM[j];
      }
    }
    o.fq = 0;
    o.Fq = w.q.Backward(p.Fq, p.fq, dQ, &o.fq);
    for (int j = 0; j < L; ++j) {
      o.fab[j] = 0;
      o.Fab[j] = w.ab[j].Backward(p.Fab[j], p.fab[j], dABT[j], &o.fab[j]);
    }
    // c1 = sqrt(2 gam), c2 = sqrt(gam / 2), gam = nu - mu.
    double dgam = 0;
    if (w.gam > 0) dgam = g.dc1 / w.c1 + g.dc2 / (4.0 * w.c2);
    const double dmu = g.dmu - dgam, dnu = dgam;
    o.logmu = o.logtau = o.lognu = 0;
    if (params_.variant == BiLipVariant::kLogMuLogTau) {
      // mu = e^logmu, nu = e^(logmu + logtau).
      o.logmu = dmu * w.mu + dnu * w.nu;
      o.logtau = dnu * w.nu;
    } else {
      // nu = e^lognu, mu = nu / tau^(1/D).
      o.lognu = dnu * w.nu + dmu * w.mu;
    }
  };
  auto task = [&](int t) {
    if (t <= D) uni_task(t);
    else mon_task(t - D - 1);
  };
  if (parallel) {
    tbb::parallel_for(0, 2 * D + 1, task);
  } else {
    for (int t = 0; t < 2 * D + 1; ++t) task(t);
  }
  out.metadata.clear();
  return out;
}

// ---------------------------------------------------------------------------
namespace {

// Visits every raw parameter block of p in the fixed flat order.
template <typename P, typename Fn>
void VisitBlocks(P& p, Fn&& fn) {
  for (auto& u : p.uni) {
    fn(u.W.data(), u.W.size());
    fn(&u.a, 1);
    fn(u.b.data(), u.b.size());
  }
  for (auto& m : p.mon) {
    fn(m.by.data(), m.by.size());
    fn(m.Fq.data(), m.Fq.size());
    fn(&m.fq, 1);
    for (size_t j = 0; j < m.Fab.size(); ++j) {
      fn(m.Fab[j].data(), m.Fab[j].size());
      fn(&m.fab[j], 1);
      fn(m.b[j].data(), m.b[j].size());
    }
    if (p.variant == BiLipVariant::kLogMuLogTau) {
      fn(&m.logmu, 1);
      fn(&m.logtau, 1);
    } else {
      fn(&m.lognu, 1);
    }
  }
}

}  // namespace

VectorXd FlattenParams(const BiLipNetParams& p) {
  VectorXd flat(p.ParameterCount());
  Eigen::Index at = 0;
  VisitBlocks(p, [&](const double* data, Eigen::Index size) {
    flat.segment(at, size) = Eigen::Map<const VectorXd>(data, size);
    at += size;
  });
  return flat;
}

void UnflattenParams(const VectorXd& flat, BiLipNetParams* p) {
  DC_THROW_UNLESS(p != nullptr && flat.size() == p->ParameterCount());
  Eigen::Index at = 0;
  VisitBlocks(*p, [&](double* data, Eigen::Index size) {
    Eigen::Map<VectorXd>(data, size) = flat.segment(at, size);
    at += size;
  });
}

double StructuralMu(const BiLipNetParams& p) {
  double mu = 1;
  for (int k = 0; k < p.depth(); ++k) mu *= p.LayerMu(k);
  return mu;
}

double StructuralNu(const BiLipNetParams& p) {
  double nu = 1;
  for (int k = 0; k < p.depth(); ++k) nu *= p.LayerNu(k);
  return nu;
}

}  // namespace diffeocert::train
