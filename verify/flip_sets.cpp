#include <diffeocert/verify/flip_sets_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>

#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify::regions {

// The layer Jacobian with the units of `flip` (ambiguous units of that layer,
// in creation order) flipped: J + sum_u s_u eps_u, eps_u = (1 - 2 d_u) p_u',
// p_u' = r_u + sum_{earlier v in flip} c_uv eps_v.
Approx2 FlippedLayer(const LayerJacobian& layer, const std::vector<Ambiguous>& amb,
                     const std::vector<Region::Cross>& cross, const std::vector<int>& flip) {
  Approx2 J{layer.J, layer.error};
  thread_local std::vector<Eigen::RowVector2d> eps;
  thread_local std::vector<double> eps_err;
  eps.resize(flip.size());
  eps_err.resize(flip.size());
  for (size_t a = 0; a < flip.size(); ++a) {
    const Ambiguous& x = amb[flip[a]];
    Eigen::RowVector2d p = x.r;
    double pe = x.r_error;
    for (int q = x.cross_begin; q < x.cross_end; ++q) {
      const Region::Cross& cq = cross[q];
      const auto it = std::find(flip.begin(), flip.begin() + static_cast<std::ptrdiff_t>(a), cq.from);
      if (it == flip.begin() + static_cast<std::ptrdiff_t>(a)) continue;
      const size_t b = static_cast<size_t>(it - flip.begin());
      p += cq.c * eps[b];
      pe += std::abs(cq.c) * eps_err[b] + cq.error * (eps[b].norm() + eps_err[b]) +
            2 * u * std::abs(cq.c) * eps[b].norm();
    }
    eps[a] = x.on ? Eigen::RowVector2d(-p) : p;
    eps_err[a] = Up(pe + 2 * u * p.norm());
    J.m += x.s * eps[a];
    J.e += x.s.norm() * eps_err[a] + x.s_error * (eps[a].norm() + eps_err[a]) + 2 * u * x.s.norm() * eps[a].norm();
  }
  J.e = Up(J.e + 2 * u * J.m.norm(), 4);
  return J;
}

FlipBounds FlipSets::Bound(const Region& g, const std::vector<int>& live, const std::vector<const Eigen::Matrix2d*>& M,
                           const std::vector<double>& eps, const ProductBounds& base, const CellGeometry& geo,
                           const std::vector<Eigen::Vector2d>& z) {
  const bool meets = geo.meets;
  const double max_dist = geo.max_dist;
  geo_now_ = &geo;
  z_now_ = &z;
  FlipBounds fb;
  const size_t k = live.size();
  // Pairwise compatibility: both units can be on their other side at one point.
  std::vector<char>& ok_flat = ok_;  // k x k, row-major (scratch member)
  ok_flat.assign(k * k, 1);
  auto ok = [&](size_t a, size_t b) -> char& { return ok_flat[a * k + b]; };
  auto flip_form = [&](const Ambiguous& a) {
    // Flippable where pre_exact has the other sign: baseline on -> form <= tol; off -> -form <= tol.
    AffineFunction2 f = a.form;
    if (!a.on) {
      f.value = -f.value;
      f.gradient = -f.gradient;
    }
    return f;
  };
  auto constraint = [&](size_t a) {
    const Ambiguous& x = g.ambiguous[live[a]];
    return std::pair<AffineFunction2, double>{flip_form(x), x.tolerance};
  };
  for (size_t a = 0; a < k; ++a)
    for (size_t b = a + 1; b < k; ++b) {
      const std::array<std::pair<AffineFunction2, double>, 2> pair = {constraint(a), constraint(b)};
      ok(a, b) = ok(b, a) = JointlyFeasible(g.cell, pair.data(), pair.size());
    }
  // Triples, on demand (Helly: pairs and triples with the cell refute any set).
  std::map<std::array<int, 3>, bool> triples;
  auto triple_ok = [&](int a, int b, int c) {
    std::array<int, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    auto it = triples.find(key);
    if (it != triples.end()) return it->second;
    const std::array<std::pair<AffineFunction2, double>, 3> three = {constraint(key[0]), constraint(key[1]),
                                                                     constraint(key[2])};
    const bool f = JointlyFeasible(g.cell, three.data(), three.size());
    triples.emplace(key, f);
    return f;
  };
  // Enumerate compatible sets (cliques) depth-first, each set once.
  std::vector<int> set;
  int64_t visited = 0;
  bool overflow = false;
  std::vector<Approx2> flipped(g.layers.size());
  std::function<void(size_t)> dfs = [&](size_t start) {
    for (size_t a = start; a < k && !overflow; ++a) {
      bool compatible = true;
      for (int b : set) compatible &= ok(a, static_cast<size_t>(b)) != 0;
      for (size_t p = 0; p < set.size() && compatible; ++p)
        for (size_t q = p + 1; q < set.size() && compatible; ++q)
          compatible &= triple_ok(static_cast<int>(a), set[p], set[q]);
      if (!compatible) continue;
      set.push_back(static_cast<int>(a));
      if (++visited > ctx_.options.max_flip_sets) {
        overflow = true;
        return;
      }
      Evaluate(g, live, set, M, eps, base, meets, max_dist, constraint, &fb);
      dfs(a + 1);
      set.pop_back();
    }
  };
  dfs(0);
  out_->flip_sets += visited;
  if (overflow) {
    // Too many patterns: every layer pattern has mu_k <= sigma(J_k) <= nu_k (BiLipNet construction).
    ++out_->fallback;
    double mu = 1, nu = 1;
    for (int q = 0; q < ctx_.net->depth(); ++q) {
      mu *= ctx_.net->mon_layers()[q].mu - ctx_.w->mon[q].mu;
      nu *= ctx_.w->mon[q].nu_upper;
    }
    const double lo = RoundDown(mu, 2 * ctx_.net->depth() + 2), hi = Up(nu, 2 * ctx_.net->depth() + 2);
    fb.sigma_max_upper = std::max(fb.sigma_max_upper, hi);
    if (meets) {
      fb.xp_sigma_min_lower = std::min(fb.xp_sigma_min_lower, lo);
      fb.xp_sigma_max_upper = std::max(fb.xp_sigma_max_upper, hi);
      fb.xp_velocity = std::max(fb.xp_velocity, Up((ctx_.radius + max_dist) / lo));
    }
  }
  return fb;
}

