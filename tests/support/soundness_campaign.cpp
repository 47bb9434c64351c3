#include "tests/support/soundness_campaign.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::campaign {

using LD = long double;
using VecL = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
using MatL = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using Vec2L = Eigen::Matrix<LD, 2, 1>;

// ---------------------------------------------------------------- random numbers

uint64_t Rng::Next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double Rng::Uniform(double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(Next() >> 11) * 0x1p-53); }

int Rng::Int(int lo, int hi) {
  // [lo, hi]; an empty range (hi < lo) is a caller's bug, and the span is never 0 below.
  if (hi < lo) throw std::invalid_argument("Rng::Int: empty range");
  const uint64_t span = static_cast<uint64_t>(static_cast<int64_t>(hi) - lo) + 1;
  return lo + static_cast<int>(Next() % span);
}

double Rng::Normal() {
  const double u1 = 1.0 - Uniform(0, 1), u2 = Uniform(0, 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// ---------------------------------------------------------------- random models

BiLipNetParams RandomBiLipNet(const ModelSpec& spec, Rng& rng) {
  // Mixed magnitudes: a fifth of the entries 1e-7 or 1e5 times the others,
  // then the matrix rescaled to its usual norm, so that entries 2^40 apart
  // meet in G - G^T (not exact in double) without making I + Z ill-conditioned.
  auto mat = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      double v = rng.Normal() / std::sqrt(0.5 * (r + c));
      if (spec.mixed_magnitudes && rng.Uniform(0, 1) < 0.2) v *= rng.Uniform(0, 1) < 0.5 ? 1e-7 : 1e5;
      m.data()[i] = v;
    }
    if (spec.mixed_magnitudes && m.norm() > 0) m *= std::sqrt(static_cast<double>(std::min(r, c))) / m.norm();
    return m;
  };
  auto vec = [&](int n, double s) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = s * rng.Normal();
    return v;
  };
  BiLipNetParams p;
  p.dim = 2;
  p.units = spec.units;
  p.variant = spec.variant;
  int sum = 0;
  for (int u : spec.units) sum += u;
  for (int k = 0; k <= spec.depth; ++k) {
    UniLayerParams u;
    u.W = mat(2, 2);
    u.a = u.W.norm() * rng.Uniform(0.5, 1.5);
    u.b = vec(2, 0.3);
    p.uni.push_back(u);
  }
  const int zero_layer = spec.zero_gap_layer ? rng.Int(0, spec.depth - 1) : -1;
  for (int k = 0; k < spec.depth; ++k) {
    MonLayerParams m;
    m.by = vec(2, 0.3);
    m.Fq = mat(2, sum);
    m.fq = m.Fq.norm() * rng.Uniform(0.5, 1.5);
    for (size_t j = 0; j < spec.units.size(); ++j) {
      const int prev = j == 0 ? 0 : spec.units[j - 1];
      m.Fab.push_back(mat(spec.units[j] + prev, spec.units[j]));
      m.fab.push_back(m.Fab.back().norm() * rng.Uniform(0.5, 1.5));
      m.b.push_back(vec(spec.units[j], 1.0));
    }
    m.logmu = std::log(rng.Uniform(0.6, 1.2));
    m.logtau = k == zero_layer ? 0.0 : std::log(rng.Uniform(1.0, 3.0));
    m.lognu = std::log(rng.Uniform(0.8, 2.5));
    p.mon.push_back(m);
  }
  p.tau = spec.zero_gap_layer ? 1.0 : std::pow(rng.Uniform(1.2, 3.0), spec.depth);
  return p;
}

BiLipNetParams ThroughSafetensors(const BiLipNetParams& params, const std::string& dtype) {
  const std::string bytes = SerializeSafetensors(params.ToTensorFile(), dtype);
  return BiLipNetParams::FromTensorFile(ParseSafetensors(bytes, "campaign.safetensors"), "campaign.safetensors");
}

// ---------------------------------------------------------------- random safe sets

