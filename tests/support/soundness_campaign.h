// The soundness campaign: random BiLipNets (depth 1-8, widths up to 64, both
// variants, stored as F32 or F64 with the project's own safetensors writer),
// random valid polygons (holes, thin parts, collinear vertices), random
// centres, and radii at r*(1 +- 1e-6), r*(1 +- 1e-9) and r* itself. Every
// verdict of verify::Certify is checked against an independent evaluation:
// dense sampling with the double engine, and an exact restriction of g to
// every edge in long double written here, apart from verify/relu_sweep.cpp
// (affine forms split at every hidden unit's root, no error bounds: long
// double is ~2000 times finer than the certificate's gaps).
//
// The CTest suite runs a few dozen cases with fixed seeds
// (tests/verify/soundness_campaign_test.cpp); `diffeocert_campaign` runs
// larger ones (bench/, figures in docs/trust.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::campaign {

// A portable generator: the same numbers with any standard library
// (std::*_distribution are not specified bit for bit).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next();                       // SplitMix64
  double Uniform(double lo, double hi);  // [lo, hi)
  int Int(int lo, int hi);               // [lo, hi]
  double Normal();                       // Box-Muller on Uniform
 private:
  uint64_t state_;
};

struct ModelSpec {
  int depth = 1;
  std::vector<int> units;
  BiLipVariant variant = BiLipVariant::kLogMuLogTau;
  std::string dtype = "F32";      // how the file stores it: F64 keeps full-precision doubles
  bool mixed_magnitudes = false;  // some entries scaled by 1e-7 or 1e5 (inexact G - G^T)
  bool zero_gap_layer = false;    // one layer with logtau = 0 (lognu-tau: tau = 1), nu = mu
};

// Random raw parameters for `spec`; serialised with SerializeSafetensors and
// read back with ParseSafetensors, so the model is exactly what a file holds.
BiLipNetParams RandomBiLipNet(const ModelSpec& spec, Rng& rng);
BiLipNetParams ThroughSafetensors(const BiLipNetParams& params, const std::string& dtype);

// A random valid safe set in world coordinates within [-8, 8]^2: star-shaped
// rings with exactly collinear vertices, boxes with holes, thin slots and
// spikes (widths down to 1e-3).
geometry::SafeSet RandomSafeSet(Rng& rng);
// A random interior point (rejection sampling with the exact Locate).
Eigen::Vector2d RandomInteriorPoint(const geometry::SafeSet& set, Rng& rng);

// The independent evaluation: g in long double from the raw parameters (the
// reference definition, ../shared/docs/bilipnet-reference.md).
class LongDoubleNet {
 public:
  explicit LongDoubleNet(const BiLipNetParams& p);
  Eigen::Matrix<long double, 2, 1> Evaluate(const Eigen::Matrix<long double, 2, 1>& x) const;
  // min over t in [0, 1] of |g(a + t (b - a)) - c|, by the exact piecewise
  // linear restriction; `pieces` receives the number of linear pieces.
  long double MinDistanceOnSegment(const Eigen::Matrix<long double, 2, 1>& a, const Eigen::Matrix<long double, 2, 1>& b,
                                   const Eigen::Matrix<long double, 2, 1>& c, int64_t* pieces = nullptr) const;

  // max over t in [0, 1] of |g(a + t (b - a)) - c| on the same restriction
  // (the larger end of the best piece); `t_max` receives where.
  long double MaxDistanceOnSegment(const Eigen::Matrix<long double, 2, 1>& a, const Eigen::Matrix<long double, 2, 1>& b,
                                   const Eigen::Matrix<long double, 2, 1>& c, long double* t_max = nullptr) const;
  // The linear pieces of t -> g(a + t (b - a)): value p + t q on [t0, t1].
  struct AffinePiece {
    long double t0, t1;
    Eigen::Matrix<long double, 2, 1> p, q;
  };
  std::vector<AffinePiece> Restrict(const Eigen::Matrix<long double, 2, 1>& a,
                                    const Eigen::Matrix<long double, 2, 1>& b) const;

  using Vec = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
  using Mat = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  struct Uni {
    Mat R;
    Vec b;
  };
  struct Mon {
    long double mu = 0, s2 = 0, sh = 0;  // mu, sqrt(2 gam), sqrt(gam / 2)
    Vec by;
    std::vector<Mat> ST;  // n x n_j
    std::vector<Mat> C;   // n_j x n_{j-1} (C[0] empty)
    std::vector<Vec> b;
  };

 private:
  std::vector<Uni> uni_;
  std::vector<Mon> mon_;
};

// r* = min over the boundary of |g(N(x)) - c|, world edges normalised in long double.
long double IndependentClearance(const LongDoubleNet& g, const geometry::SafeSet& set, const Normalization& n,
                                 const Eigen::Vector2d& c, int64_t* pieces = nullptr);

