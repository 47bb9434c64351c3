#include <diffeocert/train/bilipnet_gradient.h>

#include <tbb/parallel_for.h>

#include <Eigen/LU>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ---------------------------------------------------------------------------
// Cayley map, reverse mode. In the tall orientation W = (s/||F||) F (or its
// transpose) = [G; H]: Z = G - G^T + H^T H, Zi = inv(I + Z),
// C = [Zi (I - Z); -2 H Zi], and Zi (I - Z) = 2 Zi - I, which is what the
// reverse mode differentiates.
CayleyMap CayleyMap::Compute(const MatrixXd& F, double s) {
  CayleyMap c;
  c.norm = F.norm();
  DC_THROW_UNLESS(c.norm > 0 && std::isfinite(c.norm));
  c.f = ScaledCayleyWithFactors<double>(F, s);
  return c;
}

MatrixXd CayleyMap::Backward(const MatrixXd& F, double s, const MatrixXd& dC, double* ds) const {
  const MatrixXd& Zi = f.Zi;
  const MatrixXd& H = f.H;
  const MatrixXd dTall = f.transposed ? MatrixXd(dC.transpose()) : dC;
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
  const MatrixXd dWs = f.transposed ? MatrixXd(dW.transpose()) : dW;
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
    m.dS.setZero();
    for (auto& x : m.dC) x.setZero();
    m.db.setZero();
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
    m.dS += n.dS;
    for (size_t j = 0; j < m.dC.size(); ++j) m.dC[j] += n.dC[j];
    m.db += n.db;
  }
  return *this;
}

// ---------------------------------------------------------------------------
namespace {

MonWeights ComputeMon(const BiLipNetParams& p, int k) {
  const MonLayerParams& m = p.mon[k];
  MonWeights w;
  const double mu = p.LayerMu(k), nu = p.LayerNu(k);
  DC_THROW_UNLESS(nu >= mu);
  w.q = CayleyMap::Compute(m.Fq, m.fq);
  std::vector<MatrixXd> ABT;
  for (size_t j = 0; j < p.units.size(); ++j) {
    w.ab.push_back(CayleyMap::Compute(m.Fab[j], m.fab[j]));
    ABT.push_back(w.ab.back().C());
  }
  w.layer = ComposeMonLayer(m, p.units, mu, nu, w.q.C(), std::move(ABT));
  // The same roundings as ComposeMonLayer's U and V.
  w.c1 = std::sqrt(2.0 * w.layer.gam);
  w.c2 = std::sqrt(w.layer.gam / 2.0);
  return w;
}

}  // namespace

DifferentiableBiLipNet::DifferentiableBiLipNet(const BiLipNetParams& params, bool parallel) : params_(params) {
  const int D = params_.depth();
  DC_THROW_UNLESS(D >= 1 && static_cast<int>(params_.uni.size()) == D + 1);
  DC_THROW_UNLESS(!params_.units.empty());
  uni_.resize(D + 1);
  mon_.resize(D);
  // Layers are independent: 2D + 1 tasks.
  auto task = [&](int t) {
    if (t <= D) {
      uni_[t].r = CayleyMap::Compute(params_.uni[t].W, params_.uni[t].a);
      uni_[t].layer.R = uni_[t].r.C();
      uni_[t].layer.b = params_.uni[t].b;
    } else {
      mon_[t - D - 1] = ComputeMon(params_, t - D - 1);
    }
  };
  if (parallel) {
    tbb::parallel_for(0, 2 * D + 1, task);
  } else {
    for (int t = 0; t < 2 * D + 1; ++t) task(t);
  }
}

