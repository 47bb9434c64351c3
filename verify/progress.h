// Progress of a long computation, for front ends (the CLI prints it on a
// terminal). The engines call `ProgressCallback` at coarse steps (an edge or a
// chunk of regions done, a stage started), never per point, and never while a
// result could still depend on it: a callback only observes.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>

namespace diffeocert::verify {

struct ProgressUpdate {
  const char* stage = "";  // "boundary search", "exact sweep", "branch-and-bound", "coverage", ...
  int64_t done = 0;        // work units finished in this stage (edges, chunks, boxes)
  int64_t total = 0;       // 0 when unknown
  // The current bounds of the stage's quantity (e.g. r* for the clearance), NaN when none yet.
  double lower_bound = NAN;
  double upper_bound = NAN;
};

// May be called from worker threads, but never concurrently (the engines
// serialise their calls); must not throw.
using ProgressCallback = std::function<void(const ProgressUpdate&)>;

}  // namespace diffeocert::verify
