#include <diffeocert/src/bilipnet.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>

#include <diffeocert/src/accurate_product.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/eigen_blocking.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/fixed_order_product.h>

namespace diffeocert {

namespace {

// [x | e_0 ... | e_{T-1} ...]: N primal columns followed by T blocks of N
// tangent columns, block c seeded with the unit vector e_c (T = 0: x alone).
Eigen::MatrixXd WithUnitTangents(const Eigen::MatrixXd& x, int T) {
  const Eigen::Index N = x.cols();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(x.rows(), N * (1 + T));
  a.leftCols(N) = x;
  for (int c = 0; c < T; ++c) a.row(c).segment(N * (1 + c), N).setOnes();
  return a;
}

// Points per work item: large enough for efficient matrix products, small
// enough that a chunk's hidden activations (m x 3*chunk) stay in cache. The
// loops split with simple_partitioner (midpoints, down to this grain), so the
// chunks depend on the batch size alone: a product over a chunk rounds with
// the chunk's width, and the default partitioner's chunks follow the
// scheduler (eval's Jacobians differed between runs in the last bit).
constexpr int kChunk = 256;
// Points per range of the warm Newton (InverseFrom): its results do not depend
// on the ranges, so they are small enough that a ring of 64 points keeps two
// threads busy.
constexpr int kWarmGrain = 32;
}  // namespace

UniLayer MakeUniLayer(const UniLayerParams& p) {
  UniLayer u;
  u.R = ScaledCayley<double>(p.W, p.a);
  u.b = p.b;
  return u;
}

MonLayer MakeMonLayer(const MonLayerParams& p, const std::vector<int>& units, double mu, double nu) {
  // The layer's Cayley transforms are independent: tasks of ~1 ms each, so
  // that threads share the work evenly (a whole layer is ~3 ms, a uni layer
  // almost nothing).
  const int J = static_cast<int>(units.size());
  std::vector<Eigen::MatrixXd> ABT(units.size());
  Eigen::MatrixXd QT;
  tbb::parallel_for(0, J + 1, [&](int j) {
    if (j < J)
      ABT[j] = ScaledCayley<double>(p.Fab[j], p.fab[j]);
    else
      QT = ScaledCayley<double>(p.Fq, p.fq);
  });
  return ComposeMonLayer(p, units, mu, nu, std::move(QT), std::move(ABT));
}

MonLayer ComposeMonLayer(const MonLayerParams& p, const std::vector<int>& units, double mu, double nu,
                         Eigen::MatrixXd QT_in, std::vector<Eigen::MatrixXd> ABT_in) {
  DC_THROW_UNLESS(ABT_in.size() == units.size());
  MonLayer L;
  L.mu = mu;
  L.nu = nu;
  L.gam = nu - mu;
  L.units = units;
  const int n = static_cast<int>(p.by.size());
  int m = 0;
  for (int u : units) {
    L.offsets.push_back(m);
    m += u;
  }
  DC_THROW_UNLESS(QT_in.rows() == n && QT_in.cols() == m);
  L.by = p.by;
  L.QT = std::move(QT_in);  // n x m
  L.ABT = std::move(ABT_in);
  const Eigen::MatrixXd& QT = L.QT;
  L.S.resize(n, m);
  L.b.resize(m);
  L.C.resize(units.size());
  for (size_t j = 0; j < units.size(); ++j) {
    const int nj = units[j], off = L.offsets[j];
    const Eigen::MatrixXd& ABT = L.ABT[j];
    const auto AT = ABT.topRows(nj);
    // S = Q^T A^T - Q^T B^T (2 x m, a few hundred thousand flops): products
    // with error-free split GEMMs, so each entry is within about one rounding
    // of the exact product of the factors, which keeps the certificates'
    // weight-rounding bounds of U and V small (verify/).
    const AccurateMatrix QA = AccurateProduct(QT.middleCols(off, nj), AT);
    Eigen::MatrixXd ST = QA.hi;
    Eigen::MatrixXd ST_lo = QA.lo;
    if (j > 0) {
      const auto BT = ABT.bottomRows(ABT.rows() - nj);
      const AccurateMatrix QB = AccurateProduct(QT.middleCols(L.offsets[j - 1], units[j - 1]), BT);
      ST -= QB.hi;
      ST_lo -= QB.lo;
      // C = 2 B A_prev^T (nj x nj_prev, the bulk of the layer's flops): one
      // plain GEMM, not the error-free split's three. Its rounding (a few
      // units in the last place per entry) is what verify/ measures against
      // the near-exact product of the same factors (BoundWeightErrors), and
      // stays below the Cayley factors' own propagated error there.
      // The fixed-order kernel: the CPU's widest vectors, the same bits on every CPU.
      const Eigen::MatrixXd B = BT.transpose();
      L.C[j].resize(nj, units[j - 1]);
      FixedOrderProduct(B, L.ABT[j - 1].topRows(units[j - 1]), L.C[j]);
      L.C[j] *= 2.0;  // exact: a power of two
    }
    ST += ST_lo;
    L.S.middleCols(off, nj) = ST;
    L.b.segment(off, nj) = p.b[j];
  }
  L.U = std::sqrt(2.0 * L.gam) * L.S.transpose();
  L.V = std::sqrt(L.gam / 2.0) * L.S;
  return L;
}

BiLipNet::BiLipNet(BiLipNetParams params) : params_(std::move(params)) {
  PinEigenBlocking();  // the weights and every later product: the same bits on every CPU
  DC_THROW_UNLESS(params_.dim >= 1);
  DC_THROW_UNLESS(params_.uni.size() == params_.mon.size() + 1);
  bounds_.mu = 1.0;
  bounds_.nu = 1.0;
  // Layers are independent: their Cayley transforms and products in parallel.
  const int depth = params_.depth();
  uni_.resize(params_.uni.size());
  mon_.resize(static_cast<size_t>(depth));
  // The mon layers (all of the work; each splits into tasks of its own) first.
  tbb::parallel_for(0, 2 * depth + 1, [&](int i) {
    if (i < depth) {
      mon_[i] = MakeMonLayer(params_.mon[i], params_.units, params_.LayerMu(i), params_.LayerNu(i));
    } else {
      const int k = i - depth;
      uni_[k] = MakeUniLayer(params_.uni[k]);
    }
  });
  for (int k = 0; k < depth; ++k) {
    bounds_.mu *= params_.LayerMu(k);
    bounds_.nu *= params_.LayerNu(k);
  }
}

std::unique_ptr<BiLipNet> BiLipNet::Load(const std::string& path) {
  // The file's tensors (a double copy of every parameter) are freed before
  // the effective weights are made, not kept until the end of the expression.
  BiLipNetParams params = BiLipNetParams::FromTensorFile(
      ReadSafetensors(path, [&](const std::string& name) { BiLipNetParams::CheckTensorName(name, path); }), path);
  return std::make_unique<BiLipNet>(std::move(params));
}

void BiLipNet::ApplyUni(const UniLayer& layer, const Eigen::MatrixXd& in, int N, Eigen::MatrixXd* out) {
  out->resize(layer.R.rows(), in.cols());
  FixedOrderProduct(layer.R, in, *out);
  out->leftCols(N).colwise() += layer.b;
}

void BiLipNet::ApplyMon(const MonLayer& L, const Eigen::MatrixXd& in, int N, Eigen::MatrixXd* out,
                        Eigen::MatrixXd* hidden) {
  const Eigen::Index cols = in.cols();
  const int T = static_cast<int>(cols / N) - 1;
  Eigen::MatrixXd Z(L.hidden(), cols);
  // The products on the fixed-order kernels: the widest vectors, the same
  // bits on every CPU and at every batch width (src/fixed_order_product.h).
  FixedOrderProduct(L.U, in, Z);
  Z.leftCols(N).colwise() += L.b;
  for (size_t j = 0; j < L.units.size(); ++j) {
    const int off = L.offsets[j], nj = L.units[j];
    auto P = Z.middleRows(off, nj);
    if (j > 0) FixedOrderProduct(L.C[j], Z.middleRows(L.offsets[j - 1], L.units[j - 1]), P, ProductUpdate::kAdd);
    // Tangents take the primal's pattern (relu'(0) = 0, as the reference).
    for (int t = 1; t <= T; ++t)
      P.middleCols(t * N, N) = (P.leftCols(N).array() > 0).select(P.middleCols(t * N, N), 0.0);
    P.leftCols(N) = P.leftCols(N).cwiseMax(0.0);
  }
  *out = L.mu * in;
  FixedOrderProduct(L.V, Z, *out, ProductUpdate::kAdd);
  out->leftCols(N).colwise() += L.by;
  if (hidden) *hidden = std::move(Z);
}

int BiLipNet::pattern_words() const {
  int words = 0;
  for (const MonLayer& L : mon_) words += (L.hidden() + 63) / 64;
  return words;
}

void BiLipNet::EvaluateChunk(const PointBatch& x, int tangents, PointBatch* y, Eigen::MatrixXd* jacobian,
                             ReluPattern* pattern) const {
  const int n = dim();
  const int N = static_cast<int>(x.cols());
  Eigen::MatrixXd a = WithUnitTangents(x, tangents), b, hidden;
  if (pattern) pattern->setZero(pattern_words(), N);
  int word = 0;
  for (int k = 0; k < depth(); ++k) {
    ApplyUni(uni_[k], a, N, &b);
    ApplyMon(mon_[k], b, N, &a, pattern ? &hidden : nullptr);
    if (!pattern) continue;
    // z = relu(p) > 0 exactly where p > 0: the mask the tangents took.
    const Eigen::Index m = hidden.rows();
    for (Eigen::Index i = 0; i < N; ++i)
      for (Eigen::Index h = 0; h < m; ++h)
        if (hidden(h, i) > 0) (*pattern)(word + h / 64, i) |= uint64_t{1} << (h % 64);
    word += static_cast<int>((m + 63) / 64);
  }
  ApplyUni(uni_[depth()], a, N, &b);
  *y = b.leftCols(N);
  if (jacobian) {
    jacobian->resize(n * n, N);
    for (int c = 0; c < tangents; ++c)
      jacobian->middleRows(n * c, n) = b.middleCols(static_cast<Eigen::Index>(N) * (1 + c), N);
  }
}

void BiLipNet::Evaluate(const PointBatch& x, PointBatch* y) const {
  DC_THROW_UNLESS(x.rows() == dim());
  y->resize(dim(), x.cols());
  const Eigen::Index N = x.cols();
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, N, kChunk),
      [&](const auto& r) {
        PointBatch out;
        EvaluateChunk(x.middleCols(r.begin(), r.size()), 0, &out, nullptr);
        y->middleCols(r.begin(), r.size()) = out;
      },
      tbb::simple_partitioner());
}