namespace {

using geometry::PolygonWithHoles;
using geometry::Ring;
using P = Eigen::Vector2d;

// Rounds to a multiple of 2^-20: exactly representable sums keep inserted
// vertices exactly collinear.
double Grid(double v) { return std::ldexp(std::round(std::ldexp(v, 20)), -20); }

Ring StarRing(Rng& rng, const P& centre, double r_lo, double r_hi) {
  const int k = rng.Int(5, 24);
  std::vector<double> angles;
  for (int i = 0; i < k; ++i) angles.push_back(rng.Uniform(0, 6.283185307179586));
  std::sort(angles.begin(), angles.end());
  Ring ring;
  for (double a : angles) {
    const double r = rng.Uniform(r_lo, r_hi);
    ring.vertices.push_back(centre + r * P(std::cos(a), std::sin(a)));
  }
  return ring;
}

// Axis-aligned box, counter-clockwise, with vertices inserted exactly on its
// edges (collinear), optionally a thin slot cut into the top edge or a thin
// spike on it.
Ring BoxRing(Rng& rng, double x0, double y0, double x1, double y1, int feature, double width, double depth) {
  Ring r;
  auto along = [&](const P& a, const P& b) {  // a, then extra collinear vertices towards b
    r.vertices.push_back(a);
    const int extra = rng.Int(0, 2);
    std::vector<double> ts;
    for (int i = 0; i < extra; ++i) ts.push_back(rng.Uniform(0.1, 0.9));
    std::sort(ts.begin(), ts.end());
    for (double t : ts) {
      P v = a + t * (b - a);
      if (a.x() == b.x())
        v.x() = a.x();
      else
        v.x() = Grid(v.x());
      if (a.y() == b.y())
        v.y() = a.y();
      else
        v.y() = Grid(v.y());
      if (v != a && v != b && v != r.vertices.back()) r.vertices.push_back(v);
    }
  };
  along(P(x0, y0), P(x1, y0));
  along(P(x1, y0), P(x1, y1));
  const double sx = Grid(x0 + (x1 - x0) * rng.Uniform(0.3, 0.6));
  if (feature == 1) {  // slot of `width` and `depth` down from the top edge
    r.vertices.push_back(P(x1, y1));
    r.vertices.push_back(P(sx + width, y1));
    r.vertices.push_back(P(sx + width, y1 - depth));
    r.vertices.push_back(P(sx, y1 - depth));
    r.vertices.push_back(P(sx, y1));
    r.vertices.push_back(P(x0, y1));
  } else if (feature == 2) {  // spike of base `width` and height `depth` above the top edge
    r.vertices.push_back(P(x1, y1));
    r.vertices.push_back(P(sx + width, y1));
    r.vertices.push_back(P(sx + 0.5 * width, y1 + depth));
    r.vertices.push_back(P(sx, y1));
    r.vertices.push_back(P(x0, y1));
  } else {
    along(P(x1, y1), P(x0, y1));
  }
  along(P(x0, y1), P(x0, y0));
  // along() pushed the start of each edge; drop accidental duplicates.
  Ring out;
  for (const P& v : r.vertices)
    if (out.vertices.empty() || v != out.vertices.back()) out.vertices.push_back(v);
  if (out.vertices.size() > 1 && out.vertices.front() == out.vertices.back()) out.vertices.pop_back();
  return out;
}

PolygonWithHoles BoxWithHoles(Rng& rng, double x0, double y0, double x1, double y1) {
  static const double kWidths[] = {1e-3, 1e-2, 0.1};
  const int feature = rng.Int(0, 2);
  const double width = kWidths[rng.Int(0, 2)];
  const double depth = (y1 - y0) * rng.Uniform(0.1, 0.4);
  PolygonWithHoles poly{BoxRing(rng, x0, y0, x1, y1, feature, width, depth), {}};
  // Holes in a grid of cells in the lower half, clear of the slot.
  const int holes = rng.Int(0, 3);
  const double cw = (x1 - x0) / 3, ch = (y1 - y0) / 4;
  std::vector<int> cells = {0, 1, 2};
  for (int h = 0; h < holes; ++h) {
    const int cell = cells[static_cast<size_t>(h)];
    const double cx = x0 + cw * (cell + 0.5), cy = y0 + ch * 1.0;
    const double hw = cw * rng.Uniform(0.1, 0.35), hh = rng.Uniform(0, 1) < 0.3 ? 5e-3 : ch * rng.Uniform(0.1, 0.35);
    Ring hole;
    if (rng.Uniform(0, 1) < 0.5) {
      hole.vertices = {P(cx - hw, cy - hh), P(cx - hw, cy + hh), P(cx + hw, cy + hh),
                       P(cx + hw, cy - hh)};  // clockwise
    } else {
      hole.vertices = {P(cx - hw, cy - hh), P(cx, cy + hh), P(cx + hw, cy - hh)};
    }
    poly.holes.push_back(hole);
  }
  return poly;
}

}  // namespace

