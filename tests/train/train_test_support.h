// Helpers for the training tests: where the reference material lives, random
// BiLipNet parameters, and the corridor scenario.
#pragma once

#include <cstdlib>
#include <random>
#include <string>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/portable_random.h>
#include <diffeocert/version.h>

namespace diffeocert::train_testing {

// From the shared test-support library.
using ::diffeocert::testing::SharedDir;
using ::diffeocert::testing::TestVector;

// Random raw parameters with non-trivial scalars and biases (so that relu
// patterns are mixed), for gradient and forward checks.
inline BiLipNetParams RandomParams(int depth, std::vector<int> units, uint64_t seed,
                                   BiLipVariant variant = BiLipVariant::kLogMuLogTau) {
  std::mt19937_64 rng(seed);
  // Portable draws: the same parameters with every standard library.
  auto normal = [&](std::mt19937_64& r) { return StandardNormal(r); };
  auto uni = [&](std::mt19937_64& r) { return UniformIn(r, 0.5, 1.5); };
  auto mat = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = normal(rng) / std::sqrt(0.5 * (r + c));
    return m;
  };
  auto vec = [&](int n, double s) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = s * normal(rng);
    return v;
  };
  BiLipNetParams p;
  p.dim = 2;
  p.units = units;
  p.variant = variant;
  p.tau = 50.0;
  int sum = 0;
  for (int u : units) sum += u;
  for (int k = 0; k <= depth; ++k) {
    UniLayerParams u;
    u.W = mat(2, 2);
    u.a = u.W.norm() * uni(rng);
    u.b = vec(2, 0.3);
    p.uni.push_back(u);
  }
  for (int k = 0; k < depth; ++k) {
    MonLayerParams m;
    m.by = vec(2, 0.3);
    m.Fq = mat(2, sum);
    m.fq = m.Fq.norm() * uni(rng);
    for (size_t j = 0; j < units.size(); ++j) {
      const int prev = j == 0 ? 0 : units[j - 1];
      m.Fab.push_back(mat(units[j] + prev, units[j]));
      m.fab.push_back(m.Fab.back().norm() * uni(rng));
      m.b.push_back(vec(units[j], 0.5));
    }
    m.logmu = std::log(0.5) + 0.2 * normal(rng);
    m.logtau = std::log(4.0) + 0.2 * normal(rng);
    m.lognu = std::log(3.0) + 0.2 * normal(rng);
    p.mon.push_back(m);
  }
  return p;
}

}  // namespace diffeocert::train_testing
