// RunBranchAndBound: refine the sub-segment with the smallest lower bound
// until the relative gap closes or the budget runs out.
#include <chrono>
#include <queue>
#include <stdexcept>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engines.h>

namespace diffeocert::verify {

bool BranchAndBoundOptions::IsValid(std::string* error) const {
  if (!(tolerance > 0 && tolerance < 1)) return Invalid(error, "BranchAndBoundOptions::tolerance must be in (0, 1)");
  if (!(max_boxes >= 1)) return Invalid(error, "BranchAndBoundOptions::max_boxes must be >= 1");
  if (!(time_limit_seconds > 0)) return Invalid(error, "BranchAndBoundOptions::time_limit_seconds must be > 0");
  if (!(initial_boxes_per_edge >= 1))
    return Invalid(error, "BranchAndBoundOptions::initial_boxes_per_edge must be >= 1");
  return true;
}

ClearanceBounds RunBranchAndBound(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                                  const Eigen::Vector2d& center, const BranchAndBoundOptions& options,
                                  BranchAndBoundDetails* details) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(details != nullptr);
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  struct Box {
    double lower;
    int edge;
    double t_lo, t_hi;
    bool operator<(const Box& o) const { return lower > o.lower; }  // min-heap
  };
  std::priority_queue<Box> queue;
  ClearanceBounds best;
  auto evaluate = [&](int edge, double t_lo, double t_hi) {
    ClearanceBounds b;
    for (const auto& p : enclosure.EncloseSegment(edges[edge], t_lo, t_hi)) b.Add(p, edge, center);
    ++details->boxes;
    best.max_error = std::max(best.max_error, b.max_error);
    if (b.upper < best.upper) {
      best.upper = b.upper;
      best.edge = b.edge;
      best.t = b.t;
      best.piece_lo = b.piece_lo;
      best.piece_hi = b.piece_hi;
    }
    queue.push({b.lower, edge, t_lo, t_hi});
  };
  const int n0 = options.initial_boxes_per_edge;
  for (int i = 0; i < static_cast<int>(edges.size()); ++i)
    for (int c = 0; c < n0; ++c)
      evaluate(i, static_cast<double>(c) / n0, c + 1 == n0 ? 1.0 : static_cast<double>(c + 1) / n0);
  // Every box's lower bound is sound, so the minimum over the open boxes is a
  // proved lower bound even when the budget stops the refinement early.
  while (!queue.empty()) {
    const Box top = queue.top();
    if (top.lower >= best.upper * (1 - options.tolerance)) {
      details->gap_closed = true;
      break;
    }
    if (details->boxes >= options.max_boxes || seconds() > options.time_limit_seconds) break;
    if (options.progress && details->boxes % 4096 == 0)
      options.progress({"branch-and-bound (boxes)", details->boxes, options.max_boxes, top.lower, best.upper});
    queue.pop();
    const double mid = 0.5 * (top.t_lo + top.t_hi);
    if (!(mid > top.t_lo && mid < top.t_hi)) {  // cannot split further
      best.lower = std::min(best.lower, top.lower);
      continue;
    }
    evaluate(top.edge, top.t_lo, mid);
    evaluate(top.edge, mid, top.t_hi);
  }
  const double lowest = queue.empty() ? best.upper : queue.top().lower;
  best.lower = std::min({best.lower, lowest, best.upper});
  return best;
}

}  // namespace diffeocert::verify
