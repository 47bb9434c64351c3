// The rounding model of one map type: rigorous enclosures of the *exact* map
// g (the map the users' parameters define in exact arithmetic) on segments
// and at points, which every proof engine of verify/ builds on.
//
//   ReluBiLipNetEnclosure  relu BiLipNets: exact linear pieces (verify/relu_sweep.h)
//                          with the rounding bounds of the effective weights
//                          (verify/weight_error.h), computed once, on first use.
//   ShearMapEnclosure      the paper's Example 1: first-order Taylor forms with a
//                          bound on the second derivative.
//
// Engines (the exact sweep, branch-and-bound, region enumeration) take a
// MapEnclosure and never ask which map they hold: an engine that needs a
// map's structure says so in its Supports (verify/clearance_engine.h,
// verify/constants_engine.h), and the registry's factory hands it the typed
// enclosure.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/relu_sweep.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert::verify {

// A segment a + t (b - a), t in [0, 1], in model coordinates; the exact
// segment (world edge through the exact normalisation) lies within
// `input_error` of it.
struct ModelSegment {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  double input_error = 0;
};
ModelSegment ToModelSegment(const geometry::BoundaryEdge& edge, const Normalization& normalization);

// Rounding of x_model = scale * x_world + offset at one world point (2-norm).
double NormalizationError(const Normalization& normalization, const Eigen::Vector2d& x_world);

// |g_exact(x) - value| <= error.
struct PointBound {
  Eigen::Vector2d value = Eigen::Vector2d::Zero();
  double error = 0;
};

class MapEnclosure {
 public:
  virtual ~MapEnclosure() = default;
  // The enclosure of `map`, which must outlive it (and `weights`, a
  // BiLipNet's weight bounds when the caller has them). Throws Error(kUsage)
  // for a map kind without a sound enclosure. The one place, with the
  // engines' factories (verify/methods.h), that asks which map it holds.
  static std::unique_ptr<MapEnclosure> For(const DiffeoMap& map, const WeightErrorBounds* weights = nullptr);

  const DiffeoMap& map() const { return map_; }
  // True when EncloseSegment returns the linear pieces of g (up to proved
  // rounding): the exact sweep and region enumeration apply.
  virtual bool exact_pieces() const = 0;
  // Enclosures covering x(t) = s.a + t (s.b - s.a), t in [t_lo, t_hi]
  // (`options` and `stats` concern exact pieces only).
  virtual std::vector<SegmentPiece> EncloseSegment(const ModelSegment& s, double t_lo, double t_hi,
                                                   const SweepOptions& options = {},
                                                   SweepStats* stats = nullptr) const = 0;
  // EncloseSegment for several intervals of one segment, their enclosures in
  // the order of `intervals` (maps with exact pieces batch them).
  virtual std::vector<SegmentPiece> EncloseSegmentIntervals(const ModelSegment& s,
                                                            const std::vector<std::pair<double, double>>& intervals,
                                                            const SweepOptions& options = {},
                                                            SweepStats* stats = nullptr) const;
  // One point, whose exact position is within `input_error` of x_model.
  virtual PointBound EnclosePoint(const Eigen::Vector2d& x_model, double input_error = 0) const = 0;
  // A radius (model units) around x_model, a computed preimage of `center`,
  // that contains the exact preimage g_exact^{-1}(center).
  virtual double PreimageRadius(const Eigen::Vector2d& x_model, const Eigen::Vector2d& center) const = 0;
  // Exact pieces only: the cutoff of a sweep for `center` (see SweepCutoff),
  // with a computed preimage `anchor_model` of it; none for other maps.
  virtual std::optional<SweepCutoff> MakeCutoff(const Eigen::Vector2d& anchor_model, const Eigen::Vector2d& center,
                                                double threshold) const {
    (void)anchor_model, (void)center, (void)threshold;
    return std::nullopt;
  }
  // Computes, with every thread, what the enclosures above need first (the
  // BiLipNet's weight bounds). Engines call it before their parallel loops:
  // computed lazily inside one loop task, it would run on that task's thread
  // while the others wait for it.
  virtual void Prepare() const {}

 protected:
  explicit MapEnclosure(const DiffeoMap& map) : map_(map) {}

 private:
  const DiffeoMap& map_;
};

class ReluBiLipNetEnclosure final : public MapEnclosure {
 public:
  // `weights`, when given, are the net's weight bounds (they depend on the
  // model only; callers that have them skip the computation).
  explicit ReluBiLipNetEnclosure(const BiLipNet& net, const WeightErrorBounds* weights = nullptr);

  const BiLipNet& net() const { return net_; }
  // Rigorous bounds on the rounding of the effective weights (computed on
  // the first call, thread-safe).
  const WeightErrorBounds& weights() const;
  // A lower bound of the exact map's structural mu_g = prod mu_k.
  double StructuralMuLower() const;

  bool exact_pieces() const override { return true; }
  std::vector<SegmentPiece> EncloseSegment(const ModelSegment& s, double t_lo, double t_hi,
                                           const SweepOptions& options = {},
                                           SweepStats* stats = nullptr) const override;
  std::vector<SegmentPiece> EncloseSegmentIntervals(const ModelSegment& s,
                                                    const std::vector<std::pair<double, double>>& intervals,
                                                    const SweepOptions& options = {},
                                                    SweepStats* stats = nullptr) const override;
  PointBound EnclosePoint(const Eigen::Vector2d& x_model, double input_error = 0) const override;
  double PreimageRadius(const Eigen::Vector2d& x_model, const Eigen::Vector2d& center) const override;
  std::optional<SweepCutoff> MakeCutoff(const Eigen::Vector2d& anchor_model, const Eigen::Vector2d& center,
                                        double threshold) const override {
    return MakeSweepCutoff(net_, weights(), anchor_model, center, threshold);
  }
  void Prepare() const override { weights(); }

 private:
  const BiLipNet& net_;
  mutable std::once_flag weights_once_;
  mutable std::optional<WeightErrorBounds> own_weights_;
  mutable const WeightErrorBounds* weights_ = nullptr;
};

class ShearMapEnclosure final : public MapEnclosure {
 public:
  explicit ShearMapEnclosure(const DiffeoMap& shear) : MapEnclosure(shear) {}
  bool exact_pieces() const override { return false; }
  std::vector<SegmentPiece> EncloseSegment(const ModelSegment& s, double t_lo, double t_hi,
                                           const SweepOptions& options = {},
                                           SweepStats* stats = nullptr) const override;
  PointBound EnclosePoint(const Eigen::Vector2d& x_model, double input_error = 0) const override;
  double PreimageRadius(const Eigen::Vector2d& x_model, const Eigen::Vector2d& center) const override;

  // Rigorous enclosure of phi'(x1) = h'(x1) x1 + h(x1) for x1 in [lo, hi]
  // (the Jacobian is [[1, 0], [phi'(x1), 1]]).
  static std::pair<double, double> PhiPrimeRange(double lo, double hi);
};

}  // namespace diffeocert::verify
