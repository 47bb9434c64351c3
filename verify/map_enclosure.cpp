#include <diffeocert/verify/map_enclosure.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {
constexpr double u = kUnitRoundoff;
}  // namespace

double NormalizationError(const Normalization& n, const Eigen::Vector2d& w) {
  // x_model = scale * x + offset: two roundings per coordinate.
  return Gamma(2) * (n.scale.cwiseAbs().cwiseProduct(w.cwiseAbs()) + n.offset.cwiseAbs()).norm();
}

ModelSegment ToModelSegment(const geometry::BoundaryEdge& e, const Normalization& n) {
  ModelSegment m;
  m.a = n.ToModel(Eigen::VectorXd(e.a));
  m.b = n.ToModel(Eigen::VectorXd(e.b));
  // The segment between the rounded endpoints is within the larger endpoint error.
  m.input_error = RoundUp(std::max(NormalizationError(n, e.a), NormalizationError(n, e.b)), 4);
  return m;
}

std::unique_ptr<MapEnclosure> MapEnclosure::For(const DiffeoMap& map, const WeightErrorBounds* weights) {
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map))
    return std::make_unique<ReluBiLipNetEnclosure>(*net, weights);
  if (dynamic_cast<const ShearMap*>(&map)) return std::make_unique<ShearMapEnclosure>(map);
  ThrowUsageError("no sound enclosure for map kind '" + map.kind() + "' (supported: bilipnet, shear)");
}

// ---------------------------------------------------------------- relu BiLipNet

std::vector<SegmentPiece> MapEnclosure::EncloseSegmentIntervals(const ModelSegment& s,
                                                                const std::vector<std::pair<double, double>>& intervals,
                                                                const SweepOptions& options, SweepStats* stats) const {
  std::vector<SegmentPiece> out;
  for (const auto& [t_lo, t_hi] : intervals) {
    std::vector<SegmentPiece> part = EncloseSegment(s, t_lo, t_hi, options, stats);
    out.insert(out.end(), std::make_move_iterator(part.begin()), std::make_move_iterator(part.end()));
  }
  return out;
}

ReluBiLipNetEnclosure::ReluBiLipNetEnclosure(const BiLipNet& net, const WeightErrorBounds* weights)
    : MapEnclosure(net), net_(net), weights_(weights) {}

const WeightErrorBounds& ReluBiLipNetEnclosure::weights() const {
  std::call_once(weights_once_, [&] {
    // Isolated: the bounds' own parallel loop must not, while this thread
    // waits for it, run a task of an enclosing loop that calls weights()
    // again (a second call_once on this thread would deadlock).
    if (!weights_) tbb::this_task_arena::isolate([&] { weights_ = &own_weights_.emplace(BoundWeightErrors(net_)); });
  });
  return *weights_;
}

double ReluBiLipNetEnclosure::StructuralMuLower() const {
  const WeightErrorBounds& w = weights();
  double mu = 1;
  for (int k = 0; k < net_.depth(); ++k) mu *= (net_.mon_layers()[k].mu - w.mon[k].mu);
  return RoundDown(mu, 2 * net_.depth() + 2);
}

std::vector<SegmentPiece> ReluBiLipNetEnclosure::EncloseSegment(const ModelSegment& s, double t_lo, double t_hi,
                                                                const SweepOptions& options, SweepStats* stats) const {
  return SweepSegment(net_, weights(), s.a, s.b, t_lo, t_hi, s.input_error, options, stats);
}

std::vector<SegmentPiece> ReluBiLipNetEnclosure::EncloseSegmentIntervals(
    const ModelSegment& s, const std::vector<std::pair<double, double>>& intervals, const SweepOptions& options,
    SweepStats* stats) const {
  return SweepSegmentIntervals(net_, weights(), s.a, s.b, intervals, s.input_error, options, stats);
}

PointBound ReluBiLipNetEnclosure::EnclosePoint(const Eigen::Vector2d& x, double input_error) const {
  const SoundValue v = SoundEvaluate(net_, weights(), x, input_error);
  return {v.value, v.error};
}

