// A differentiable BiLipNet: the forward pass of g over the RAW parameters
// (exactly the map of ../shared/docs/bilipnet-reference.md, relu activation)
// with hand-written reverse mode through every step, the Cayley transforms,
// the (s/||F||) F rescalings and the exp() of the log-bounds included.
//
// Use per optimisation step:
//   DifferentiableBiLipNet net(params);        // Cayley maps etc., once per step
//   Tape tape; net.Forward(x, &y, &tape);      // x: n x N, points as columns
//   WeightGradient wg = net.ZeroWeightGradient();
//   net.Backward(tape, dL_dy, &wg);            // batched, no per-point loops
//   BiLipNetParams grad = net.ParamGradient(wg);  // once per step
// Backward only accumulates, so several batches (or threads, each with its
// own WeightGradient and Tape) can share one DifferentiableBiLipNet; the
// expensive chain rule through the Cayley maps runs once in ParamGradient.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/bilipnet_params.h"

namespace diffeocert::train {

// cayley((s/||F||) F) together with what its reverse mode needs.
struct CayleyMap {
  Eigen::MatrixXd C;   // result, F's shape, orthonormal columns (or rows if wide)
  // Internal, in the "tall" orientation (F transposed when F is wide):
  bool transposed = false;
  double norm = 0;     // ||F||_F
  Eigen::MatrixXd Zi;  // inv(I + Z), k x k
  Eigen::MatrixXd H;   // lower block of the rescaled tall matrix

  // Requires ||F|| > 0.
  static CayleyMap Compute(const Eigen::MatrixXd& F, double s);
  // Given dL/dC, returns dL/dF (F's shape) and adds dL/ds to *ds.
  Eigen::MatrixXd Backward(const Eigen::MatrixXd& F, double s, const Eigen::MatrixXd& dC,
                           double* ds) const;
};

// Explicit weights of one monotone layer (column convention, x is n x N):
//   y   = mu x + by
//   z_j = relu(2 M_j z_{j-1} + c1 S_j^T x + b_j),   M_j = BT_j^T AT_{j-1}
//   y  += c2 S_j z_j,   c1 = sqrt(2 gam), c2 = sqrt(gam / 2), gam = nu - mu.
struct MonWeights {
  double mu = 0, nu = 0, gam = 0, c1 = 0, c2 = 0;
  CayleyMap q;                    // QT = cayley(fq Fq / ||Fq||), n x sum(units)
  std::vector<CayleyMap> ab;      // ABT_j
  std::vector<Eigen::MatrixXd> S;  // S_j = ST_j (n x n_j)
  std::vector<Eigen::MatrixXd> M;  // M_j (n_j x n_{j-1}); empty for j = 0
  std::vector<int> offset;        // column offset of block j in QT
};

struct UniWeights {
  CayleyMap r;  // R = r.C (n x n); y = R x + b
};

// Activations a batch leaves behind for Backward.
struct Tape {
  std::vector<Eigen::MatrixXd> uni_in;          // input of uni_k
  std::vector<Eigen::MatrixXd> mon_in;          // input of mon_k
  std::vector<std::vector<Eigen::MatrixXd>> z;  // z[k][j] (n_j x N), relu outputs
  int cols() const { return uni_in.empty() ? 0 : static_cast<int>(uni_in[0].cols()); }
};

// dL/d(explicit weights), accumulated over batches.
struct WeightGradient {
  struct Uni {
    Eigen::MatrixXd dR;
    Eigen::VectorXd db;
  };
  struct Mon {
    double dmu = 0, dc1 = 0, dc2 = 0;
    Eigen::VectorXd dby;
    std::vector<Eigen::MatrixXd> dS, dM;
    std::vector<Eigen::VectorXd> db;
  };
  std::vector<Uni> uni;
  std::vector<Mon> mon;

  void SetZero();
  WeightGradient& operator+=(const WeightGradient& other);
};

class DifferentiableBiLipNet {
 public:
  // Computes all explicit weights (one Cayley map per matrix). `parallel`
  // spreads the layers over TBB threads (results do not depend on it).
  explicit DifferentiableBiLipNet(const BiLipNetParams& params, bool parallel = false);

  const BiLipNetParams& params() const { return params_; }
  int dim() const { return params_.dim; }
  int depth() const { return params_.depth(); }

  // y = g(x) for a batch (n x N). `tape` (optional) keeps what Backward needs.
  void Forward(const Eigen::MatrixXd& x, Eigen::MatrixXd* y, Tape* tape = nullptr) const;
  Eigen::MatrixXd Evaluate(const Eigen::MatrixXd& x) const;

  WeightGradient ZeroWeightGradient() const;
  // Adds dL/d(weights) for the batch on `tape` to *grad, given dy = dL/dy
  // (n x N). If dx is not null it receives dL/dx (n x N).
  void Backward(const Tape& tape, const Eigen::MatrixXd& dy, WeightGradient* grad,
                Eigen::MatrixXd* dx = nullptr) const;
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
// Structural bounds mu_g = prod mu_k and nu_g = prod nu_k.
double StructuralMu(const BiLipNetParams& p);
double StructuralNu(const BiLipNetParams& p);

}  // namespace diffeocert::train