struct CampaignOptions {
  uint64_t seed = 1;
  int cases = 24;
  int max_depth = 8;
  int max_width = 64;
  int max_sublayers = 3;
  int search_every = 4;  // run the NLopt/Ipopt search in every k-th case (0: never)
  int samples_per_edge = 256;
  // Every k-th case whose model has depth <= 4 and width <= 32 (0: never) is
  // also certified with the local constants at r*(1 - 1e-6): its proved
  // coverage bracket must hold the polygon through preimages of the circle
  // (MeasureCoverage, an independent method) to 1e-4 of its value.
  int coverage_every = 3;
  // If set: every case's model, safe set and centre are written there
  // (case_<i>.safetensors, case_<i>.wkt, case_<i>.json), to re-run one with the CLI.
  std::string save_cases_to;
};

struct CampaignSummary {
  int cases = 0;
  int runs = 0;                                                // Certify calls
  std::map<std::string, std::map<std::string, int>> verdicts;  // radius label -> verdict -> count
  int false_certificates = 0;                                  // certified although r >= r* (independent)
  int bracket_failures = 0;                                    // lower_bound > r* or upper_bound < r*
  int bad_witnesses = 0;       // a violation whose witness does not re-evaluate inside the ball
  int evaluator_failures = 0;  // dense sampling below the independent r*: the check itself is wrong
  int decisive_cases = 0;      // relative gap below 2e-7 ...
  int missed_decisions = 0;    // ... yet not violated at r*(1+1e-6) or not certified at r*(1-1e-6)
  int f64_models = 0, lognu_models = 0, mixed_magnitude_models = 0, zero_gap_models = 0;
  int polygons_with_holes = 0;
  int coverage_checks = 0;            // proved coverage brackets compared with the measured polygon
  int coverage_failures = 0;          // ... that do not hold it
  double max_coverage_width = 0;      // (upper - lower) / upper of those brackets
  double max_coverage_deviation = 0;  // |measured - bracket| / measured (0 inside)
  int64_t pieces = 0;                 // linear pieces of the independent restriction
  double max_relative_gap = 0;        // (upper - lower) / upper over the runs
  std::vector<double> gaps;           // one per case
  double seconds = 0;
  std::vector<std::string> failures;  // one line each
  bool ok() const {
    return false_certificates + bracket_failures + bad_witnesses + evaluator_failures + missed_decisions +
               coverage_failures ==
           0;
  }
};

// One case of the campaign's kind written to files, for the campaigns that
// run the CLI on them (tests/cli/trust_campaign_test.cpp: merges of tampered
// and stale parts, plans from tampered certificates): a small random BiLipNet
// (<dir>/<name>.safetensors), a random safe set (<name>.wkt), a centre point
// inside it, the normalisation, and the independent r* (long double).
struct SavedCase {
  std::string model, safe_set;
  Eigen::Vector2d center_point = Eigen::Vector2d::Zero();
  Normalization normalization = Normalization::Identity(2);
  long double r_star = 0;
  std::string CertifyArgs()
      const;  // --model ... --safe-set ... --center-point ... --input-scale ... --input-offset ...
};
// `subdivide`: every edge of the safe set cut into that many (a longer boundary, the same set).
SavedCase SaveCase(uint64_t seed, const std::string& dir, const std::string& name, int max_depth = 2,
                   int max_width = 12, int subdivide = 1);

// Runs the campaign; `log` (optional) gets one line per case.
CampaignSummary RunCampaign(const CampaignOptions& options, std::ostream* log = nullptr);
// A Markdown table of the summary (the figures of docs/trust.md).
std::string SummaryMarkdown(const CampaignSummary& s, const CampaignOptions& o);

// The sphere-world campaign (verify/sphere_world_certificate.h): random
// small BiLipNets (any variant, F32 or F64), the square [-4, 4]^2 with one
// random square hole, a disk at the mean of the hole ring's vertex images with
// radius 1e-6 and 1e-9 below and 1e-6 above the independent maximum of
// |g - c_i| over the ring (LongDoubleNet::MaxDistanceOnSegment), and the ball's
// centre far outside the disk (--radius max). No disk condition may be
// certified with rho <= the independent maximum; every violated ring's
// witness must re-evaluate (long double) outside its disk; the proved bounds
// must bracket the independent maximum.
struct SphereWorldCampaignSummary {
  int cases = 0, runs = 0;
  int false_certificates = 0;  // a ring (or the verdict) certified although rho <= the independent maximum
  int bad_witnesses = 0;       // a violated ring whose witness re-evaluates inside its disk
  int bracket_failures = 0;    // lower > max or upper < max (beyond long double's error)
  int caught = 0;              // 1e-6 violations decided as violated
  int certified_inside = 0;    // rings 1e-6 inside their disk certified
  int64_t pieces = 0;
  double seconds = 0;
  std::vector<std::string> failures;
  bool ok() const { return false_certificates + bad_witnesses + bracket_failures == 0; }
};
SphereWorldCampaignSummary RunSphereWorldCampaign(uint64_t seed, int cases, int max_depth = 3, int max_width = 12);

}  // namespace diffeocert::campaign