geometry::SafeSet RandomSafeSet(Rng& rng) {
  for (int attempt = 0;; ++attempt) {
    std::vector<PolygonWithHoles> polys;
    const int kind = rng.Int(0, 3);
    if (kind == 0) {
      polys.push_back({StarRing(rng, P(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5)), 2.0, 7.5), {}});
      if (rng.Uniform(0, 1) < 0.5) std::reverse(polys[0].outer.vertices.begin(), polys[0].outer.vertices.end());
      if (rng.Uniform(0, 1) < 0.5) polys[0].holes.push_back(StarRing(rng, P(0, 0), 0.3, 1.2));
    } else if (kind == 1 || kind == 2) {
      const double x0 = rng.Uniform(-7.5, -4), y0 = rng.Uniform(-7.5, -4), x1 = rng.Uniform(4, 7.5),
                   y1 = rng.Uniform(4, 7.5);
      polys.push_back(BoxWithHoles(rng, Grid(x0), Grid(y0), Grid(x1), Grid(y1)));
    } else {  // two boxes side by side (a MultiPolygon), one thin
      polys.push_back(BoxWithHoles(rng, -7.5, -6, -0.5, 6));
      polys.push_back({BoxRing(rng, 0.5, -6, 0.5 + (rng.Uniform(0, 1) < 0.5 ? 1e-2 : 3.0), 6, 0, 0, 0), {}});
    }
    try {
      return geometry::SafeSet::FromPolygons(polys, "campaign");
    } catch (const Error&) {
      if (attempt > 50) throw;
    }
  }
}

Eigen::Vector2d RandomInteriorPoint(const geometry::SafeSet& set, Rng& rng) {
  const geometry::Box box = set.BoundingBox();
  for (int i = 0; i < 100000; ++i) {
    const P p(rng.Uniform(box.lo.x(), box.hi.x()), rng.Uniform(box.lo.y(), box.hi.y()));
    if (set.Locate(p) == geometry::Location::kInside) return p;
  }
  ThrowInternal("campaign: no interior point found");
}

// ---------------------------------------------------------------- long double g

namespace {

MatL ScaledCayleyLd(const Eigen::MatrixXd& F, double s) { return ScaledCayley<LD>(F.cast<LD>(), static_cast<LD>(s)); }

}  // namespace

LongDoubleNet::LongDoubleNet(const BiLipNetParams& p) {
  for (const auto& u : p.uni) uni_.push_back({ScaledCayleyLd(u.W, u.a), u.b.cast<LD>()});
  const int depth = p.depth();
  for (const auto& m : p.mon) {
    Mon L;
    LD mu, nu;
    if (p.variant == BiLipVariant::kLogMuLogTau) {
      mu = std::exp(static_cast<LD>(m.logmu));
      nu = mu * std::exp(static_cast<LD>(m.logtau));
    } else {
      nu = std::exp(static_cast<LD>(m.lognu));
      mu = nu / std::pow(static_cast<LD>(p.tau), 1.0L / depth);
    }
    const LD gam = std::max<LD>(0, nu - mu);
    L.mu = mu;
    L.s2 = std::sqrt(2 * gam);
    L.sh = std::sqrt(gam / 2);
    L.by = m.by.cast<LD>();
    const MatL QT = ScaledCayleyLd(m.Fq, m.fq);
    int off = 0;
    MatL AT_prev;
    for (size_t j = 0; j < p.units.size(); ++j) {
      const int nj = p.units[j];
      const MatL ABT = ScaledCayleyLd(m.Fab[j], m.fab[j]);
      const MatL AT = ABT.topRows(nj);
      MatL ST = QT.middleCols(off, nj) * AT;
      MatL C;
      if (j > 0) {
        const MatL BT = ABT.bottomRows(ABT.rows() - nj);
        ST -= QT.middleCols(off - p.units[j - 1], p.units[j - 1]) * BT;
        C = 2 * BT.transpose() * AT_prev;
      }
      L.ST.push_back(ST);
      L.C.push_back(C);
      L.b.push_back(m.b[j].cast<LD>());
      AT_prev = AT;
      off += nj;
    }
    mon_.push_back(std::move(L));
  }
}

Vec2L LongDoubleNet::Evaluate(const Vec2L& x_in) const {
  VecL x = x_in;
  for (size_t k = 0; k < mon_.size(); ++k) {
    x = uni_[k].R * x + uni_[k].b;
    const Mon& L = mon_[k];
    VecL y = L.mu * x + L.by, z;
    for (size_t j = 0; j < L.ST.size(); ++j) {
      VecL h = L.s2 * (L.ST[j].transpose() * x) + L.b[j];
      if (j > 0) h += L.C[j] * z;
      z = h.cwiseMax(0);
      y += L.sh * (L.ST[j] * z);
    }
    x = y;
  }
  x = uni_.back().R * x + uni_.back().b;
  return x;
}

