#include <diffeocert/src/runtime_library.h>

#include <dlfcn.h>

#include <map>
#include <memory>
#include <mutex>

#include <diffeocert/src/error.h>

namespace diffeocert {

const RuntimeLibrary& RuntimeLibrary::Open(const std::string& soname, const std::string& purpose) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<RuntimeLibrary>> open;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = open.find(soname);
  if (it != open.end()) return *it->second;
  // RTLD_LOCAL: the library's symbols stay out of the global namespace; never
  // closed (its code may be referenced until exit).
  void* handle = ::dlopen(soname.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    ThrowInternal(soname + " (needed for " + purpose + ") cannot be loaded: " + (why ? why : "unknown error"));
  }
  auto lib = std::unique_ptr<RuntimeLibrary>(new RuntimeLibrary(handle, soname));
  return *open.emplace(soname, std::move(lib)).first->second;
}

void* RuntimeLibrary::Symbol(const char* name) const {
  ::dlerror();
  void* p = ::dlsym(handle_, name);
  if (!p) ThrowInternal(soname_ + ": symbol " + std::string(name) + " not found");
  return p;
}

}  // namespace diffeocert
