// The tampering campaign (issue 28, docs/trust-model.md): the claims of
// `merge` and `plan --certificate` when the files they read were edited,
// relabelled or are stale. Random small BiLipNets on random safe sets
// (SaveCase; every third case with each edge cut into 24, so that its
// boundary is longer than the 256 edges below which the merge recomputes
// every share), certified in 3 shards by the diffeocert binary, then merged
// from tampered and stale parts, and planned from tampered certificates. No
// claim may be false: a run either refuses (exit 65, nothing written) or
// what it claims is re-derived here: a certified radius below the
// independent r* (long double), certified local constants bracketing the
// Jacobian's singular values at dense samples of X', every sample of a
// planned trajectory inside the safe set. An honest merge must not be
// refused; no run may exit 70 or die.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace diffeocert::campaign {

struct TamperCampaignOptions {
  uint64_t seed = 21;
  int cases = 3;
  std::string diffeocert;       // the binary
  std::string dir;              // work folder (made if missing)
  int long_boundary_every = 3;  // every k-th case (from the first) with 24 x the edges (0: never)
};

struct TamperCampaignSummary {
  int cases = 0, long_boundaries = 0;
  int merges = 0, merges_refused = 0, merges_certified = 0;  // tampered and honest
  int tampered_merges = 0, tampered_refused = 0;
  int plans = 0, plans_refused = 0, plan_samples_checked = 0;
  int constants_checked = 0;  // certified local constants of non-refused merges compared with dense samples
  int false_claims = 0;       // a claim the re-derivation contradicts
  int honest_refused = 0;     // an honest merge refused
  int bad_exits = 0;          // an exit code other than 0, 1, 2, 65 (70, a signal), or output after a refusal
  double seconds = 0;
  std::vector<std::string> failures;  // one line each
  bool ok() const { return false_claims + honest_refused + bad_exits == 0; }
};

TamperCampaignSummary RunTamperCampaign(const TamperCampaignOptions& options, std::ostream* log = nullptr);
std::string TamperSummaryText(const TamperCampaignSummary& s, const TamperCampaignOptions& o);

}  // namespace diffeocert::campaign