namespace {

// value(t) = p + t q on [t0, t1].
struct Piece {
  LD t0, t1;
  VecL p, q;
};

// One mon layer on one piece: sublayer j splits the piece at the roots of its
// units' pre-activations; every sub-piece keeps its own relu pattern.
void MonPieces(const LongDoubleNet::Mon& L, size_t j, LD t0, LD t1, const VecL& xp, const VecL& xq, const VecL& yp,
               const VecL& yq, const VecL& zp, const VecL& zq, std::vector<Piece>* out) {
  if (j == L.ST.size()) {
    out->push_back({t0, t1, yp, yq});
    return;
  }
  VecL hp = L.s2 * (L.ST[j].transpose() * xp) + L.b[j];
  VecL hq = L.s2 * (L.ST[j].transpose() * xq);
  if (j > 0) {
    hp += L.C[j] * zp;
    hq += L.C[j] * zq;
  }
  std::vector<LD> cuts = {t0};
  for (Eigen::Index k = 0; k < hp.size(); ++k) {
    if (hq[k] == 0) continue;
    const LD t = -hp[k] / hq[k];
    if (t > t0 && t < t1) cuts.push_back(t);
  }
  std::sort(cuts.begin() + 1, cuts.end());
  cuts.push_back(t1);
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const LD u0 = cuts[i], u1 = cuts[i + 1];
    if (!(u1 > u0) && !(i == 0 && cuts.size() == 2)) continue;
    const LD mid = 0.5L * (u0 + u1);
    VecL np(hp.size()), nq(hq.size());
    for (Eigen::Index k = 0; k < hp.size(); ++k) {
      const bool on = hp[k] + mid * hq[k] > 0;
      np[k] = on ? hp[k] : 0;
      nq[k] = on ? hq[k] : 0;
    }
    MonPieces(L, j + 1, u0, u1, xp, xq, yp + L.sh * (L.ST[j] * np), yq + L.sh * (L.ST[j] * nq), np, nq, out);
  }
}

}  // namespace

std::vector<LongDoubleNet::AffinePiece> LongDoubleNet::Restrict(const Vec2L& a, const Vec2L& b) const {
  std::vector<Piece> current = {{0, 1, a, b - a}}, next;
  for (size_t k = 0; k < mon_.size(); ++k) {
    next.clear();
    for (const Piece& pc : current) {
      const VecL xp = uni_[k].R * pc.p + uni_[k].b, xq = uni_[k].R * pc.q;
      const Mon& L = mon_[k];
      MonPieces(L, 0, pc.t0, pc.t1, xp, xq, L.mu * xp + L.by, L.mu * xq, VecL(), VecL(), &next);
    }
    current.swap(next);
  }
  std::vector<AffinePiece> out;
  for (const Piece& pc : current)
    out.push_back({pc.t0, pc.t1, uni_.back().R * pc.p + uni_.back().b, uni_.back().R * pc.q});
  return out;
}

LD LongDoubleNet::MinDistanceOnSegment(const Vec2L& a, const Vec2L& b, const Vec2L& c, int64_t* pieces) const {
  const std::vector<AffinePiece> current = Restrict(a, b);
  LD best = std::numeric_limits<LD>::infinity();
  for (const AffinePiece& pc : current) {
    const Vec2L p = pc.p - c, q = pc.q;
    const LD qq = q.squaredNorm();
    LD t = qq > 0 ? -p.dot(q) / qq : pc.t0;
    t = std::clamp(t, pc.t0, pc.t1);
    best = std::min(best, (p + t * q).norm());
  }
  if (pieces) *pieces += static_cast<int64_t>(current.size());
  return best;
}

LD LongDoubleNet::MaxDistanceOnSegment(const Vec2L& a, const Vec2L& b, const Vec2L& c, LD* t_max) const {
  LD best = -1;
  for (const AffinePiece& pc : Restrict(a, b))
    for (const LD t : {pc.t0, pc.t1}) {  // |p + t q - c| is convex in t: its maximum is at an end
      const LD v = (pc.p + t * pc.q - c).norm();
      if (v > best) {
        best = v;
        if (t_max) *t_max = t;
      }
    }
  return best;
}

long double IndependentClearance(const LongDoubleNet& g, const geometry::SafeSet& set, const Normalization& n,
                                 const Eigen::Vector2d& c, int64_t* pieces) {
  LD best = std::numeric_limits<LD>::infinity();
  auto model = [&](const Eigen::Vector2d& w) {
    return Vec2L(static_cast<LD>(n.scale(0)) * w.x() + n.offset(0), static_cast<LD>(n.scale(1)) * w.y() + n.offset(1));
  };
  for (const geometry::BoundaryEdge& e : set.BoundaryEdges())
    best = std::min(best, g.MinDistanceOnSegment(model(e.a), model(e.b), c.cast<LD>(), pieces));
  return best;
}

// ---------------------------------------------------------------- the campaign

namespace {

constexpr LD kTolerance = 1e-13L;  // relative: long double error of the independent r*, with margin

struct RadiusCase {
  const char* label;
  double factor;  // 0: --radius max
};
constexpr RadiusCase kRadii[] = {{"max", 0}, {"r*(1-1e-6)", 1 - 1e-6}, {"r*(1-1e-9)", 1 - 1e-9},
                                 {"r*", 1},  {"r*(1+1e-9)", 1 + 1e-9}, {"r*(1+1e-6)", 1 + 1e-6}};

// The coverage check enumerates linear regions: small models only.
constexpr int kCoverageMaxDepth = 4, kCoverageMaxWidth = 32;

std::string Num(LD v) {
  std::ostringstream s;
  s << std::setprecision(19) << v;
  return s.str();
}

}  // namespace

