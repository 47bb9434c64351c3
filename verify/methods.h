// The methods of verify/, as enums, and the registry of their engines: one
// table per kind of engine (enum, flag name, report name, factory). The CLI's
// --method help, the property file's `method` names, the certificate's method
// names and the engines the proofs run all read these tables; nothing else
// spells a method's name.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace diffeocert::verify {

class MapEnclosure;
class ClearanceEngine;
class ConstantsEngine;

// How the boundary clearance is proved.
enum class ClearanceMethod {
  kAuto,            // request only: exact sweep for piecewise-affine maps, else branch-and-bound
  kExact,           // exact relu restriction (piecewise-affine maps only)
  kBranchAndBound,  // enclosures + refinement, any map with an enclosure
  kSearch,          // NLopt + Ipopt falsification only: an upper bound, never a proof
};

// How the local constants (S3-S6) are proved.
enum class LocalConstantsMethod {
  kRegionEnumeration,  // relu maps: exact linear-region enumeration
  kBranchAndBound,     // the shear map: branch-and-bound over x1
};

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

// Whether an engine can handle a map; when not, why (one line for the user).
struct EngineSupport {
  bool supported = true;
  std::string reason;
  static EngineSupport Yes() { return {}; }
  static EngineSupport No(std::string why) { return {false, std::move(why)}; }
};

// ---------------------------------------------------------------- clearance registry

struct ClearanceMethodEntry {
  ClearanceMethod method;
  const char* flag_name;    // --method and the property file's `method`: "exact"
  const char* report_name;  // the certificate's boundary_clearance.method: "exact-relu-sweep"
  const char* flag_note;    // shown after the name in --method's help ("falsification only"), or ""
  // The engine; null for kAuto, a request that ChooseClearanceEngine resolves.
  std::unique_ptr<ClearanceEngine> (*make)();
};
// kAuto first, then the engines in the order kAuto prefers them.
const std::vector<ClearanceMethodEntry>& ClearanceMethods();
const ClearanceMethodEntry& ClearanceMethodEntryOf(ClearanceMethod m);
std::optional<ClearanceMethod> ClearanceMethodFromFlag(const std::string& flag_name);
std::vector<std::string> ClearanceMethodFlagNames();  // "auto", "exact", "branch-and-bound", "search"
// "auto | exact | branch-and-bound | search (falsification only)"
std::string ClearanceMethodFlagHelp();
const char* MethodName(ClearanceMethod m);  // the report name: "auto", "exact-relu-sweep", ...

// ---------------------------------------------------------------- local-constants registry

struct ConstantsMethodEntry {
  LocalConstantsMethod method;
  const char* report_name;  // the certificate's local_constants.method: "region-enumeration"
  // The engine for `enclosure` (the one place that sees which map it encloses);
  // ask its Supports before running it.
  std::unique_ptr<ConstantsEngine> (*make)(const MapEnclosure& enclosure);
};
// In the order FindConstantsEngine tries them.
const std::vector<ConstantsMethodEntry>& ConstantsMethods();
const char* LocalConstantsMethodName(LocalConstantsMethod m);  // "region-enumeration", "branch-and-bound"

}  // namespace diffeocert::verify
