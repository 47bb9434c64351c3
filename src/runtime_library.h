// Shared libraries opened on first use (dlopen) rather than at process start,
// for heavy dependencies that most commands never call (see
// cmake/RuntimeLibraries.cmake). Only C interfaces are called this way, with
// the function types taken from the library's own header (decltype), so a
// mismatch fails to compile rather than at run time.
#pragma once

#include <string>

namespace diffeocert {

class RuntimeLibrary {
 public:
  // Opens `soname` once per process (thread-safe; later calls return the same
  // object). Throws Error(kInternal) "<soname> (needed for <purpose>) cannot be
  // loaded: <dlerror>" when the library is not installed.
  static const RuntimeLibrary& Open(const std::string& soname, const std::string& purpose);

  // A function of the library; throws Error(kInternal) naming library and symbol.
  template <typename F>
  F* Function(const char* name) const {
    return reinterpret_cast<F*>(Symbol(name));
  }

 private:
  RuntimeLibrary(void* handle, std::string soname) : handle_(handle), soname_(std::move(soname)) {}
  void* Symbol(const char* name) const;
  void* handle_;
  std::string soname_;
};

}  // namespace diffeocert