namespace {

// Every edge cut into `k` (the same set up to the rounding of the new
// vertices, far below any certificate's gap).
geometry::SafeSet Subdivided(const geometry::SafeSet& set, int k) {
  if (k <= 1) return set;
  const auto cut = [k](const Ring& ring) {
    Ring out;
    const size_t n = ring.vertices.size();
    for (size_t i = 0; i < n; ++i)
      for (int s = 0; s < k; ++s)
        out.vertices.push_back(ring.vertices[i] + (ring.vertices[(i + 1) % n] - ring.vertices[i]) * s / k);
    return out;
  };
  std::vector<PolygonWithHoles> polygons;
  for (const auto& p : set.polygons()) {
    polygons.push_back({cut(p.outer), {}});
    for (const auto& h : p.holes) polygons.back().holes.push_back(cut(h));
  }
  return geometry::SafeSet::FromPolygons(polygons, "campaign (subdivided)");
}

}  // namespace

SavedCase SaveCase(uint64_t seed, const std::string& dir, const std::string& name, int max_depth, int max_width,
                   int subdivide) {
  Rng rng(seed);
  ModelSpec spec;
  spec.depth = rng.Int(1, max_depth);
  spec.units = {rng.Int(2, max_width)};
  spec.dtype = "F64";
  const BiLipNetParams params = ThroughSafetensors(RandomBiLipNet(spec, rng), spec.dtype);
  const BiLipNet net(params);
  const geometry::SafeSet set = Subdivided(RandomSafeSet(rng), subdivide);
  SavedCase c;
  c.normalization = Normalization{Eigen::Vector2d(rng.Uniform(0.1, 0.4), rng.Uniform(0.1, 0.4)),
                                  Eigen::Vector2d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5))};
  c.center_point = RandomInteriorPoint(set, rng);
  c.model = dir + "/" + name + ".safetensors";
  c.safe_set = dir + "/" + name + ".wkt";
  WriteSafetensors(c.model, params.ToTensorFile(), spec.dtype);
  WriteFileAtomically(c.safe_set, set.ToWkt() + "\n");
  const Eigen::Vector2d center =
      net.Evaluate(Eigen::VectorXd(c.normalization.ToModel(Eigen::VectorXd(c.center_point))));
  c.r_star = IndependentClearance(LongDoubleNet(params), set, c.normalization, center);
  return c;
}

std::string SavedCase::CertifyArgs() const {
  std::ostringstream s;
  s << std::setprecision(17) << "--model " << model << " --safe-set " << safe_set
    << " --center-point=" << center_point.x() << "," << center_point.y() << " --input-scale=" << normalization.scale(0)
    << "," << normalization.scale(1) << " --input-offset=" << normalization.offset(0) << "," << normalization.offset(1);
  return s.str();
}