void BiLipNet::EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* jacobian) const {
  DC_THROW_UNLESS(x.rows() == dim());
  const int n = dim();
  y->resize(n, x.cols());
  jacobian->resize(n * n, x.cols());
  const Eigen::Index N = x.cols();
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, N, kChunk),
      [&](const auto& r) {
        PointBatch out;
        Eigen::MatrixXd J;
        EvaluateChunk(x.middleCols(r.begin(), r.size()), n, &out, &J);
        y->middleCols(r.begin(), r.size()) = out;
        jacobian->middleCols(r.begin(), r.size()) = J;
      },
      tbb::simple_partitioner());
}

namespace {

// Damped Newton on F(x) = f(x) - target, batched over columns. f returns values
// and Jacobians of the given columns. On a piecewise-affine f, once x sits in
// the solution's linear region one full step lands on the solution (to
// rounding): the "exact finish on the active relu pattern".
// f(x, values, jacobians): jacobians may be null (values only).
// `pattern` (may be null; only asked for when NewtonOutputs wants the Jacobian
// at the solution): an exact signature of the Jacobian at each column (equal
// signatures, equal Jacobians to the bit).
using BatchFunction =
    std::function<void(const Eigen::MatrixXd& x, Eigen::MatrixXd* f, Eigen::MatrixXd* J, ReluPattern* pattern)>;

struct NewtonResult {
  int64_t iterations = 0;  // summed over points
  int64_t unconverged = 0;
};

// Optional per-column outputs of NewtonPolish.
struct NewtonOutputs {
  std::vector<char>* converged = nullptr;            // the residual met the tolerance
  std::vector<double>* relative_residual = nullptr;  // final |f(x) - target| / max(1, |target|)
  // f and its Jacobian at the starting points (the first iteration's evaluation).
  Eigen::MatrixXd* start_values = nullptr;
  Eigen::MatrixXd* start_jacobian = nullptr;
  // f at the returned points of converged columns, and the Jacobian there
  // where it is known without another evaluation (solution_jacobian_known):
  // the point was evaluated with its Jacobian, or its accepted step kept the
  // signature of the point where the Jacobian was evaluated.
  Eigen::MatrixXd* solution_values = nullptr;
  Eigen::MatrixXd* solution_jacobian = nullptr;
  std::vector<char>* solution_jacobian_known = nullptr;
};

NewtonResult NewtonPolish(const BatchFunction& f, const Eigen::MatrixXd& target, int max_iterations, double tolerance,
                          Eigen::MatrixXd* x, const NewtonOutputs& out = {}) {
  const int n = static_cast<int>(x->rows());
  NewtonResult result;
  if (out.converged) out.converged->assign(x->cols(), 1);
  const bool solution = out.solution_values && out.solution_jacobian && out.solution_jacobian_known;
  if (solution) {
    out.solution_values->resize(n, x->cols());
    out.solution_jacobian->resize(static_cast<Eigen::Index>(n) * n, x->cols());
    out.solution_jacobian_known->assign(x->cols(), 0);
  }
  std::vector<double> rel(x->cols(), 0.0);
  std::vector<int> active(x->cols());
  for (int i = 0; i < static_cast<int>(active.size()); ++i) active[i] = i;
  Eigen::MatrixXd xa, fa, Ja, trial, ftrial, step;
  ReluPattern pattern_a, pattern_trial;
  Eigen::VectorXd residual, scale;
  for (int it = 0; it < max_iterations && !active.empty(); ++it) {
    const int A = static_cast<int>(active.size());
    xa.resize(n, A);
    for (int i = 0; i < A; ++i) xa.col(i) = x->col(active[i]);
    f(xa, &fa, &Ja, solution ? &pattern_a : nullptr);
    if (it == 0) {
      if (out.start_values) *out.start_values = fa;
      if (out.start_jacobian) *out.start_jacobian = Ja;
    }
    if (solution)
      for (int i = 0; i < A; ++i) {
        // Kept for the columns that stop here (values before the target is subtracted).
        out.solution_values->col(active[i]) = fa.col(i);
        out.solution_jacobian->col(active[i]) = Ja.col(i);
        (*out.solution_jacobian_known)[active[i]] = 1;
      }
    residual.resize(A);
    scale.resize(A);
    step.resize(n, A);
    std::vector<int> still;
    std::vector<int> slot;  // position in the batch of each still-active point
    for (int i = 0; i < A; ++i) {
      fa.col(i) -= target.col(active[i]);
      residual(i) = fa.col(i).norm();
      scale(i) = std::max(1.0, target.col(active[i]).norm());
      rel[active[i]] = residual(i) / scale(i);
      if (residual(i) <= tolerance * scale(i)) continue;
      const Eigen::Map<const Eigen::MatrixXd> J(Ja.col(i).data(), n, n);
      step.col(i) = -J.partialPivLu().solve(fa.col(i));
      still.push_back(active[i]);
      slot.push_back(i);
    }
    result.iterations += static_cast<int64_t>(still.size());
    if (still.empty()) {
      active.clear();
      break;
    }
    // Backtracking on |F|: the Newton direction always descends |F|^2.
    std::vector<int> pending(still.size());
    for (size_t i = 0; i < still.size(); ++i) pending[i] = static_cast<int>(i);
    double t = 1.0;
    std::vector<int> next_active;
    for (int halving = 0; halving < 30 && !pending.empty(); ++halving, t *= 0.5) {
      trial.resize(n, static_cast<Eigen::Index>(pending.size()));
      for (size_t p = 0; p < pending.size(); ++p)
        trial.col(p) = xa.col(slot[pending[p]]) + t * step.col(slot[pending[p]]);
      f(trial, &ftrial, nullptr, solution ? &pattern_trial : nullptr);
      std::vector<int> retry;
      for (size_t p = 0; p < pending.size(); ++p) {
        const int s = slot[pending[p]];
        const double r = (ftrial.col(p) - target.col(still[pending[p]])).norm();
        if (r < (1.0 - 1e-4 * t) * residual(s) || r <= tolerance * scale(s)) {
          x->col(still[pending[p]]) = trial.col(p);
          rel[still[pending[p]]] = r / scale(s);
          if (solution) {
            // Same pattern as the point of this iteration's Jacobian: the same Jacobian.
            out.solution_values->col(still[pending[p]]) = ftrial.col(p);
            (*out.solution_jacobian_known)[still[pending[p]]] = pattern_trial.col(p) == pattern_a.col(s);
          }
          // Converged points need no further Jacobian evaluation.
          if (r > tolerance * scale(s)) next_active.push_back(still[pending[p]]);
        } else {
          retry.push_back(pending[p]);
        }
      }
      pending.swap(retry);
    }
    // Points that found no descent are at the limit of double precision.
    result.unconverged += static_cast<int64_t>(pending.size());
    if (out.converged)
      for (int p : pending) (*out.converged)[still[p]] = 0;
    std::sort(next_active.begin(), next_active.end());
    active.swap(next_active);
  }
  result.unconverged += static_cast<int64_t>(active.size());
  if (out.converged)
    for (int i : active) (*out.converged)[i] = 0;
  if (out.relative_residual) *out.relative_residual = std::move(rel);
  return result;
}

}  // namespace

