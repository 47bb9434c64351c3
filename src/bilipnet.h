// A BiLipNet g = uni_D o mon_{D-1} o ... o mon_0 o uni_0 evaluated in double
// precision from the users' raw parameters (bilipnet-reference.md).
//
// The effective weights (Cayley transforms and their products) are computed
// once at construction. In column form (points are columns):
//   uni_k:  y = R x + b
//   mon_k:  z_j = relu(U_j x + C_j z_{j-1} + b_j),   y = mu x + by + sum_j V_j z_j
// with U_j = sqrt(2 gam) ST_j^T, C_j = 2 BT_j^T AT_{j-1}, V_j = sqrt(gam/2) ST_j.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/map.h>

namespace diffeocert {

struct UniLayer {
  Eigen::MatrixXd R;  // n x n, orthogonal
  Eigen::VectorXd b;
};

struct MonLayer {
  double mu = 0, nu = 0, gam = 0;
  std::vector<int> units;
  std::vector<int> offsets;        // offsets[j] = units[0] + ... + units[j-1]
  Eigen::VectorXd by;              // n
  Eigen::MatrixXd U;               // m x n, rows offsets[j].. hold U_j
  std::vector<Eigen::MatrixXd> C;  // C[j]: units[j] x units[j-1] (C[0] empty)
  Eigen::VectorXd b;               // m, stacked b_j
  Eigen::MatrixXd V;               // n x m, columns offsets[j].. hold V_j
  Eigen::MatrixXd S;               // n x m, stacked ST_j (V = sqrt(gam/2) S)
  // The Cayley factors the weights were built from (kept for verify/, which
  // bounds their rounding): QT = cayley(fq Fq / ||Fq||), ABT[j] = cayley(fab_j Fab_j / ||Fab_j||).
  Eigen::MatrixXd QT;
  std::vector<Eigen::MatrixXd> ABT;
  int hidden() const { return static_cast<int>(b.size()); }
};

// Relu on/off bits of a batch, packed: one column of 64-bit words per point.
using ReluPattern = Eigen::Matrix<uint64_t, Eigen::Dynamic, Eigen::Dynamic>;

class BiLipNet final : public DiffeoMap {
 public:
  explicit BiLipNet(BiLipNetParams params);
  // Reads a safetensors file (see BiLipNetParams::FromTensorFile for errors).
  static std::unique_ptr<BiLipNet> Load(const std::string& path);

  int dim() const override { return params_.dim; }
  std::string kind() const override { return "bilipnet"; }
  const std::map<std::string, std::string>* metadata() const override { return &params_.metadata; }
  bool is_piecewise_affine() const override { return true; }
  std::optional<StructuralBounds> structural_bounds() const override { return bounds_; }

  void Evaluate(const PointBatch& x, PointBatch* y) const override;
  void EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* jacobian) const override;
  PointBatch Inverse(const PointBatch& z, const InverseOptions& options = {},
                     InverseStats* stats = nullptr) const override;
  // Newton on the whole map from x_start: on a piecewise-affine g a start in
  // the solution's linear region lands on it in one step. `at_solution`: G at
  // a solution whose relu pattern is its start's is the start's G (the
  // tangents depend on the pattern alone), so only points that changed
  // region pay a Jacobian evaluation.
  PointBatch InverseFrom(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options = {},
                         InverseStats* stats = nullptr, StartEvaluation* at_start = nullptr,
                         PointEvaluation* at_solution = nullptr) const override;
  using DiffeoMap::Evaluate;

  const BiLipNetParams& params() const { return params_; }
  const std::vector<UniLayer>& uni_layers() const { return uni_; }
  const std::vector<MonLayer>& mon_layers() const { return mon_; }
  int depth() const { return static_cast<int>(mon_.size()); }

  // Layer-level building blocks (also used by the inverse and by verify/).
  // `in` holds N primal columns followed by T blocks of N tangent columns;
  // tangents are propagated with the primal's relu pattern (bias on primal only).
  static void ApplyUni(const UniLayer& layer, const Eigen::MatrixXd& in, int N, Eigen::MatrixXd* out);
  // `hidden` (optional) receives the layer's hidden activations z (primal
  // columns) and masked tangents, stacked as U's rows (what train/ differentiates).
  static void ApplyMon(const MonLayer& layer, const Eigen::MatrixXd& in, int N, Eigen::MatrixXd* out,
                       Eigen::MatrixXd* hidden = nullptr);

 private:
  // `pattern` (optional): every relu's on/off bit of every primal column,
  // packed (pattern_words() words per column).
  void EvaluateChunk(const PointBatch& x, int tangents, PointBatch* y, Eigen::MatrixXd* jacobian,
                     ReluPattern* pattern = nullptr) const;
  int pattern_words() const;
  PointBatch InverseChunk(const PointBatch& z, const InverseOptions& options, InverseStats* stats) const;
  // The warm Newton of InverseFrom on a range of columns (no cold fallback).
  struct WarmNewton;
  void WarmNewtonRange(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options,
                       Eigen::Index begin, Eigen::Index size, WarmNewton* out) const;
  void InvertMonLayer(const MonLayer& layer, const Eigen::MatrixXd& y, const InverseOptions& options,
                      Eigen::MatrixXd* x, InverseStats* stats) const;

  BiLipNetParams params_;
  StructuralBounds bounds_;
  std::vector<UniLayer> uni_;
  std::vector<MonLayer> mon_;
};

// THE effective weights of a BiLipNet, built in one place for the forward
// engine, the trainer (train/bilipnet_gradient.cpp, which differentiates
// these formulas) and the certificates (verify/weight_error.cpp re-derives
// them independently, with the same names, to bound their rounding):
//   uni:  R = cayley((a / ||W||) W)
//   mon:  QT = cayley((fq / ||Fq||) Fq) (n x m), ABT_j = cayley((fab_j / ||Fab_j||) Fab_j) = [AT_j; BT_j],
//         ST_j = QT_j AT_j - QT_{j-1} BT_j,  C_j = 2 BT_j^T AT_{j-1},
//         U = sqrt(2 gam) S^T,  V = sqrt(gam / 2) S,  gam = nu - mu.
UniLayer MakeUniLayer(const UniLayerParams& p);
MonLayer MakeMonLayer(const MonLayerParams& p, const std::vector<int>& units, double mu, double nu);
// The second half of MakeMonLayer: the weights from given Cayley factors QT
// and ABT_j (the trainer computes them itself, keeping what its reverse mode needs).
MonLayer ComposeMonLayer(const MonLayerParams& p, const std::vector<int>& units, double mu, double nu,
                         Eigen::MatrixXd QT, std::vector<Eigen::MatrixXd> ABT);

}  // namespace diffeocert