void DifferentiableBiLipNet::Forward(const MatrixXd& in, int N, MatrixXd* y, Tape* tape) const {
  DC_THROW_UNLESS(in.rows() == dim() && y != nullptr);
  DC_THROW_UNLESS(N >= 0 && (N == 0 ? in.cols() == 0 : in.cols() % N == 0));
  const int D = depth();
  if (tape) {
    tape->primal = N;
    tape->uni_in.resize(D + 1);
    tape->mon_in.resize(D);
    tape->hidden.resize(D);
  }
  MatrixXd x = in, out;
  for (int k = 0; k <= D; ++k) {
    BiLipNet::ApplyUni(uni_[k].layer, x, N, &out);
    if (tape) tape->uni_in[k] = std::move(x);
    x = std::move(out);
    if (k == D) break;
    BiLipNet::ApplyMon(mon_[k].layer, x, N, &out, tape ? &tape->hidden[k] : nullptr);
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

void DifferentiableBiLipNet::EvaluateWithJacobian(const MatrixXd& x, MatrixXd* y, MatrixXd* jacobian) const {
  const int n = dim(), N = static_cast<int>(x.cols());
  MatrixXd in = MatrixXd::Zero(n, static_cast<Eigen::Index>(N) * (1 + n));
  in.leftCols(N) = x;
  for (int c = 0; c < n; ++c) in.row(c).segment(static_cast<Eigen::Index>(N) * (1 + c), N).setOnes();
  MatrixXd out;
  Forward(in, N, &out, nullptr);
  *y = out.leftCols(N);
  jacobian->resize(n * n, N);
  for (int c = 0; c < n; ++c)
    jacobian->middleRows(n * c, n) = out.middleCols(static_cast<Eigen::Index>(N) * (1 + c), N);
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
  for (size_t k = 0; k < mon_.size(); ++k) {
    auto& m = g.mon[k];
    const MonLayer& layer = mon_[k].layer;
    m.dby = VectorXd::Zero(n);
    m.dS = MatrixXd::Zero(n, layer.hidden());
    m.db = VectorXd::Zero(layer.hidden());
    for (int j = 0; j < L; ++j)
      m.dC.push_back(j > 0 ? MatrixXd::Zero(params_.units[j], params_.units[j - 1]) : MatrixXd());
  }
  return g;
}

void DifferentiableBiLipNet::Backward(const Tape& tape, const MatrixXd& dy, WeightGradient* grad,
                                      MatrixXd* dx_out) const {
  const int D = depth();
  DC_THROW_UNLESS(grad != nullptr && static_cast<int>(tape.uni_in.size()) == D + 1);
  DC_THROW_UNLESS(dy.rows() == dim() && dy.cols() == tape.cols());
  const int N = tape.primal;
  const Eigen::Index cols = dy.cols();
  const int T = N > 0 ? static_cast<int>(cols / N) - 1 : 0;
  MatrixXd d = dy;
  for (int k = D; k >= 0; --k) {
    // uni_k: y = R x + b (b on the primal columns).
    {
      const MatrixXd& x = tape.uni_in[k];
      WeightGradient::Uni& g = grad->uni[k];
      g.dR.noalias() += d * x.transpose();
      g.db += d.leftCols(N).rowwise().sum();
      MatrixXd dx;
      dx.noalias() = uni_[k].layer.R.transpose() * d;
      d = std::move(dx);
    }
    if (k == 0) break;
    // mon_{k-1}: out = mu x + V z (+ by),  z_j = mask_j (U_j x + C_j z_{j-1} (+ b_j)).
    const int km = k - 1;
    const MonWeights& w = mon_[km];
    const MonLayer& L = w.layer;
    const MatrixXd& x = tape.mon_in[km];
    const MatrixXd& Z = tape.hidden[km];
    WeightGradient::Mon& g = grad->mon[km];
    MatrixXd dx = L.mu * d;
    g.dmu += (d.array() * x.array()).sum();
    g.dby += d.leftCols(N).rowwise().sum();
    {
      // V = c2 S.
      const MatrixXd dV = d * Z.transpose();
      g.dS.noalias() += w.c2 * dV;
      g.dc2 += (L.S.array() * dV.array()).sum();
    }
    MatrixXd dZ;
    dZ.noalias() = L.V.transpose() * d;  // dL/dz, then dL/d(pre-activation)
    for (int j = static_cast<int>(L.units.size()) - 1; j >= 0; --j) {
      const int off = L.offsets[j], nj = L.units[j];
      auto dP = dZ.middleRows(off, nj);
      // The primal's relu pattern (relu'(0) = 0) masks every column block.
      const auto mask = (Z.middleRows(off, nj).leftCols(N).array() > 0.0);
      for (int t = 0; t <= T; ++t)
        dP.middleCols(static_cast<Eigen::Index>(t) * N, N) =
            mask.select(dP.middleCols(static_cast<Eigen::Index>(t) * N, N), 0.0);
      g.db.segment(off, nj) += dP.leftCols(N).rowwise().sum();
      if (j > 0) {
        const int op = L.offsets[j - 1], np = L.units[j - 1];
        g.dC[j].noalias() += dP * Z.middleRows(op, np).transpose();
        dZ.middleRows(op, np).noalias() += L.C[j].transpose() * dP;
      }
    }
    {
      // U = c1 S^T.
      const MatrixXd dUt = x * dZ.transpose();  // (dL/dU)^T, n x m
      g.dS.noalias() += w.c1 * dUt;
      g.dc1 += (L.S.array() * dUt.array()).sum();
      dx.noalias() += L.U.transpose() * dZ;
    }
    d = std::move(dx);
  }
  if (dx_out) *dx_out = d.leftCols(N);
}

BiLipNetParams DifferentiableBiLipNet::ParamGradient(const WeightGradient& grad, bool parallel) const {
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
    const MonLayer& layer = w.layer;
    const WeightGradient::Mon& g = grad.mon[k];
    MonLayerParams& o = out.mon[k];
    o.by = g.dby;
    for (int j = 0; j < L; ++j) o.b[j] = g.db.segment(layer.offsets[j], params_.units[j]);
    // ST_j = QT_j AT_j - QT_{j-1} BT_j,  C_j = 2 BT_j^T AT_{j-1}.
    MatrixXd dQ = MatrixXd::Zero(layer.QT.rows(), layer.QT.cols());
    std::vector<MatrixXd> dABT(L);
    for (int j = 0; j < L; ++j) dABT[j] = MatrixXd::Zero(layer.ABT[j].rows(), layer.ABT[j].cols());
    for (int j = 0; j < L; ++j) {
      const int nj = params_.units[j], off = layer.offsets[j];
      const MatrixXd& abt = layer.ABT[j];
      const auto AT = abt.topRows(nj);
      const auto QTj = layer.QT.middleCols(off, nj);
      const auto dSj = g.dS.middleCols(off, nj);
      dQ.middleCols(off, nj).noalias() += dSj * AT.transpose();
      dABT[j].topRows(nj).noalias() += QTj.transpose() * dSj;
      if (j > 0) {
        const int np = params_.units[j - 1], op = layer.offsets[j - 1];
        const auto BT = abt.bottomRows(np);
        const auto QTp = layer.QT.middleCols(op, np);
        const auto ATprev = layer.ABT[j - 1].topRows(np);
        dQ.middleCols(op, np).noalias() -= dSj * BT.transpose();
        dABT[j].bottomRows(np).noalias() -= QTp.transpose() * dSj;
        dABT[j].bottomRows(np).noalias() += 2.0 * ATprev * g.dC[j].transpose();
        dABT[j - 1].topRows(np).noalias() += 2.0 * BT * g.dC[j];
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
    if (layer.gam > 0) dgam = g.dc1 / w.c1 + g.dc2 / (4.0 * w.c2);
    const double dmu = g.dmu - dgam, dnu = dgam;
    o.logmu = o.logtau = o.lognu = 0;
    if (params_.variant == BiLipVariant::kLogMuLogTau) {
      // mu = e^logmu, nu = e^(logmu + logtau).
      o.logmu = dmu * layer.mu + dnu * layer.nu;
      o.logtau = dnu * layer.nu;
    } else {
      // nu = e^lognu, mu = nu / tau^(1/D).
      o.lognu = dnu * layer.nu + dmu * layer.mu;
    }
  };
  auto task = [&](int t) {
    if (t <= D)
      uni_task(t);
    else
      mon_task(t - D - 1);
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

std::vector<Eigen::Index> LogTauIndices(const BiLipNetParams& p) {
  DC_THROW_UNLESS(p.variant == BiLipVariant::kLogMuLogTau);
  std::vector<Eigen::Index> out;
  // The same walk as FlattenParams, remembering where each logtau lands.
  BiLipNetParams q = p;
  Eigen::Index at = 0;
  std::vector<const double*> targets;
  for (const auto& m : q.mon) targets.push_back(&m.logtau);
  VisitBlocks(q, [&](double* data, Eigen::Index size) {
    for (const double* t : targets)
      if (t == data) out.push_back(at);
    at += size;
  });
  return out;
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
