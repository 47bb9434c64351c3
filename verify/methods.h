// The names of verify/'s methods, as enums (reports print them with the
// *Name functions; nothing compares their strings).
#pragma once

namespace diffeocert::verify {

// How the boundary clearance is proved.
enum class ClearanceMethod {
  kAuto,            // request only: exact sweep for piecewise-affine maps, else branch-and-bound
  kExact,           // exact relu restriction (piecewise-affine maps only)
  kBranchAndBound,  // enclosures + refinement, any map with an enclosure
  kSearch,          // NLopt + Ipopt falsification only: an upper bound, never a proof
};
const char* MethodName(ClearanceMethod m);  // "auto", "exact-relu-sweep", "branch-and-bound", "search"

// Which method found a reported worst case.
enum class WorstCaseSource {
  kSampling,      // dense batched sampling
  kNloptDirectL,  // NLopt's DIRECT-L
  kIpopt,         // Ipopt's local refinement
  kExactSweep,    // the proof itself
  kBranchAndBound,
  kRegionEnumeration,
};
const char* SourceName(WorstCaseSource s);  // "sampling", "nlopt-direct-l", "ipopt", ...

}  // namespace diffeocert::verify
