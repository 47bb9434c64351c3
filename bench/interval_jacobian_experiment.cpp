// Experiment (not a proof, not used by certify): could a branch-and-bound on
// interval Jacobians replace the exact linear-region enumeration of the local
// constants (issue 11: "coverage and the local constants at most as costly as
// the clearance proof")? A quadtree over the hull's box; on each box the map's
// values are pushed as affine forms with an error radius (chord relaxation
// where a unit's sign is open) and its Jacobian as mid +- radius matrices
// ([0, 1] hulls where a unit's derivative is open); a box is done for
// sup sigma_max once its bound is below the maximum a 64 x 64 grid samples,
// for inf sigma_min once above the sampled minimum. Plain double arithmetic:
// an optimistic version of what a sound one would give.
//   build/bench/diffeocert_interval_experiment MODEL [MAX_DEPTH]   (world box [-8, 8]^2, corridor normalisation)
// Shipped model (2026-12-15): depth 6 (25 cm boxes) 5,437 boxes in 0.21 s,
// 94.7% of the hull undecided; depth 8 (6 cm) 74,397 boxes in 1.8 s, 61.6%
// undecided; the exact enumeration does the whole hull in ~0.29 s.
#include <Eigen/Dense>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>

#include <diffeocert/src/bilipnet.h>

namespace {

using diffeocert::BiLipNet;
using diffeocert::MonLayer;
using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

// q = a + G d + [-e, e] per row, d in [-hw, hw]; the Jacobian wrt x in Tm +- Tr.
struct Forms {
  Vec a, e;
  Mat G, Tm, Tr;
};

Forms Linear(const Mat& W, const Forms& f, const Vec& bias) {
  const Mat aW = W.cwiseAbs();
  return {W * f.a + bias, aW * f.e, W * f.G, W * f.Tm, aW * f.Tr};
}

void Relu(Forms* f, int off, int n, const Eigen::Vector2d& hw) {
  for (int i = off; i < off + n; ++i) {
    const double r = std::abs(f->G(i, 0)) * hw(0) + std::abs(f->G(i, 1)) * hw(1) + f->e(i);
    const double lo = f->a(i) - r, hi = f->a(i) + r;
    if (lo >= 0) continue;
    if (hi <= 0) {
      f->a(i) = f->e(i) = 0;
      f->G.row(i).setZero();
      f->Tm.row(i).setZero();
      f->Tr.row(i).setZero();
      continue;
    }
    const double lam = hi / (hi - lo);  // chord: relu(q) in lam q + [0, -lam lo]
    f->a(i) = lam * f->a(i) - lam * lo / 2;
    f->G.row(i) *= lam;
    f->e(i) = lam * f->e(i) - lam * lo / 2;
    for (int c = 0; c < 2; ++c) {  // derivative in [0, 1] times T: the hull of {0, T}
      const double L = std::min(0.0, f->Tm(i, c) - f->Tr(i, c)), H = std::max(0.0, f->Tm(i, c) + f->Tr(i, c));
      f->Tm(i, c) = 0.5 * (L + H);
      f->Tr(i, c) = 0.5 * (H - L);
    }
  }
}

// (upper bound of sigma_max, lower bound of sigma_min) over the box c +- hw (model coordinates).
std::pair<double, double> BoxBounds(const BiLipNet& net, const Eigen::Vector2d& c, const Eigen::Vector2d& hw) {
  Forms f{c, Vec::Zero(2), Mat::Identity(2, 2), Mat::Identity(2, 2), Mat::Zero(2, 2)};
  for (int k = 0; k < net.depth(); ++k) {
    f = Linear(net.uni_layers()[k].R, f, net.uni_layers()[k].b);
    const MonLayer& L = net.mon_layers()[k];
    Forms h = Linear(L.U, f, L.b);
    for (size_t j = 0; j < L.units.size(); ++j) {
      const int off = L.offsets[j], nj = L.units[j];
      if (j > 0) {
        const int op = L.offsets[j - 1], np = L.units[j - 1];
        const Mat aC = L.C[j].cwiseAbs();
        h.a.segment(off, nj) += L.C[j] * h.a.segment(op, np);
        h.e.segment(off, nj) += aC * h.e.segment(op, np);
        h.G.middleRows(off, nj) += L.C[j] * h.G.middleRows(op, np);
        h.Tm.middleRows(off, nj) += L.C[j] * h.Tm.middleRows(op, np);
        h.Tr.middleRows(off, nj) += aC * h.Tr.middleRows(op, np);
      }
      Relu(&h, off, nj, hw);
    }
    Forms y = Linear(L.V, h, L.by);
    y.a += L.mu * f.a;
    y.e += L.mu * f.e;
    y.G += L.mu * f.G;
    y.Tm += L.mu * f.Tm;
    y.Tr += L.mu * f.Tr;
    f = y;
  }
  f = Linear(net.uni_layers()[net.depth()].R, f, net.uni_layers()[net.depth()].b);
  const Eigen::Vector2d s = Eigen::JacobiSVD<Mat>(f.Tm).singularValues();
  const double rad = f.Tr.norm();
  return {s(0) + rad, std::max(0.0, s(1) - rad)};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MODEL.safetensors [MAX_DEPTH]\n", argv[0]);
    return 64;
  }
  const std::unique_ptr<BiLipNet> net = BiLipNet::Load(argv[1]);
  const int max_depth = argc > 2 ? std::atoi(argv[2]) : 6;
  const double scale = 0.0625, offset = 0.5, half = 8;  // the corridor: world [-8, 8]^2
  double smax = 0, smin = 1e300;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      Eigen::VectorXd x(2);
      x << scale * half * ((i + 0.5) / 32 - 1) + offset, scale * half * ((j + 0.5) / 32 - 1) + offset;
      const Eigen::Vector2d s = Eigen::JacobiSVD<Mat>(net->Jacobian(x)).singularValues();
      smax = std::max(smax, s(0));
      smin = std::min(smin, s(1));
    }
  long boxes = 0;
  double undecided = 0;
  const auto start = std::chrono::steady_clock::now();
  std::function<void(Eigen::Vector2d, Eigen::Vector2d, int, bool, bool)> visit =
      [&](Eigen::Vector2d c, Eigen::Vector2d hw, int depth, bool need_max, bool need_min) {
        ++boxes;
        const auto [up, lo] = BoxBounds(*net, c, hw);
        need_max = need_max && up > smax;
        need_min = need_min && lo < smin;
        if (!need_max && !need_min) return;
        if (depth == max_depth) {
          undecided += 4 * hw(0) * hw(1) / (scale * scale);
          return;
        }
        for (int a = -1; a <= 1; a += 2)
          for (int b = -1; b <= 1; b += 2)
            visit(c + Eigen::Vector2d(a * hw(0) / 2, b * hw(1) / 2), hw / 2, depth + 1, need_max, need_min);
      };
  visit(Eigen::Vector2d(offset, offset), Eigen::Vector2d(scale * half, scale * half), 0, true, true);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "sampled sigma_max %.4g, sigma_min %.4g (model coordinates); depth %d: %ld boxes in %.2f s, %.1f%% of the "
      "box undecided\n",
      smax, smin, max_depth, boxes, seconds, 100 * undecided / (4 * half * half));
  return 0;
}