void BiLipNet::InvertMonLayer(const MonLayer& L, const Eigen::MatrixXd& y, const InverseOptions& options,
                              Eigen::MatrixXd* x, InverseStats* stats) const {
  const Eigen::Index N = y.cols();
  const int m = L.hidden();
  // Davis-Yin splitting on the hidden state (the BiLipNet paper's solver):
  // find z = relu(C z + bz - (gam/mu) S^T S z), then x = (y - by - V z) / mu.
  Eigen::MatrixXd yc = y.colwise() - L.by;
  Eigen::MatrixXd bz = (L.U * yc) / L.mu;
  bz.colwise() += L.b;
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(m, N), zh(m, N), rhs(m, N), zk(m, N);
  const double alpha = L.mu / L.gam;
  const double au = 1.0 / (1.0 + alpha), av = alpha / (1.0 + alpha);
  const double c = L.gam / L.mu;
  for (int it = 0; it < options.splitting_iterations; ++it) {
    zh = u.cwiseMax(0.0);
    rhs = av * (bz - c * (L.S.transpose() * (L.S * zh))) + au * (2.0 * zh - u);
    for (size_t j = 0; j < L.units.size(); ++j) {
      auto zj = zk.middleRows(L.offsets[j], L.units[j]);
      zj = rhs.middleRows(L.offsets[j], L.units[j]);
      if (j > 0) zj.noalias() += av * L.C[j] * zk.middleRows(L.offsets[j - 1], L.units[j - 1]);
    }
    u += zk - zh;
  }
  if (options.splitting_iterations > 0) {
    *x = (yc - L.V * zk) / L.mu;
  } else {
    *x = yc / L.mu;
  }
  const int n = dim();
  BatchFunction layer_fn = [&](const Eigen::MatrixXd& xa, Eigen::MatrixXd* f, Eigen::MatrixXd* J, ReluPattern*) {
    const int A = static_cast<int>(xa.cols());
    Eigen::MatrixXd out;
    ApplyMon(L, WithUnitTangents(xa, J ? n : 0), A, &out);
    *f = out.leftCols(A);
    if (!J) return;
    J->resize(n * n, A);
    for (int cc = 0; cc < n; ++cc)
      J->middleRows(n * cc, n) = out.middleCols(static_cast<Eigen::Index>(A) * (1 + cc), A);
  };
  // Each layer is solved to near machine precision; the end-to-end residual
  // is checked (and polished) on the whole map afterwards.
  const NewtonResult r = NewtonPolish(layer_fn, y, options.newton_iterations, 1e-15, x);
  if (stats) {
    stats->splitting_iterations += static_cast<int64_t>(options.splitting_iterations) * N;
    stats->mean_newton_iterations += static_cast<double>(r.iterations);  // summed; normalised later
  }
}

