#include "cli/progress_reporter.h"

#include <cmath>
#include <cstdio>

#include <diffeocert/src/directed_decimal.h>

namespace diffeocert::cli {

std::string ProgressReporter::Line(const verify::ProgressUpdate& u, double seconds) {
  char buf[256];
  std::string line = "diffeocert certify: ";
  line += u.stage;
  if (u.total > 0) {
    std::snprintf(buf, sizeof buf, " %lld/%lld", static_cast<long long>(u.done), static_cast<long long>(u.total));
    line += buf;
  } else if (u.done > 0) {
    line += " " + std::to_string(u.done);
  }
  if (u.count >= 0) {
    std::snprintf(buf, sizeof buf, ", %lld %s", static_cast<long long>(u.count), u.count_name);
    line += buf;
  }
  // Bounds rounded the safe way (src/directed_decimal.h): the upper one up, the lower one down.
  if (std::isfinite(u.upper_bound))
    line += std::string("  ") + u.bound_name + " <= " + FormatRounded(u.upper_bound, Rounding::kUp, 6);
  if (std::isfinite(u.lower_bound) && u.total > 0 && u.done == u.total)
    line += ", >= " + FormatRounded(u.lower_bound, Rounding::kDown, 6);
  std::snprintf(buf, sizeof buf, "  [%.1f s]", seconds);
  return line + buf;
}

void ProgressReporter::Show(const verify::ProgressUpdate& u) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  // Throttle, but always show a new stage and the last step of one.
  const bool new_stage = stage_ != u.stage;
  if (!new_stage && u.done != u.total && now - last_ < std::chrono::milliseconds(100)) return;
  stage_ = u.stage;
  last_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  out_ << "\r\033[K" << Line(u, seconds) << std::flush;
  shown_ = true;
}

verify::ProgressCallback ProgressReporter::Callback() {
  return [this](const verify::ProgressUpdate& u) { Show(u); };
}

void ProgressReporter::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (shown_) out_ << "\r\033[K" << std::flush;
  shown_ = false;
}

}  // namespace diffeocert::cli
