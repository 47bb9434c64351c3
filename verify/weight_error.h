// Rigorous bounds on the rounding in a BiLipNet's effective weights.
//
// The map users certify is the one their raw (float32) parameters define in
// exact arithmetic. Our engine uses double-precision weights (Cayley
// transforms, products) that differ from those by rounding. For every Cayley
// output Q this forms the residuals (I+Z) Q_top - (I-Z) and Q_bot (I+Z) + 2H
// with error-free split products (Ozaki) and bounds ||Q - Q_exact|| by them,
// since ||(I+Z)^{-1}|| <= 1; products of the Q's (C_j) are checked the same
// way and the small ones (S_j, U, V) in long double with a-priori bounds.
// Result: for each matrix W of src/bilipnet.h an upper bound on
// ||W_exact - W_double||_2.
#pragma once

#include <cstdint>
#include <vector>

#include <diffeocert/src/bilipnet.h>

namespace diffeocert::verify {

// Each layer also carries upper bounds of the Frobenius norms of its double
// weights and biases (the matrices the engine multiplies with), which the
// proofs' a-priori rounding terms gamma_k ||W||_F ||x|| need for every batch.
struct UniWeightError {
  double R = 0;  // ||R_exact - R||_2 upper bound
  double R_frobenius = 0, b_frobenius = 0;
};

struct MonWeightError {
  double U = 0;           // whole stacked U (m x n)
  std::vector<double> C;  // per sublayer (C[0] = 0)
  double V = 0;
  double mu = 0;            // |mu_exact - mu|
  double nu_upper = 0;      // an upper bound of the exact nu (Lipschitz constant of the layer)
  double U_norm_upper = 0;  // upper bounds of ||U_exact||_2 etc. (from the double weights)
  std::vector<double> C_norm_upper;
  double V_norm_upper = 0;
  double U_frobenius = 0, b_frobenius = 0, V_frobenius = 0, by_frobenius = 0;  // of the double weights
  std::vector<double> C_frobenius;
};

struct WeightErrorBounds {
  std::vector<UniWeightError> uni;
  std::vector<MonWeightError> mon;
  double max_error = 0;  // the largest of all bounds, for reports
};

// Costs ~4-5x the effective weights themselves (near-exact residual products;
// tv_paper_size: ~110 ms on 2 threads): only proofs call it, each once per
// model (ReluBiLipNetEnclosure keeps it).
WeightErrorBounds BoundWeightErrors(const BiLipNet& net);

// How many times BoundWeightErrors has run in this process: tests hold the
// commands to "only when a proof needs them, and once".
int64_t WeightErrorBoundComputations();

}  // namespace diffeocert::verify
