// Runs the built diffeocert binary as CI does and captures what it says.
#pragma once

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace diffeocert::testing {

struct CliRun {
  int code;
  std::string err, out;
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// `args` goes through the shell (quote what needs it); `prefix` runs before
// the binary (e.g. "GITHUB_STEP_SUMMARY=f", "echo 0 6 |").
inline CliRun Diffeocert(const std::string& args, const std::string& prefix = "") {
  const std::string dir = TempDir();
  const std::string cmd = prefix + " " + std::string(DIFFEOCERT_BINARY) + " " + args + " > " + dir + "/stdout.txt 2> " +
                          dir + "/stderr.txt";
  const int status = std::system(cmd.c_str());
  CliRun run{WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), Slurp(dir + "/stderr.txt"),
             Slurp(dir + "/stdout.txt")};
  // No documented exit code is >= 128: the process died (a signal, a sanitizer
  // report, std::terminate). Say what it printed, so that a CI log shows why.
  if (run.code >= 128) {
    const size_t keep = 6000;
    ADD_FAILURE() << "diffeocert " << args << "\n  died with exit code " << run.code << "; its stderr"
                  << (run.err.size() > keep ? " (last " + std::to_string(keep) + " bytes)" : "") << ":\n"
                  << (run.err.size() > keep ? run.err.substr(run.err.size() - keep) : run.err);
  }
  return run;
}

inline std::string Write(const std::string& name, const std::string& contents) {
  const std::string path = TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

inline int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace diffeocert::testing