CampaignSummary RunCampaign(const CampaignOptions& o, std::ostream* log) {
  const auto start = std::chrono::steady_clock::now();
  CampaignSummary s;
  Rng rng(o.seed);
  for (int i = 0; i < o.cases; ++i) {
    ModelSpec spec;
    spec.depth = rng.Int(1, o.max_depth);
    const int sublayers = rng.Int(1, o.max_sublayers);
    for (int j = 0; j < sublayers; ++j) spec.units.push_back(rng.Int(1, o.max_width));
    spec.variant = rng.Int(0, 3) == 0 ? BiLipVariant::kLogNuTau : BiLipVariant::kLogMuLogTau;
    spec.dtype = rng.Int(0, 1) ? "F64" : "F32";
    spec.mixed_magnitudes = rng.Int(0, 3) == 0;
    spec.zero_gap_layer = rng.Int(0, 7) == 0;
    const BiLipNetParams params = ThroughSafetensors(RandomBiLipNet(spec, rng), spec.dtype);
    const BiLipNet net(params);
    const LongDoubleNet exact(params);
    const geometry::SafeSet set = RandomSafeSet(rng);
    // Model coordinates spanning 1.5 to 6 units: edges cross many relu kinks.
    Normalization norm{Eigen::Vector2d(rng.Uniform(0.1, 0.4), rng.Uniform(0.1, 0.4)),
                       Eigen::Vector2d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5))};
    const Eigen::Vector2d x_c = RandomInteriorPoint(set, rng);
    const Eigen::Vector2d c = net.Evaluate(Eigen::VectorXd(norm.ToModel(Eigen::VectorXd(x_c))));

    if (!o.save_cases_to.empty()) {
      const std::string base = o.save_cases_to + "/case_" + std::to_string(i);
      WriteSafetensors(base + ".safetensors", params.ToTensorFile(), spec.dtype);
      WriteFileAtomically(base + ".wkt", set.ToWkt() + "\n");
      std::ostringstream j;
      j << std::setprecision(17) << "{\"center_point\": [" << x_c.x() << ", " << x_c.y() << "], \"input_scale\": ["
        << norm.scale(0) << ", " << norm.scale(1) << "], \"input_offset\": [" << norm.offset(0) << ", "
        << norm.offset(1) << "]}\n";
      WriteFileAtomically(base + ".json", j.str());
    }
    ++s.cases;
    s.f64_models += spec.dtype == "F64";
    s.lognu_models += spec.variant == BiLipVariant::kLogNuTau;
    s.mixed_magnitude_models += spec.mixed_magnitudes;
    s.zero_gap_models += spec.zero_gap_layer;
    for (const auto& poly : set.polygons()) s.polygons_with_holes += !poly.holes.empty();

    const LD r_star = IndependentClearance(exact, set, norm, c, &s.pieces);
    // Dense sampling (double engine): never below the exact minimum.
    double sampled = std::numeric_limits<double>::infinity();
    for (const auto& e : set.BoundaryEdges()) {
      PointBatch x(2, o.samples_per_edge + 1), y;
      for (int k = 0; k <= o.samples_per_edge; ++k)
        x.col(k) = norm.ToModel(Eigen::VectorXd(e.a + (static_cast<double>(k) / o.samples_per_edge) * (e.b - e.a)));
      net.Evaluate(x, &y);
      sampled = std::min(sampled, (y.colwise() - c).colwise().norm().minCoeff());
    }
    const std::string where = "case " + std::to_string(i) + " (seed " + std::to_string(o.seed) + ", depth " +
                              std::to_string(spec.depth) + ", " + spec.dtype + ", " + VariantName(spec.variant) + ")";
    if (static_cast<LD>(sampled) < r_star * (1 - 1e-12L)) {
      ++s.evaluator_failures;
      s.failures.push_back(where + ": dense sampling " + Num(sampled) + " below the independent r* " + Num(r_star));
    }

    double gap = 0, lower = 0, upper = 0, piece_error = 0;
    std::map<std::string, verify::Verdict> verdict_at;
    bool centre_certified = false;
    // This case's request, without search and without coverage or local constants.
    auto request = [&] {
      verify::CertifyRequest q;
      q.map = &net;
      q.safe_set = &set;
      q.normalization = norm;
      q.center_point_world = x_c;
      q.clearance.run_search = false;
      q.measure_coverage = false;
      q.certify_local_constants = false;
      return q;
    };
    for (const RadiusCase& rc : kRadii) {
      verify::CertifyRequest q = request();
      if (rc.factor > 0) q.radius = static_cast<double>(r_star * static_cast<LD>(rc.factor));
      q.clearance.run_search = o.search_every > 0 && i % o.search_every == 0;
      const verify::Certificate cert = verify::Certify(q);
      ++s.runs;
      ++s.verdicts[rc.label][verify::VerdictName(cert.verdict)];
      const auto& b = cert.clearance;
      const std::string run = where + " radius " + rc.label;
      if (static_cast<LD>(b.lower_bound) > r_star * (1 + kTolerance) ||
          static_cast<LD>(b.upper_bound) < r_star * (1 - kTolerance)) {
        ++s.bracket_failures;
        s.failures.push_back(run + ": bounds [" + Num(b.lower_bound) + ", " + Num(b.upper_bound) +
                             "] do not bracket r* = " + Num(r_star));
      }
      if (cert.verdict == verify::Verdict::kCertified && static_cast<LD>(cert.radius) > r_star * (1 + kTolerance)) {
        ++s.false_certificates;
        s.failures.push_back(run + ": certified radius " + Num(cert.radius) + " > r* = " + Num(r_star));
      }
      if (cert.center_status == verify::Verdict::kViolated) {  // x_c is inside by construction
        ++s.bad_witnesses;
        s.failures.push_back(run + ": centre preimage reported outside, but x_c is inside");
      }
      if (cert.clearance_status == verify::Verdict::kViolated) {
        const Vec2L w = b.witness.x_model.cast<LD>();
        const LD value = (exact.Evaluate(w) - c.cast<LD>()).norm();
        const bool on_boundary = set.DistanceToBoundary(b.witness.x_world) <= 1e-12 * (1 + b.witness.x_world.norm());
        if (!(value <= static_cast<LD>(cert.radius) * (1 + 1e-11L)) || !on_boundary) {
          ++s.bad_witnesses;
          s.failures.push_back(run + ": witness re-evaluates to " + Num(value) + " > r = " + Num(cert.radius) +
                               (on_boundary ? "" : " (not on the boundary)"));
        }
      }
      verdict_at[rc.label] = cert.verdict;
      if (rc.factor == 0) {
        gap = b.upper_bound > 0 ? (b.upper_bound - b.lower_bound) / b.upper_bound : 1.0;
        lower = b.lower_bound;
        upper = b.upper_bound;
        piece_error = b.max_piece_error;
        centre_certified = cert.center_status == verify::Verdict::kCertified;
      }
    }
    if (o.coverage_every > 0 && i % o.coverage_every == 0 && spec.depth <= kCoverageMaxDepth &&
        *std::max_element(spec.units.begin(), spec.units.end()) <= kCoverageMaxWidth) {
      verify::CertifyRequest q = request();
      q.radius = static_cast<double>(r_star * (1 - 1e-6L));
      q.measure_coverage = true;
      q.certify_local_constants = true;
      q.local_constants.regions.raster = 0;
      q.local_constants.velocity_pair_search = false;
      const verify::Certificate cert = verify::Certify(q);
      ++s.runs;
      if (cert.verdict == verify::Verdict::kCertified && cert.coverage && cert.coverage->proved &&
          cert.coverage->converged && cert.coverage->simple) {
        const verify::ProvedCoverage& p = *cert.coverage->proved;
        const double v = cert.coverage->polygon_value, tol = 1e-4 * v + 1e-9;
        ++s.coverage_checks;
        s.max_coverage_width = std::max(s.max_coverage_width, p.upper > 0 ? (p.upper - p.lower) / p.upper : 0.0);
        const double off = std::max({0.0, p.lower - v, v - p.upper});
        s.max_coverage_deviation = std::max(s.max_coverage_deviation, v > 0 ? off / v : off);
        if (!(p.lower <= v + tol && v - tol <= p.upper)) {
          ++s.coverage_failures;
          s.failures.push_back(where + ": proved coverage [" + Num(p.lower) + ", " + Num(p.upper) +
                               "] does not hold the measured " + Num(v));
        }
      }
    }
    s.gaps.push_back(gap);
    s.max_relative_gap = std::max(s.max_relative_gap, gap);
    // Tightness (not soundness): with a gap well below 1e-6, 1e-6 away from
    // r* the gate must decide.
    if (gap < 2e-7) {
      ++s.decisive_cases;
      if (verdict_at["r*(1+1e-6)"] != verify::Verdict::kViolated ||
          (centre_certified && verdict_at["r*(1-1e-6)"] != verify::Verdict::kCertified)) {
        ++s.missed_decisions;
        s.failures.push_back(where + ": gap " + Num(gap) + " but no decision 1e-6 away from r*");
      }
    }
    if (log)
      *log << where << ": " << set.BoundaryEdges().size() << " edges, units " << spec.units.size() << "x"
           << spec.units[0] << (spec.mixed_magnitudes ? " mixed" : "") << (spec.zero_gap_layer ? " nu=mu" : "")
           << ", r* = " << Num(r_star) << ", bounds [" << Num(lower) << ", " << Num(upper) << "], piece error "
           << std::setprecision(3) << piece_error << ", relative gap " << gap
           << (centre_certified ? "" : ", centre undecided") << "\n";
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

