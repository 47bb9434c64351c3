#include <diffeocert/verify/methods.h>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engine.h>
#include <diffeocert/verify/constants_engine.h>

namespace diffeocert::verify {

const std::vector<ClearanceMethodEntry>& ClearanceMethods() {
  static const std::vector<ClearanceMethodEntry> kTable = {
      {ClearanceMethod::kAuto, "auto", "auto", "", nullptr},
      {ClearanceMethod::kExact, "exact", "exact-relu-sweep", "", &MakeExactSweepClearanceEngine},
      {ClearanceMethod::kBranchAndBound, "branch-and-bound", "branch-and-bound", "",
       &MakeBranchAndBoundClearanceEngine},
      {ClearanceMethod::kSearch, "search", "search", "falsification only", &MakeSearchClearanceEngine},
  };
  return kTable;
}

const ClearanceMethodEntry& ClearanceMethodEntryOf(ClearanceMethod m) {
  for (const ClearanceMethodEntry& e : ClearanceMethods())
    if (e.method == m) return e;
  ThrowInternal("clearance method " + std::to_string(static_cast<int>(m)) + " is not in the registry");
}

std::optional<ClearanceMethod> ClearanceMethodFromFlag(const std::string& flag_name) {
  for (const ClearanceMethodEntry& e : ClearanceMethods())
    if (flag_name == e.flag_name) return e.method;
  return std::nullopt;
}

std::vector<std::string> ClearanceMethodFlagNames() {
  std::vector<std::string> out;
  for (const ClearanceMethodEntry& e : ClearanceMethods()) out.push_back(e.flag_name);
  return out;
}

std::string ClearanceMethodFlagHelp() {
  std::string s;
  for (const ClearanceMethodEntry& e : ClearanceMethods()) {
    if (!s.empty()) s += " | ";
    s += e.flag_name;
    if (*e.flag_note) s += std::string(" (") + e.flag_note + ")";
  }
  return s;
}

const char* MethodName(ClearanceMethod m) { return ClearanceMethodEntryOf(m).report_name; }

const std::vector<ConstantsMethodEntry>& ConstantsMethods() {
  static const std::vector<ConstantsMethodEntry> kTable = {
      {LocalConstantsMethod::kRegionEnumeration, "region-enumeration", &MakeRegionEnumerationConstantsEngine},
      {LocalConstantsMethod::kBranchAndBound, "branch-and-bound", &MakeShearConstantsEngine},
  };
  return kTable;
}

const char* LocalConstantsMethodName(LocalConstantsMethod m) {
  for (const ConstantsMethodEntry& e : ConstantsMethods())
    if (e.method == m) return e.report_name;
  ThrowInternal("local-constants method " + std::to_string(static_cast<int>(m)) + " is not in the registry");
}

// The engines' sources are named as the engines are; the searches have no engine row.
const char* SourceName(WorstCaseSource s) {
  switch (s) {
    case WorstCaseSource::kSampling:
      return "sampling";
    case WorstCaseSource::kNloptDirectL:
      return "nlopt-direct-l";
    case WorstCaseSource::kIpopt:
      return "ipopt";
    case WorstCaseSource::kExactSweep:
      return MethodName(ClearanceMethod::kExact);
    case WorstCaseSource::kBranchAndBound:
      return MethodName(ClearanceMethod::kBranchAndBound);
    case WorstCaseSource::kRegionEnumeration:
      return LocalConstantsMethodName(LocalConstantsMethod::kRegionEnumeration);
  }
  return "?";
}

}  // namespace diffeocert::verify
