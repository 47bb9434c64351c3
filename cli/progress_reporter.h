// Progress of `certify` on a terminal: one line, rewritten in place at most
// ten times a second ("exact sweep (edge chunks) 41/64  r* <= 2.4583"). The
// CLI only creates it when stderr is a terminal and --quiet is not given.
#pragma once

#include <chrono>
#include <mutex>
#include <ostream>
#include <string>

#include <diffeocert/verify/progress.h>

namespace diffeocert::cli {

class ProgressReporter {
 public:
  explicit ProgressReporter(std::ostream& out) : out_(out), start_(std::chrono::steady_clock::now()) {}
  // The callback for verify/ options; it keeps a pointer to this reporter.
  verify::ProgressCallback Callback();
  // Clears the line.
  void Finish();
  // The line shown for an update (without the carriage return), for tests.
  static std::string Line(const verify::ProgressUpdate& u, double seconds);

 private:
  void Show(const verify::ProgressUpdate& u);
  std::ostream& out_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_{};
  std::string stage_;
  bool shown_ = false;
};

}  // namespace diffeocert::cli