PointBatch BiLipNet::InverseChunk(const PointBatch& z, const InverseOptions& options, InverseStats* stats) const {
  Eigen::MatrixXd x = z, y;
  for (int k = depth(); k >= 0; --k) {
    y = uni_[k].R.transpose() * (x.colwise() - uni_[k].b);
    if (k == 0) {
      x = y;
      break;
    }
    InvertMonLayer(mon_[k - 1], y, options, &x, stats);
  }
  // End-to-end check on g itself; polish (Newton on g) only the points that need it.
  const int n = dim();
  PointBatch gx;
  EvaluateChunk(x, 0, &gx, nullptr);
  std::vector<int> bad;
  for (Eigen::Index i = 0; i < z.cols(); ++i)
    // !(<=): a NaN residual is not converged either.
    if (!((gx.col(i) - z.col(i)).norm() <= options.tolerance * std::max(1.0, z.col(i).norm())))
      bad.push_back(static_cast<int>(i));
  if (!bad.empty()) {
    Eigen::MatrixXd xb(n, static_cast<Eigen::Index>(bad.size())), zb(n, static_cast<Eigen::Index>(bad.size()));
    for (size_t i = 0; i < bad.size(); ++i) {
      xb.col(i) = x.col(bad[i]);
      zb.col(i) = z.col(bad[i]);
    }
    BatchFunction g_fn = [&](const Eigen::MatrixXd& xa, Eigen::MatrixXd* f, Eigen::MatrixXd* J, ReluPattern*) {
      EvaluateChunk(xa, J ? n : 0, f, J);
    };
    const NewtonResult r = NewtonPolish(g_fn, zb, options.newton_iterations, options.tolerance, &xb);
    if (stats) stats->unconverged += r.unconverged;
    PointBatch gb;
    EvaluateChunk(xb, 0, &gb, nullptr);
    for (size_t i = 0; i < bad.size(); ++i) {
      x.col(bad[i]) = xb.col(i);
      gx.col(bad[i]) = gb.col(i);
    }
  }
  if (stats) stats->max_relative_residual = std::max(stats->max_relative_residual, MaxRelativeResidual(gx, z));
  return x;
}