double ReluBiLipNetEnclosure::PreimageRadius(const Eigen::Vector2d& x, const Eigen::Vector2d& center) const {
  // |x* - x| <= |g(x) - c| / mu_g for the exact map (mu_g of the exact layers).
  const PointBound v = EnclosePoint(x, 0);
  return RoundUp(((v.value - center).norm() + v.error) / StructuralMuLower(), 6);
}

// ---------------------------------------------------------------- shear map

std::vector<SegmentPiece> ShearMapEnclosure::EncloseSegment(const ModelSegment& e, double t_lo, double t_hi,
                                                            const SweepOptions&, SweepStats*) const {
  // Taylor enclosure of g on x(t) = a + t d, |t - t_mid| <= h.
  const double t_mid = 0.5 * (t_lo + t_hi);
  const double h = RoundUp(0.5 * (t_hi - t_lo), 3) + 2 * u * std::abs(t_mid);
  const Eigen::Vector2d d = e.b - e.a;
  const Eigen::Vector2d c = e.a + t_mid * d;
  const double c1 = c.x();
  const double r1 = h * std::abs(d.x());  // |x1 - c1| <= r1
  const double xmax = std::abs(c1) + r1;
  // |phi''| = |h''(x) x + 2 h'(x)| <= 27 |x| + 20 on the interval.
  const double M2 = 27.0 * xmax + 20.0;
  SegmentPiece p;
  p.t_mid = t_mid;
  p.h = h;
  p.c = Eigen::Vector2d(c1, ShearMap::Phi(c1) + c.y());
  p.l = Eigen::Vector2d(d.x(), ShearMap::PhiPrime(c1) * d.x() + d.y());
  // libm sin/cos are within 1 ulp; 16u per term covers them and the sums.
  const double phi_err = 16 * u * (3 * std::abs(c1) + 3 * c1 * c1 + std::abs(c.y()) + 1);
  const double dphi_err = 16 * u * (16 * std::abs(c1) + 6) * std::abs(d.x()) * h + 4 * u * std::abs(d.y()) * h;
  // Input rounding: |phi'| = |h' x + h| <= 10|x| + 3 + 3|x|, so g is (13 xmax + 5)-Lipschitz here.
  const double lip = 13 * xmax + 5;
  const double input = lip * (e.input_error + 2 * u * (e.a.norm() + std::abs(t_mid) * d.norm()) + u * d.norm() * h);
  p.error = RoundUp(0.5 * M2 * r1 * r1 + phi_err + dphi_err + input, 8);
  return {p};
}

PointBound ShearMapEnclosure::EnclosePoint(const Eigen::Vector2d& x, double input_error) const {
  const SegmentPiece p = EncloseSegment(ModelSegment{x, x, input_error}, 0.0, 0.0)[0];
  return {p.c, p.error};
}

double ShearMapEnclosure::PreimageRadius(const Eigen::Vector2d& x, const Eigen::Vector2d& center) const {
  // Exact inverse x1 = c1, x2 = c2 - phi(c1): only rounding separates it from x.
  const double c1 = center.x();
  const Eigen::Vector2d exact_inv(c1, center.y() - ShearMap::Phi(c1));
  const double inv_err = 16 * u * (std::abs(center.y()) + 3 * std::abs(c1) + 3 * c1 * c1 + 1);
  return RoundUp((exact_inv - x).norm() + inv_err, 4);
}

std::pair<double, double> ShearMapEnclosure::PhiPrimeRange(double lo, double hi) {
  DC_THROW_UNLESS(lo <= hi);
  // phi'(x) = phi'(mid) + phi''(xi)(x - mid), |phi''| <= 27 |x| + 20.
  const double mid = 0.5 * (lo + hi);
  const double half = RoundUp(std::max(hi - mid, mid - lo), 2);
  const double xmax = std::max(std::abs(lo), std::abs(hi));
  const double value = ShearMap::PhiPrime(mid);
  // phi' = h' x + h with |h'| <= 10, |h| <= 3 + 3|x|: libm within 1 ulp, 16u per term.
  const double err = 16 * u * (13 * std::abs(mid) + 6) + RoundUp((27.0 * xmax + 20.0) * half, 4);
  // The final sums round by <= u (|value| + E): covered by the 2u |value| and RoundUp's margin.
  const double E = RoundUp(err, 2) + 2 * u * std::abs(value);
  return {value - E, value + E};
}

}  // namespace diffeocert::verify
