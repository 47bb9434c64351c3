#include <diffeocert/verify/methods.h>

namespace diffeocert::verify {

const char* MethodName(ClearanceMethod m) {
  switch (m) {
    case ClearanceMethod::kAuto:
      return "auto";
    case ClearanceMethod::kExact:
      return "exact-relu-sweep";
    case ClearanceMethod::kBranchAndBound:
      return "branch-and-bound";
    case ClearanceMethod::kSearch:
      return "search";
  }
  return "?";
}

const char* SourceName(WorstCaseSource s) {
  switch (s) {
    case WorstCaseSource::kSampling:
      return "sampling";
    case WorstCaseSource::kNloptDirectL:
      return "nlopt-direct-l";
    case WorstCaseSource::kIpopt:
      return "ipopt";
    case WorstCaseSource::kExactSweep:
      return "exact-relu-sweep";
    case WorstCaseSource::kBranchAndBound:
      return "branch-and-bound";
    case WorstCaseSource::kRegionEnumeration:
      return "region-enumeration";
  }
  return "?";
}

}  // namespace diffeocert::verify