// Bounds of one flip set (indices into `live`).
template <typename Constraint>
void FlipSets::Evaluate(const Region& g, const std::vector<int>& live, const std::vector<int>& set,
                        const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps,
                        const ProductBounds& base, bool meets, double max_dist, const Constraint& constraint,
                        FlipBounds* fb) {
  // Layers touched by the set (scratch members: no allocation per set).
  std::vector<int>& layers = layers_;
  layers.clear();
  for (int a : set) {
    const int L = g.ambiguous[live[a]].layer;
    if (std::find(layers.begin(), layers.end(), L) == layers.end()) layers.push_back(L);
  }
  std::vector<const Eigen::Matrix2d*>& Mf = Mf_;
  std::vector<double>& ef = ef_;
  Mf = M;
  ef = eps;
  std::vector<Approx2>& storage = storage_;
  storage.resize(layers.size());
  std::vector<size_t>& changed = changed_;
  std::vector<double>& delta = delta_;  // ||J'_exact - J_exact|| bounds of the changed layers
  changed.clear();
  delta.clear();
  for (size_t t = 0; t < layers.size(); ++t) {
    std::vector<int>& flip = flip_;
    flip.clear();
    for (int a : set)
      if (g.ambiguous[live[a]].layer == layers[t]) flip.push_back(live[a]);
    std::sort(flip.begin(), flip.end());  // creation order = sublayer order
    size_t pos = 0;
    while (!(g.layers[pos].mon && g.layers[pos].layer == layers[t])) ++pos;
    storage[t] = FlippedLayer(g.layers[pos], g.ambiguous, g.cross, flip);
    Mf[pos] = &storage[t].m;
    ef[pos] = storage[t].e;
    changed.push_back(pos);
    delta.push_back(Up((storage[t].m - g.layers[pos].J).norm() + storage[t].e + eps[pos]));
  }
  // Cheap screen, one changed layer t: G_S,exact - G_exact = S_ex (J'_t,ex - J_t,ex) Q_ex
  // exactly, with |S_ex| <= |S_{t+1}| + (sum_{j>t} Weyl_j) / sigma_min(Q_{t+1}) + h.o.
  // (S_ex - S = sum_j S_{j+1} D_j M_{j-1..t+1}, and |M_{j-1..t+1}| <= |Q_j| / sigma_min(Q_{t+1}))
  // and |Q_ex| alike. Several changed layers: always the precise bound.
  double up_crude = kInf, lo_crude = -kInf;
  if (changed.size() == 1) {
    // G_S = G + S (J'_t - J_t) Q, all factors computed: its singular values lie
    // within the errors of G, of S and Q (first order, as above: S_ex - S =
    // sum_{j>t} S_{j+1} D_j M_{j-1..t+1} with |M_{j-1..t+1}| <= |Q_j| / sigma_min(Q_{t+1}))
    // and of J'_t - J_t; the rounding of the 2 x 2 products and sums.
    const size_t t = changed[0], D = M.size();
    double after = 0, before = 0;
    for (size_t q = t + 1; q < D; ++q) after += base.first[q];
    for (size_t q = 0; q < t; ++q) before += base.first[q];
    const double eS = (t + 1 < D ? after / base.sQ_min[t + 1] : 0.0) + base.higher_any;
    const double eQ = (t > 0 ? before / base.sS_min[t - 1] : 0.0) + base.higher_any;
    const Eigen::Matrix2d dJ = storage[0].m - g.layers[t].J;
    const double ndJ = dJ.norm() * (1 + 4 * u), edJ = storage[0].e + eps[t] + 2 * u * ndJ;
    const Eigen::Matrix2d GS = base.G + base.S[t] * dJ * base.Q[t];
    const double nS = base.nS[t], nQ = base.nQ[t];
    const double direct = nS * ndJ * nQ;
    const double err = Up(base.error + (nS + eS) * (ndJ + edJ) * (nQ + eQ) - direct * (1 - 8 * u) +
                              Gamma(8) * (direct + base.G.norm() + GS.norm()),
                          8);
    const auto [smax, smin] = SingularValues2(GS);
    up_crude = Up(smax * (1 + 16 * u) + err, 2);
    lo_crude = RoundDown(smin * (1 - 16 * u) - err, 2);
    crude_.G = GS;
    crude_.sigma_min = smin;
    crude_.error = err;
  } else {
    // Several changed layers: the product in double with its Weyl bound.
    crude_ = BoundProductFast(Mf, ef);
    up_crude = crude_.sigma_max_upper;
    lo_crude = crude_.sigma_min_lower;
  }
  crude_.sigma_min_lower = std::max(0.0, lo_crude);
  // A set matters only if it can move an aggregate: beyond what the tile's
  // regions (baselines included) already contribute and beyond the sampled hints.
  const double hull_max = std::max(ctx_.sigma_max_hull_hint, out_->sigma_max_hull_upper);
  const double xp_max = std::max(ctx_.sigma_max_hint, out_->sigma_max_upper);
  const double xp_min = std::min(ctx_.sigma_min_hint, out_->sigma_min_lower);
  const double xp_vel = std::max(ctx_.velocity_hint, out_->velocity_upper);
  const bool matters_max = up_crude > hull_max || (meets && up_crude > xp_max);
  // The simple velocity bound first; the tight one (long double) only where it could matter.
  double vel = meets && lo_crude > 0 ? Up((ctx_.radius + max_dist) / lo_crude) : meets ? kInf : 0.0;
  if (meets && vel > xp_vel) vel = VelocityBound(ctx_, crude_, *geo_now_, *z_now_);
  const bool matters_min = meets && (lo_crude < xp_min || vel > xp_vel);
  double up = up_crude, lo = std::max(0.0, lo_crude);
  if (matters_max || matters_min) {
    const ProductBounds pb = BoundProduct(Mf, ef);
    ++out_->flip_sets_precise;
    up = pb.sigma_max_upper;
    lo = pb.sigma_min_lower;
    if (meets) vel = VelocityBound(ctx_, pb, *geo_now_, *z_now_);
  }
  fb->sigma_max_upper = std::max(fb->sigma_max_upper, up);
  // For X' the set counts only if its flips can happen at a point of X' (the
  // cell's image near the ball): refuted against any half-plane containing the ball.
  if (!meets) return;
  const bool extreme = up > xp_max || lo < xp_min || vel > xp_vel;
  if (!extreme) {  // moves nothing: the aggregates already cover it
    fb->xp_sigma_max_upper = std::max(fb->xp_sigma_max_upper, up);
    fb->xp_sigma_min_lower = std::min(fb->xp_sigma_min_lower, lo);
    fb->xp_velocity = std::max(fb->xp_velocity, vel);
    return;
  }
  cs_.clear();
  for (int a : set) cs_.push_back(constraint(static_cast<size_t>(a)));
  if (!MayMeetBall(g, cs_)) return;
  fb->xp_sigma_max_upper = std::max(fb->xp_sigma_max_upper, up);
  fb->xp_sigma_min_lower = std::min(fb->xp_sigma_min_lower, lo);
  fb->xp_velocity = std::max(fb->xp_velocity, vel);
}

bool FlipSets::MayMeetBall(const Region& g, const std::vector<std::pair<AffineFunction2, double>>& cs) const {
  if (geo_now_->inside) return true;
  ConvexCell part = g.cell;
  for (const auto& [f, t] : cs) {
    const double shift = Up(t + f.gradient.norm() * (1 + 2 * u) * part.inflation, 4);
    AffineFunction2 h = f;
    h.value = std::nextafter(f.value - shift, -kInf);  // <= f.value - shift exactly
    CellSplit s = SplitCell(part, h);
    if (!s.nonpositive) return false;  // h > 0 on the polygon: f > t on the inflated part
    part = std::move(*s.nonpositive);
  }
  std::vector<Eigen::Vector2d> z;
  z.reserve(part.vertices.size());
  for (const auto& v : part.vertices) z.push_back(g.c + g.A * (v - ctx_.x0));
  return !ProvablyMissesBall(ctx_, z, ImageSpread(ctx_, g, part.inflation, RadiusAbout(part, ctx_.x0)));
}

}  // namespace diffeocert::verify::regions