PointBatch BiLipNet::Inverse(const PointBatch& z, const InverseOptions& options, InverseStats* stats) const {
  DC_THROW_UNLESS(z.rows() == dim());
  const auto start = std::chrono::steady_clock::now();
  PointBatch x(dim(), z.cols());
  std::mutex mutex;
  InverseStats total;
  const Eigen::Index N = z.cols();
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, N, kChunk),
      [&](const auto& r) {
        InverseStats local;
        x.middleCols(r.begin(), r.size()) = InverseChunk(z.middleCols(r.begin(), r.size()), options, &local);
        std::lock_guard<std::mutex> lock(mutex);
        total.splitting_iterations += local.splitting_iterations;
        total.mean_newton_iterations += local.mean_newton_iterations;
        total.unconverged += local.unconverged;
        total.max_relative_residual = std::max(total.max_relative_residual, local.max_relative_residual);
      },
      tbb::simple_partitioner());
  if (stats) {
    *stats = total;
    stats->points = N;
    if (N > 0 && depth() > 0) {
      stats->splitting_iterations = total.splitting_iterations / N;
      stats->mean_newton_iterations = total.mean_newton_iterations / (static_cast<double>(N) * depth());
    }
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return x;
}

// Per column of the whole batch: what the warm Newton leaves (WarmNewtonRange
// writes its columns only, so ranges run in parallel).
struct BiLipNet::WarmNewton {
  PointBatch x;
  std::vector<char> converged;
  std::vector<double> residual;
  StartEvaluation* at_start = nullptr;     // g and G at the starts, if asked for
  PointEvaluation* at_solution = nullptr;  // g and G at the solutions, if asked for
  std::vector<char> solution_jacobian_known;
  std::atomic<int64_t> iterations{0};  // Newton steps, summed over points
};

