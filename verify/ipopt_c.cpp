#include <diffeocert/verify/ipopt_c.h>

#include <string>

#include "diffeocert/runtime_libraries.h"
#include <diffeocert/src/runtime_library.h>

namespace diffeocert::verify {

const IpoptC& IpoptC::Get() {
  static const IpoptC api = [] {
    const RuntimeLibrary& lib = RuntimeLibrary::Open(DIFFEOCERT_IPOPT_SONAME, "Ipopt (worst-case searches)");
    return IpoptC{lib.Function<decltype(CreateIpoptProblem)>("CreateIpoptProblem"),
                  lib.Function<decltype(FreeIpoptProblem)>("FreeIpoptProblem"),
                  lib.Function<decltype(AddIpoptStrOption)>("AddIpoptStrOption"),
                  lib.Function<decltype(AddIpoptNumOption)>("AddIpoptNumOption"),
                  lib.Function<decltype(AddIpoptIntOption)>("AddIpoptIntOption"),
                  lib.Function<decltype(IpoptSolve)>("IpoptSolve")};
  }();
  return api;
}

void IpoptC::Set(IpoptProblem p, const char* key, const char* value) const {
  std::string k(key), v(value);
  str_option(p, k.data(), v.data());
}
void IpoptC::Set(IpoptProblem p, const char* key, double value) const {
  std::string k(key);
  num_option(p, k.data(), value);
}
void IpoptC::Set(IpoptProblem p, const char* key, int value) const {
  std::string k(key);
  int_option(p, k.data(), value);
}

void IpoptC::SetQuietDefaults(IpoptProblem p, double tol, int max_iterations) const {
  Set(p, "print_level", 0);
  Set(p, "sb", "yes");
  Set(p, "hessian_approximation", "limited-memory");
  Set(p, "tol", tol);
  Set(p, "max_iter", max_iterations);
}

}  // namespace diffeocert::verify
