// Random numbers that are the same with every C++ standard library.
//
// std::mt19937_64 is specified bit-for-bit by the standard, but the
// distributions (std::uniform_real_distribution, std::normal_distribution,
// std::uniform_int_distribution) are not: libstdc++ and libc++ turn the same
// engine output into different numbers. Everything that must be reproducible
// across platforms (training, data generation) draws through these instead.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace diffeocert {

// Uniform in [0, 1) from the top 53 bits of one engine draw.
inline double UnitUniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform in [lo, hi) (one draw).
inline double UniformIn(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * UnitUniform(rng); }

// Standard normal by Box-Muller (two draws; the second variate is dropped so
// that every call consumes the same number of draws).
inline double StandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - UnitUniform(rng);  // (0, 1]: log is finite
  const double u2 = UnitUniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// Uniform integer in [0, n) without modulo bias (rejection of the top
// partial range; n >= 1).
inline uint64_t UniformIndex(std::mt19937_64& rng, uint64_t n) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // a multiple of n
  uint64_t r;
  do r = rng();
  while (r >= limit);
  return r % n;
}

}  // namespace diffeocert