void BiLipNet::WarmNewtonRange(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options,
                               Eigen::Index begin, Eigen::Index size, WarmNewton* out) const {
  const int n = dim();
  Eigen::MatrixXd x = x_start.middleCols(begin, size);
  BatchFunction g_fn = [&](const Eigen::MatrixXd& xa, Eigen::MatrixXd* f, Eigen::MatrixXd* J, ReluPattern* pattern) {
    EvaluateChunk(xa, J ? n : 0, f, J, pattern);
  };
  std::vector<char> converged, known;
  std::vector<double> residual;
  Eigen::MatrixXd start_value, start_jacobian, solution_value, solution_jacobian;
  NewtonOutputs o{&converged, &residual, out->at_start ? &start_value : nullptr,
                  out->at_start ? &start_jacobian : nullptr};
  if (out->at_solution) {
    o.solution_values = &solution_value;
    o.solution_jacobian = &solution_jacobian;
    o.solution_jacobian_known = &known;
  }
  const NewtonResult r =
      NewtonPolish(g_fn, z.middleCols(begin, size), options.warm_start_iterations, options.tolerance, &x, o);
  out->x.middleCols(begin, size) = x;
  if (out->at_start) {
    out->at_start->value.middleCols(begin, size) = start_value;
    out->at_start->jacobian.middleCols(begin, size) = start_jacobian;
  }
  if (out->at_solution) {
    out->at_solution->value.middleCols(begin, size) = solution_value;
    out->at_solution->jacobian.middleCols(begin, size) = solution_jacobian;
  }
  for (Eigen::Index i = 0; i < size; ++i) {
    out->converged[begin + i] = converged[i];
    out->residual[begin + i] = residual[i];
    if (out->at_solution) out->solution_jacobian_known[begin + i] = converged[i] && known[i];
  }
  out->iterations += r.iterations;
}