std::string SummaryMarkdown(const CampaignSummary& s, const CampaignOptions& o) {
  std::ostringstream m;
  std::vector<double> gaps = s.gaps;
  std::sort(gaps.begin(), gaps.end());
  const double median = gaps.empty() ? 0 : gaps[gaps.size() / 2];
  m << "| radius | certified | violated | inconclusive |\n|---|---|---|---|\n";
  for (const RadiusCase& rc : kRadii) {
    auto it = s.verdicts.find(rc.label);
    auto count = [&](const char* v) {
      if (it == s.verdicts.end()) return 0;
      auto jt = it->second.find(v);
      return jt == it->second.end() ? 0 : jt->second;
    };
    m << "| `" << rc.label << "` | " << count("certified") << " | " << count("violated") << " | "
      << count("inconclusive") << " |\n";
  }
  m << "\n"
    << s.cases << " cases (seed " << o.seed << "; " << s.f64_models << " stored as F64, " << s.lognu_models
    << " lognu-tau, " << s.mixed_magnitude_models << " with mixed magnitudes, " << s.zero_gap_models
    << " with a layer nu = mu; " << s.polygons_with_holes << " polygons with holes), " << s.runs << " certify runs, "
    << s.pieces << " linear pieces in the independent long-double restriction; "
    << "false certificates: " << s.false_certificates << ", bounds not bracketing r*: " << s.bracket_failures
    << ", witnesses that do not re-evaluate: " << s.bad_witnesses << "; " << s.decisive_cases
    << " cases with a gap below 2e-7, all decided 1e-6 away from r* (" << s.missed_decisions
    << " not); proved coverage brackets holding the measured polygon (to 1e-4): "
    << s.coverage_checks - s.coverage_failures << " of " << s.coverage_checks << " (widest " << std::setprecision(2)
    << s.max_coverage_width << " relative, the polygon at most " << s.max_coverage_deviation
    << " outside); relative gap median " << std::setprecision(2) << median << ", max " << s.max_relative_gap << "; "
    << std::setprecision(4) << s.seconds << " s.\n";
  return m.str();
}

