// Ipopt through its C interface, opened on first use (src/runtime_library.h):
// libipopt and its MUMPS/LAPACK/gfortran stack cost ~11 ms of dynamic loading
// per process, which commands that never optimise should not pay. The C++
// interface cannot be loaded this way (its vtables bind at start-up).
#pragma once

#include <coin/IpStdCInterface.h>

namespace diffeocert::verify {

struct IpoptC {
  decltype(&CreateIpoptProblem) create;
  decltype(&FreeIpoptProblem) free;
  decltype(&AddIpoptStrOption) str_option;
  decltype(&AddIpoptNumOption) num_option;
  decltype(&AddIpoptIntOption) int_option;
  decltype(&IpoptSolve) solve;
  // Throws Error(kInternal) naming the library when it cannot be loaded.
  static const IpoptC& Get();

  // Options by name (the C interface takes non-const strings).
  void Set(IpoptProblem p, const char* key, const char* value) const;
  void Set(IpoptProblem p, const char* key, double value) const;
  void Set(IpoptProblem p, const char* key, int value) const;
  // Quiet, limited-memory quasi-Newton (no Hessian callbacks), tolerance `tol`.
  void SetQuietDefaults(IpoptProblem p, double tol, int max_iterations) const;
};

}  // namespace diffeocert::verify