PointBatch BiLipNet::InverseFrom(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options,
                                 InverseStats* stats, StartEvaluation* at_start, PointEvaluation* at_solution) const {
  DC_THROW_UNLESS(z.rows() == dim() && x_start.rows() == dim() && x_start.cols() == z.cols());
  DC_THROW_UNLESS(options.warm_start_iterations >= 1);
  const auto start = std::chrono::steady_clock::now();
  const int n = dim();
  const Eigen::Index N = z.cols();
  WarmNewton w;
  w.x.resize(n, N);
  w.converged.assign(N, 0);
  w.residual.assign(N, 0.0);
  w.at_start = at_start;
  w.at_solution = at_solution;
  for (PointEvaluation* e : {at_start, at_solution})
    if (e) {
      e->value.resize(n, N);
      e->jacobian.resize(static_cast<Eigen::Index>(n) * n, N);
    }
  if (at_solution) w.solution_jacobian_known.assign(N, 0);
  // 1. The warm Newton, column by column (each column's arithmetic is its
  // own: fixed-order products, a 2 x 2 solve), so in ranges of kWarmGrain
  // whatever the batch: small batches use every thread too.
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, N, kWarmGrain),
      [&](const auto& r) {
        for (Eigen::Index b = r.begin(); b < r.end(); b += kWarmGrain)
          WarmNewtonRange(z, x_start, options, b, std::min<Eigen::Index>(kWarmGrain, r.end() - b), &w);
      },
      tbb::simple_partitioner());
  // 2. The cold inverse of the points that did not converge, batched by
  // chunks of kChunk as before (its products round with the batch's width).
  std::mutex mutex;
  InverseStats total;
  total.mean_newton_iterations = static_cast<double>(w.iterations.load());
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, N, kChunk),
      [&](const auto& r) {
        InverseStats local;
        std::vector<int> cold;
        for (Eigen::Index i = r.begin(); i < r.end(); ++i) {
          if (!w.converged[i]) {
            cold.push_back(static_cast<int>(i));
          } else {
            // Newton's own residual test of the accepted point: no re-evaluation.
            local.max_relative_residual = std::max(local.max_relative_residual, w.residual[i]);
          }
        }
        if (!cold.empty()) {
          PointBatch zc(n, static_cast<Eigen::Index>(cold.size()));
          for (size_t i = 0; i < cold.size(); ++i) zc.col(i) = z.col(cold[i]);
          InverseStats cs;
          const PointBatch xc = InverseChunk(zc, options, &cs);
          for (size_t i = 0; i < cold.size(); ++i) w.x.col(cold[i]) = xc.col(i);
          local.unconverged += cs.unconverged;
          local.cold_fallbacks += static_cast<int64_t>(cold.size());
          local.splitting_iterations += cs.splitting_iterations;
          local.max_relative_residual = std::max(local.max_relative_residual, cs.max_relative_residual);
        }
        if (at_solution) {
          // G where the Newton did not leave it known (the cold points, a step into another region).
          std::vector<int> unknown;
          for (Eigen::Index i = r.begin(); i < r.end(); ++i)
            if (!w.solution_jacobian_known[i]) unknown.push_back(static_cast<int>(i));
          if (!unknown.empty()) {
            PointBatch xu(n, static_cast<Eigen::Index>(unknown.size())), yu;
            Eigen::MatrixXd Ju;
            for (size_t i = 0; i < unknown.size(); ++i) xu.col(i) = w.x.col(unknown[i]);
            EvaluateChunk(xu, n, &yu, &Ju);
            for (size_t i = 0; i < unknown.size(); ++i) {
              at_solution->value.col(unknown[i]) = yu.col(i);
              at_solution->jacobian.col(unknown[i]) = Ju.col(i);
            }
          }
        }
        std::lock_guard<std::mutex> lock(mutex);
        total.unconverged += local.unconverged;
        total.cold_fallbacks += local.cold_fallbacks;
        total.splitting_iterations += local.splitting_iterations;
        total.max_relative_residual = std::max(total.max_relative_residual, local.max_relative_residual);
      },
      tbb::simple_partitioner());
  if (stats) {
    *stats = total;
    stats->points = N;
    if (N > 0) stats->mean_newton_iterations = total.mean_newton_iterations / static_cast<double>(N);
    stats->splitting_iterations = N > 0 ? total.splitting_iterations / N : 0;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return w.x;
}

}  // namespace diffeocert