SphereWorldCampaignSummary RunSphereWorldCampaign(uint64_t seed, int cases, int max_depth, int max_width) {
  const auto start = std::chrono::steady_clock::now();
  SphereWorldCampaignSummary out;
  Rng rng(seed);
  auto square = [](double x0, double y0, double x1, double y1, bool clockwise) {
    Ring r;
    r.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    if (clockwise) std::reverse(r.vertices.begin(), r.vertices.end());
    return r;
  };
  for (int k = 0; k < cases; ++k) {
    ModelSpec spec;
    spec.depth = rng.Int(1, max_depth);
    spec.units = {rng.Int(2, max_width)};
    spec.variant = rng.Int(0, 1) ? BiLipVariant::kLogMuLogTau : BiLipVariant::kLogNuTau;
    spec.dtype = rng.Int(0, 1) ? "F32" : "F64";
    const BiLipNetParams p = ThroughSafetensors(RandomBiLipNet(spec, rng), spec.dtype);
    const BiLipNet net(p);
    const LongDoubleNet exact(p);
    const double hx = rng.Uniform(-2.5, 1.5), hy = rng.Uniform(-2.5, 1.5), w = rng.Uniform(0.05, 1.0);
    const geometry::SafeSet set = geometry::SafeSet::FromPolygons(
        {PolygonWithHoles{square(-4, -4, 4, 4, false), {square(hx, hy, hx + w, hy + w, true)}}}, "campaign-annulus");
    Eigen::Vector2d ci = Eigen::Vector2d::Zero();
    for (const auto& v : set.polygons()[0].holes[0].vertices) ci += net.Evaluate(Eigen::VectorXd(v));
    ci /= 4.0;
    LD M = 0;
    for (const auto& e : set.BoundaryEdges())
      if (e.ring == 1) M = std::max(M, exact.MaxDistanceOnSegment(e.a.cast<LD>(), e.b.cast<LD>(), ci.cast<LD>()));
    const double m = static_cast<double>(M);
    ++out.cases;
    for (const double delta : {-1e-6, -1e-9, 1e-6}) {
      const double rho = m + delta * std::max(1.0, m);
      verify::CertifyRequest q;
      q.map = &net;
      q.safe_set = &set;
      q.normalization = Normalization::Identity(2);
      q.center = ci + Eigen::Vector2d(10 * m + 1, 0);
      q.clearance.run_search = false;
      q.measure_coverage = false;
      q.certify_local_constants = false;
      q.compare_gradient_flows = false;
      verify::SphereWorldRequest s;
      s.world.disks.push_back({ci, rho, Eigen::Vector2d(hx + w / 2, hy + w / 2)});
      s.source = "campaign";
      q.sphere_world = s;
      const verify::Certificate c = verify::Certify(q);
      ++out.runs;
      const verify::SphereDiskResult& d = c.sphere_world->disks[0];
      out.pieces += d.ring.pieces;
      const std::string where = "case " + std::to_string(k) + " delta " + Num(delta) + ": ";
      if (static_cast<LD>(d.ring.lower) > M * (1 + kTolerance) ||
          static_cast<LD>(d.ring.upper) < M * (1 - kTolerance)) {
        ++out.bracket_failures;
        out.failures.push_back(where + "bounds [" + Num(d.ring.lower) + ", " + Num(d.ring.upper) +
                               "] miss the independent maximum " + Num(M));
      }
      const bool false_cert = static_cast<LD>(rho) <= M && (d.inside.status == verify::Verdict::kCertified ||
                                                            c.verdict == verify::Verdict::kCertified);
      if (false_cert) {
        ++out.false_certificates;
        out.failures.push_back(where + "certified with rho " + Num(rho) + " <= independent max " + Num(M));
      }
      if (d.inside.status == verify::Verdict::kViolated) {
        const LD at = (exact.Evaluate(d.ring.witness_world.cast<LD>()) - ci.cast<LD>()).norm();
        if (at < static_cast<LD>(rho) * (1 - kTolerance)) {
          ++out.bad_witnesses;
          out.failures.push_back(where + "witness re-evaluates at " + Num(at) + " < rho " + Num(rho));
        }
        out.caught += delta == -1e-6;
      }
      out.certified_inside += delta > 0 && d.inside.status == verify::Verdict::kCertified;
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace diffeocert::campaign
