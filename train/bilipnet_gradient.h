// A differentiable BiLipNet: the forward engine's own weights and layers
// (src/bilipnet.h: MakeUniLayer, ComposeMonLayer, ApplyUni, ApplyMon; the
// weights are bit-for-bit those of BiLipNet) with hand-written reverse mode
// through every step, the Cayley transforms, the (s/||F||) F rescalings and
// the exp() of the log-bounds included.
//
// Forward tangents: a batch may carry T blocks of tangent columns after its
// N primal columns ([x | t_1 | ... | t_T], each block n x N); the output
// then holds [g(x) | G(x) t_1 | ... | G(x) t_T] (tangents follow the primal's
// relu pattern, relu'(0) = 0). Backward takes dL/d(all output columns), so a
// loss on G(x) (e.g. on its singular values) is differentiated by reverse
// mode through the forward tangents. The relu pattern is piecewise constant,
// so tangent adjoints add nothing to dL/dx.
//
// Use per optimisation step:
//   DifferentiableBiLipNet net(params);        // Cayley maps etc., once per step
//   Tape tape; net.Forward(x, N, &y, &tape);   // x: n x N(1+T), points as columns
//   WeightGradient wg = net.ZeroWeightGradient();
//   net.Backward(tape, dL_dy, &wg);            // batched, no per-point loops
//   BiLipNetParams grad = net.ParamGradient(wg);  // once per step
// Backward only accumulates, so several batches (or threads, each with its
// own WeightGradient and Tape) can share one DifferentiableBiLipNet; the
// expensive chain rule through the Cayley maps runs once in ParamGradient.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/cayley.h>

namespace diffeocert::train {

// cayley((s/||F||) F) (src/cayley.h) together with its reverse mode.
struct CayleyMap {
  CayleyFactors<double> f;  // f.C is the result, F's shape
  double norm = 0;          // ||F||_F

  const Eigen::MatrixXd& C() const { return f.C; }
  // Requires ||F|| > 0.
  static CayleyMap Compute(const Eigen::MatrixXd& F, double s);
  // Given dL/dC, returns dL/dF (F's shape) and adds dL/ds to *ds.
  Eigen::MatrixXd Backward(const Eigen::MatrixXd& F, double s, const Eigen::MatrixXd& dC, double* ds) const;
};

struct MonWeights {
  MonLayer layer;             // the engine's weights (QT, ABT, S, C, U, V, b, by, mu, nu, gam)
  double c1 = 0, c2 = 0;      // U = c1 S^T, V = c2 S: c1 = sqrt(2 gam), c2 = sqrt(gam / 2)
  CayleyMap q;                // QT
  std::vector<CayleyMap> ab;  // ABT_j
};

struct UniWeights {
  UniLayer layer;  // R, b
  CayleyMap r;     // R
};

// Activations a batch leaves behind for Backward.
struct Tape {
  int primal = 0;                       // N: primal columns (the rest are tangents)
  std::vector<Eigen::MatrixXd> uni_in;  // input of uni_k
  std::vector<Eigen::MatrixXd> mon_in;  // input of mon_k
  std::vector<Eigen::MatrixXd> hidden;  // mon_k's hidden z (m x cols), stacked sublayers
  int cols() const { return uni_in.empty() ? 0 : static_cast<int>(uni_in[0].cols()); }
};

// dL/d(effective weights), accumulated over batches.
struct WeightGradient {
  struct Uni {
    Eigen::MatrixXd dR;
    Eigen::VectorXd db;
  };
  struct Mon {
    double dmu = 0, dc1 = 0, dc2 = 0;
    Eigen::VectorXd dby;
    Eigen::MatrixXd dS;               // n x m
    std::vector<Eigen::MatrixXd> dC;  // dC[j] (dC[0] empty)
    Eigen::VectorXd db;               // m
  };
  std::vector<Uni> uni;
  std::vector<Mon> mon;

  void SetZero();
  WeightGradient& operator+=(const WeightGradient& other);
};

class DifferentiableBiLipNet {
 public:
  // Computes all effective weights (one Cayley map per matrix). `parallel`
  // spreads the layers over TBB threads (results do not depend on it).
  explicit DifferentiableBiLipNet(const BiLipNetParams& params, bool parallel = false);

  const BiLipNetParams& params() const { return params_; }
  int dim() const { return params_.dim; }
  int depth() const { return params_.depth(); }

  // y = [g(x) | G(x) t_1 | ...] for in = [x | t_1 | ...] with N primal columns
  // (in.cols() a multiple of N). `tape` (optional) keeps what Backward needs.
  void Forward(const Eigen::MatrixXd& in, int N, Eigen::MatrixXd* y, Tape* tape = nullptr) const;
  // Primal only (N = in.cols()).
  void Forward(const Eigen::MatrixXd& x, Eigen::MatrixXd* y, Tape* tape = nullptr) const {
    Forward(x, static_cast<int>(x.cols()), y, tape);
  }
  Eigen::MatrixXd Evaluate(const Eigen::MatrixXd& x) const;
  // g(x) and the Jacobians: jacobian is (n*n) x N, column-major per point
  // (dg/dx_1 in rows 0..n-1, dg/dx_2 next), as DiffeoMap::EvaluateWithJacobian.
  void EvaluateWithJacobian(const Eigen::MatrixXd& x, Eigen::MatrixXd* y, Eigen::MatrixXd* jacobian) const;

  WeightGradient ZeroWeightGradient() const;
  // Adds dL/d(weights) for the batch on `tape` to *grad, given dy = dL/dy for
  // every output column. If dx is not null it receives dL/dx of the primal
  // columns (n x N).
  void Backward(const Tape& tape, const Eigen::MatrixXd& dy, WeightGradient* grad, Eigen::MatrixXd* dx = nullptr) const;
  // Chain rule from the weights to the raw parameters; the result has the
  // same layout as params() (every field holds dL/d(that field)).
  BiLipNetParams ParamGradient(const WeightGradient& grad, bool parallel = false) const;

  const std::vector<UniWeights>& uni_weights() const { return uni_; }
  const std::vector<MonWeights>& mon_weights() const { return mon_; }

 private:
  BiLipNetParams params_;
  std::vector<UniWeights> uni_;
  std::vector<MonWeights> mon_;
};

// Flat views of all raw parameters in a fixed order (uni_0..uni_D, then
// mon_0..mon_{D-1}; inside a layer as BiLipNetParams::ParameterCount counts
// them). Used by the optimiser.
Eigen::VectorXd FlattenParams(const BiLipNetParams& p);
// Writes `flat` into p (which fixes the shapes). Requires the right size.
void UnflattenParams(const Eigen::VectorXd& flat, BiLipNetParams* p);
// Index of mon_k's logtau in the flat vector (variant kLogMuLogTau), for the
// optimiser's structural kappa cap.
std::vector<Eigen::Index> LogTauIndices(const BiLipNetParams& p);
// Structural bounds mu_g = prod mu_k and nu_g = prod nu_k.
double StructuralMu(const BiLipNetParams& p);
double StructuralNu(const BiLipNetParams& p);

}  // namespace diffeocert::train
