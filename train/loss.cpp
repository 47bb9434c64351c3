#include <diffeocert/train/loss.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/portable_random.h>
#include <diffeocert/train/data_generation.h>
#include <diffeocert/train/sphere_world_training.h>

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Primal columns per work item: fixed (not derived from the thread count) so
// the floating-point summation order, and hence the result, never depends on it.
constexpr int kChunk = 128;

int Chunks(int count) { return (count + kChunk - 1) / kChunk; }

template <typename Fn>
void ForEachChunk(int chunks, bool parallel, Fn&& fn) {
  if (parallel && chunks > 1) {
    tbb::parallel_for(0, chunks, fn);
  } else {
    for (int c = 0; c < chunks; ++c) fn(c);
  }
}

// Sums per-chunk gradients in chunk order (deterministic).
void AddInOrder(std::vector<WeightGradient>& parts, WeightGradient* grad) {
  for (auto& p : parts) *grad += p;
}

// ---------------------------------------------------------------------------
// The paper's hinge loss on the columns `idx`, weights w_i * scale.
struct HingeSums {
  double safe = 0, unsafe = 0, disks = 0;
  int safe_violations = 0, unsafe_violations = 0;
};

HingeSums HingeLoss(const DifferentiableBiLipNet& net, const PreparedData& p, const int* idx, int count, double scale,
                    double disks_share, WeightGradient* grad, bool parallel) {
  const int n = net.dim();
  Tape goal_tape;
  MatrixXd goal_y;
  net.Forward(p.goal, &goal_y, grad ? &goal_tape : nullptr);
  const VectorXd ys = goal_y.col(0);
  // Sphere world: the disks' centres c_h = g(p_h), forwarded apart from the
  // goal so that without disks every operation is today's.
  const bool sphere = p.sphere_world();
  const int K = sphere ? static_cast<int>(p.disk_radius.size()) : 0;
  Tape disk_tape;
  MatrixXd centers;
  if (sphere) net.Forward(p.disk_points, &centers, grad ? &disk_tape : nullptr);
  const MatrixXd crel = sphere ? MatrixXd(centers.colwise() - ys) : MatrixXd();  // c_h - g(x*)
  const double m = p.disk_margin;
  const int chunks = Chunks(count);
  std::vector<HingeSums> part(chunks);
  std::vector<WeightGradient> part_grad(grad ? chunks : 0);
  std::vector<VectorXd> part_dgoal(grad ? chunks : 0);
  std::vector<MatrixXd> part_dcenters(grad && sphere ? chunks : 0);
  ForEachChunk(chunks, parallel, [&](int c) {
    const int begin = c * kChunk, len = std::min(kChunk, count - begin);
    MatrixXd x(n, len);
    for (int i = 0; i < len; ++i) x.col(i) = p.x.col(idx[begin + i]);
    Tape tape;
    MatrixXd y;
    net.Forward(x, &y, grad ? &tape : nullptr);
    y.colwise() -= ys;
    const VectorXd v = y.colwise().squaredNorm().transpose() / (2.0 * n);
    VectorXd dv(len);
    HingeSums& b = part[c];
    // Sphere world: dL/dg(x) and dL/dc_h of the disk terms.
    MatrixXd ddisk, dcenters;
    if (sphere && grad) {
      ddisk = MatrixXd::Zero(n, len);
      dcenters = MatrixXd::Zero(n, K);
    }
    for (int i = 0; i < len; ++i) {
      const int k = idx[begin + i];
      const double w = p.w[k] * scale;
      double h;
      if (p.safe[k]) {
        h = std::max(v[i] - p.c[k], 0.0);
        b.safe += w * h * h;
        bool violated = h > 0;
        dv[i] = 2.0 * w * h;
        for (int d = 0; sphere && d < K; ++d) {
          // Outside every disk: max(rho + m - |z - c|, 0)^2.
          const Eigen::Vector2d r = y.col(i) - crel.col(d);
          const double dist = r.norm();
          violated = violated || dist <= p.disk_radius[d];
          const double hd = std::max(p.disk_radius[d] + m - dist, 0.0);
          if (!(hd > 0)) continue;
          const double wd = w;  // the safe samples' own weight
          b.safe += wd * hd * hd;
          if (grad && dist > 0) {
            const Eigen::Vector2d g = (-2.0 * wd * hd / dist) * r;
            ddisk.col(i) += g;
            dcenters.col(d) -= g;
          }
        }
        b.safe_violations += violated;
      } else if (sphere && p.disk[k] >= 0) {
        // A hole's sample: inside its disk, max(|z - c| - (rho - m), 0)^2.
        const int d = p.disk[k];
        const Eigen::Vector2d r = y.col(i) - crel.col(d);
        const double dist = r.norm();
        const double hd = std::max(dist - (p.disk_radius[d] - m), 0.0);
        const double wd = w * p.disk_weight;
        b.unsafe += wd * hd * hd;
        b.unsafe_violations += dist >= p.disk_radius[d];
        dv[i] = 0;
        if (grad && hd > 0) {
          const Eigen::Vector2d g = (2.0 * wd * hd / dist) * r;
          ddisk.col(i) += g;
          dcenters.col(d) -= g;
        }
      } else {
        h = std::max(p.c[k] - v[i], 0.0);
        b.unsafe += w * h * h;
        b.unsafe_violations += v[i] < 1.0;
        dv[i] = -2.0 * w * h;
      }
    }
    if (!grad) return;
    // V = |y - y*|^2 / (2n): dV/dy = (y - y*) / n; y* gets minus the sum.
    MatrixXd dy = y.array().rowwise() * (dv.transpose().array() / n);
    part_dgoal[c] = -dy.rowwise().sum();
    if (sphere) {
      dy += ddisk;
      part_dcenters[c] = dcenters;
    }
    part_grad[c] = net.ZeroWeightGradient();
    net.Backward(tape, dy, &part_grad[c]);
  });
  HingeSums total;
  VectorXd dgoal = VectorXd::Zero(n);
  MatrixXd dcenters = MatrixXd::Zero(n, K);
  for (int c = 0; c < chunks; ++c) {
    total.safe += part[c].safe;
    total.unsafe += part[c].unsafe;
    total.safe_violations += part[c].safe_violations;
    total.unsafe_violations += part[c].unsafe_violations;
    if (grad) dgoal += part_dgoal[c];
    if (grad && sphere) dcenters += part_dcenters[c];
  }
  Tape probe_tape;
  MatrixXd dprobes;
  if (sphere) {
    // The radii r_h the model will record, each with the probe it comes from
    // (-1: the planned rho_h).
    MatrixXd probes;
    const int P = static_cast<int>(p.probe_points.cols());  // 0: disk_penalty "planned"
    if (P > 0) net.Forward(p.probe_points, &probes, grad ? &probe_tape : nullptr);
    VectorXd r = p.disk_radius;
    std::vector<int> r_from(K, -1);
    for (int j = 0; j < P; ++j) {
      const int d = p.probe_disk[j];
      const double reach = (probes.col(j) - centers.col(d)).norm() + m;
      if (reach > r[d]) {
        r[d] = reach;
        r_from[d] = j;
      }
    }
    VectorXd dr = VectorXd::Zero(K);  // dP/dr_h, carried to the probes below
    const double w = p.disk_weight * disks_share;
    for (int a = 0; a < K; ++a) {
      const Eigen::Vector2d ra = crel.col(a);
      const double da = ra.norm();
      // Inside the training ball.
      const double hb = std::max(da + r[a] + m - p.ball_radius, 0.0);
      total.disks += w * hb * hb;
      if (grad && hb > 0) {
        if (da > 0) {
          const Eigen::Vector2d g = (2.0 * w * hb / da) * ra;
          dcenters.col(a) += g;
          dgoal -= g;
        }
        dr[a] += 2.0 * w * hb;
      }
      // The goal's image outside the disk: certify needs a point of Z whose
      // preimage is in the safe set, and takes g(x*) (a hole next to the goal
      // otherwise grows a disk over it).
      const double hg = p.disks_as_recorded ? std::max(r[a] + m - da, 0.0) : 0.0;
      total.disks += w * hg * hg;
      if (grad && hg > 0) {
        if (da > 0) {
          const Eigen::Vector2d g = (-2.0 * w * hg / da) * ra;
          dcenters.col(a) += g;
          dgoal -= g;
        }
        dr[a] += 2.0 * w * hg;
      }
      // Disjoint closures, with the margin.
      for (int b = a + 1; b < K; ++b) {
        const Eigen::Vector2d rab = centers.col(a) - centers.col(b);
        const double dab = rab.norm();
        const double hp = std::max(r[a] + r[b] + m - dab, 0.0);
        total.disks += w * hp * hp;
        if (grad && hp > 0) {
          if (dab > 0) {
            const Eigen::Vector2d g = (-2.0 * w * hp / dab) * rab;
            dcenters.col(a) += g;
            dcenters.col(b) -= g;
          }
          dr[a] += 2.0 * w * hp;
          dr[b] += 2.0 * w * hp;
        }
      }
    }
    if (grad) {
      // r_h = |g(probe) - c_h| + m at its probe.
      dprobes = MatrixXd::Zero(n, P);
      for (int a = 0; a < K; ++a) {
        const int j = r_from[a];
        if (j < 0 || dr[a] == 0) continue;
        const Eigen::Vector2d u = probes.col(j) - centers.col(a);
        const double nu = u.norm();
        if (!(nu > 0)) continue;
        dprobes.col(j) += (dr[a] / nu) * u;
        dcenters.col(a) -= (dr[a] / nu) * u;
      }
    }
  }
  if (grad) {
    AddInOrder(part_grad, grad);
    net.Backward(goal_tape, dgoal, grad);
    if (sphere) {
      net.Backward(disk_tape, dcenters, grad);
      if (dprobes.size() > 0) net.Backward(probe_tape, dprobes, grad);
    }
  }
  return total;
}

// [x | e_1 | e_2]: the primal columns and unit tangents for the full Jacobian.
MatrixXd WithJacobianTangents(const MatrixXd& x) {
  const int n = static_cast<int>(x.rows());
  const Eigen::Index N = x.cols();
  MatrixXd in = MatrixXd::Zero(n, N * (1 + n));
  in.leftCols(N) = x;
  for (int c = 0; c < n; ++c) in.row(c).segment(N * (1 + c), N).setOnes();
  return in;
}

// ---------------------------------------------------------------------------
// Distortion penalty (TrainConfig::distortion_*), gradient scaled by `weight`.
double Distortion(const DifferentiableBiLipNet& net, const MatrixXd& x, double target, double weight,
                  WeightGradient* grad, bool parallel) {
  DC_THROW_UNLESS(net.dim() == 2 && x.rows() == 2);
  const int K = static_cast<int>(x.cols());
  if (K == 0) return 0;
  const int chunks = Chunks(K);
  std::vector<Tape> tapes(chunks);
  // Per point: G = [[a, b], [c, d]] and its singular values.
  VectorXd a(K), b(K), c(K), d(K);
  ForEachChunk(chunks, parallel, [&](int ch) {
    const int begin = ch * kChunk, len = std::min(kChunk, K - begin);
    MatrixXd out;
    net.Forward(WithJacobianTangents(x.middleCols(begin, len)), len, &out, grad ? &tapes[ch] : nullptr);
    for (int i = 0; i < len; ++i) {
      a[begin + i] = out(0, len + i);
      c[begin + i] = out(1, len + i);
      b[begin + i] = out(0, 2 * len + i);
      d[begin + i] = out(1, 2 * len + i);
    }
  });
  VectorXd lmax(K), lmin(K), smax(K), smin(K);
  double mean = 0;
  for (int i = 0; i < K; ++i) {
    SingularValues2x2(a[i], b[i], c[i], d[i], &smax[i], &smin[i]);
    DC_THROW_UNLESS(smin[i] > 0);  // a BiLipNet's Jacobian is invertible
    lmax[i] = std::log(smax[i]);
    lmin[i] = std::log(smin[i]);
    mean += 0.5 * (lmax[i] + lmin[i]);
  }
  mean /= K;
  const double h = 0.5 * std::log(target);
  double penalty = 0, dmean = 0;
  VectorXd A(K), B(K);
  for (int i = 0; i < K; ++i) {
    A[i] = std::max(lmax[i] - mean - h, 0.0);
    B[i] = std::max(mean - lmin[i] - h, 0.0);
    penalty += A[i] * A[i] + B[i] * B[i];
    dmean += -2.0 * A[i] + 2.0 * B[i];
  }
  penalty /= K;
  if (!grad) return penalty;
  dmean *= weight / K;
  std::vector<WeightGradient> parts(chunks);
  ForEachChunk(chunks, parallel, [&](int ch) {
    const int begin = ch * kChunk, len = std::min(kChunk, K - begin);
    MatrixXd dout = MatrixXd::Zero(2, 3 * static_cast<Eigen::Index>(len));
    for (int i = 0; i < len; ++i) {
      const int k = begin + i;
      const double dlmax = weight * 2.0 * A[k] / K + dmean / (2.0 * K);
      const double dlmin = -weight * 2.0 * B[k] / K + dmean / (2.0 * K);
      // s_max = Q + R, s_min = Q - R with Q = |(E, H)|, R = |(F, Gq)|,
      // E = (a + d)/2, F = (a - d)/2, Gq = (c + b)/2, H = (c - b)/2.
      const double dQ = dlmax / smax[k] + dlmin / smin[k];
      const double dR = dlmax / smax[k] - dlmin / smin[k];
      const double E = 0.5 * (a[k] + d[k]), F = 0.5 * (a[k] - d[k]);
      const double Gq = 0.5 * (c[k] + b[k]), H = 0.5 * (c[k] - b[k]);
      const double Q = std::hypot(E, H), R = std::hypot(F, Gq);
      const double dE = Q > 0 ? dQ * E / Q : 0, dH = Q > 0 ? dQ * H / Q : 0;
      // At R = 0 (G conformal) R is not differentiable; 0 is a subgradient.
      const double dF = R > 0 ? dR * F / R : 0, dG = R > 0 ? dR * Gq / R : 0;
      dout(0, len + i) = 0.5 * (dE + dF);      // da
      dout(1, 2 * len + i) = 0.5 * (dE - dF);  // dd
      dout(1, len + i) = 0.5 * (dG + dH);      // dc
      dout(0, 2 * len + i) = 0.5 * (dG - dH);  // db
    }
    parts[ch] = net.ZeroWeightGradient();
    net.Backward(tapes[ch], dout, &parts[ch]);
  });
  AddInOrder(parts, grad);
  return penalty;
}

// ---------------------------------------------------------------------------
// Demonstration loss over the pairs `idx`: mean (1 - cos angle(G u, z* - z)),
// gradient scaled by `weight`.
double Demo(const DifferentiableBiLipNet& net, const Demonstrations& demos, const int* idx, int count, double weight,
            WeightGradient* grad, bool parallel) {
  DC_THROW_UNLESS(net.dim() == 2);
  if (count == 0) return 0;
  const int chunks = Chunks(count);
  std::vector<double> part(chunks, 0.0);
  std::vector<WeightGradient> parts(grad ? chunks : 0);
  ForEachChunk(chunks, parallel, [&](int ch) {
    const int begin = ch * kChunk, len = std::min(kChunk, count - begin);
    // [x | x* | u | 0]: 2 len primal columns, one tangent block.
    MatrixXd in = MatrixXd::Zero(2, 4 * static_cast<Eigen::Index>(len));
    for (int i = 0; i < len; ++i) {
      const int k = idx[begin + i];
      in.col(i) = demos.start.col(k);
      in.col(len + i) = demos.goal.col(k);
      in.col(2 * len + i) = demos.direction.col(k);
    }
    Tape tape;
    MatrixXd out;
    net.Forward(in, 2 * len, &out, grad ? &tape : nullptr);
    MatrixXd dout;
    if (grad) dout = MatrixXd::Zero(2, out.cols());
    for (int i = 0; i < len; ++i) {
      const Eigen::Vector2d av = out.col(2 * len + i);           // G u
      const Eigen::Vector2d bv = out.col(len + i) - out.col(i);  // z* - z
      const double na = av.norm(), nb = bv.norm();
      DC_THROW_UNLESS(na > 0);
      if (!(nb > 0)) continue;  // start maps onto the goal: no direction to match
      const double cosine = av.dot(bv) / (na * nb);
      part[ch] += 1.0 - cosine;
      if (!grad) continue;
      const double s = weight / count;
      const Eigen::Vector2d da = -s * (bv / nb - cosine * av / na) / na;
      const Eigen::Vector2d db = -s * (av / na - cosine * bv / nb) / nb;
      for (int r = 0; r < 2; ++r) {  // per entry: fixed-size into dynamic columns trips -Warray-bounds
        dout(r, 2 * len + i) = da[r];
        dout(r, len + i) = db[r];
        dout(r, i) = -db[r];
      }
    }
    if (!grad) return;
    parts[ch] = net.ZeroWeightGradient();
    net.Backward(tape, dout, &parts[ch]);
  });
  double total = 0;
  for (double p : part) total += p;
  if (grad) AddInOrder(parts, grad);
  return total / count;
}

}  // namespace

// ---------------------------------------------------------------------------
void SingularValues2x2(double a, double b, double c, double d, double* s_max, double* s_min) {
  const double E = 0.5 * (a + d), F = 0.5 * (a - d), G = 0.5 * (c + b), H = 0.5 * (c - b);
  const double Q = std::hypot(E, H), R = std::hypot(F, G);
  *s_max = Q + R;
  *s_min = std::abs(Q - R);
}

PreparedData PrepareData(const TrainConfig& config, const LabelledData& data, const geometry::SafeSet* set) {
  data.CheckConsistent();
  const std::string& src = data.source.empty() ? std::string("training data") : data.source;
  PreparedData p;
  const int n = data.size();
  p.n_safe = data.CountSafe();
  p.n_unsafe = n - p.n_safe;
  if (p.n_safe == 0) ThrowDataError(src + ": no safe samples (label 0)");
  if (p.n_unsafe == 0) ThrowDataError(src + ": no unsafe samples (label 1)");
  double cmin = kInf, cmax = -kInf;
  for (int i = 0; i < n; ++i) {
    if (!data.points.col(i).allFinite())
      ThrowDataError(src + ": point " + std::to_string(i) + " has non-finite coordinates");
    if (data.label[i] != LabelledData::kSafe) continue;
    if (!std::isfinite(data.cost[i]))
      ThrowDataError(src + ": safe sample " + std::to_string(i) + " has no finite cost-to-go");
    cmin = std::min(cmin, data.cost[i]);
    cmax = std::max(cmax, data.cost[i]);
  }
  p.scaling.cost_min = cmin;
  p.scaling.cost_max = cmax;
  p.scaling.unsafe_label = 1.0 + config.unsafe_delta;
  const double span = cmax > cmin ? cmax - cmin : 1.0;
  p.x = config.normalization.ToModel(MatrixXd(data.points));
  p.goal = config.normalization.ToModel(VectorXd(config.goal_world));
  p.c.resize(n);
  p.w.resize(n);
  p.safe.resize(n);
  const double ws = config.safe_weight * n / p.n_safe, wu = config.unsafe_weight * n / p.n_unsafe;
  for (int i = 0; i < n; ++i) {
    p.safe[i] = data.label[i] == LabelledData::kSafe;
    p.c[i] = p.safe[i] ? std::pow((data.cost[i] - cmin) / span, config.label_power) : p.scaling.unsafe_label;
    p.w[i] = p.safe[i] ? ws : wu;
    if (p.safe[i]) p.safe_index.push_back(i);
  }
  if (config.distortion_points == "all") {
    p.distortion_index.resize(n);
    for (int i = 0; i < n; ++i) p.distortion_index[i] = i;
  } else {
    p.distortion_index = p.safe_index;
  }
  if (config.sphere_world.enabled) {
    if (set == nullptr) ThrowUsageError("train config: sphere_world: training onto disks needs the safe set");
    LabelGeometry labels;
    labels.goal = config.goal_world;
    labels.cost_min = cmin;
    labels.cost_max = cmax;
    labels.label_power = config.label_power;
    p.sphere_plan = PlanSphereWorld(config.sphere_world, *set, &labels);
    const SphereWorldPlan& plan = p.sphere_plan;
    const int k = static_cast<int>(plan.holes.size());
    MatrixXd inner(2, k);
    p.disk_radius.resize(k);
    for (int h = 0; h < k; ++h) {
      inner.col(h) = plan.holes[h].hole_world;
      p.disk_radius[h] = plan.holes[h].radius;
    }
    p.disk_points = config.normalization.ToModel(inner);
    p.disk_margin = plan.margin;
    p.disk_weight = plan.weight;
    p.ball_radius = plan.ball_radius;
    p.disk = AssignToHoles(plan, MatrixXd(data.points));
    p.disks_as_recorded = config.sphere_world.disk_penalty == "recorded";
    std::vector<Eigen::Vector2d> probes;
    const auto& polygons = set->polygons();
    auto add_ring = [&](const std::vector<geometry::Point2>& ring, int disk) {
      for (size_t i = 0; i < ring.size(); ++i) {
        const geometry::Point2& a = ring[i];
        const geometry::Point2& b = ring[(i + 1) % ring.size()];
        for (const geometry::Point2& q : {a, geometry::Point2(0.5 * (a + b))}) {
          probes.push_back(q);
          p.probe_disk.push_back(disk);
        }
      }
    };
    if (p.disks_as_recorded)
      for (int h = 0; h < k; ++h) add_ring(polygons[plan.holes[h].polygon].holes[plan.holes[h].hole].vertices, h);
    MatrixXd probe_world(2, probes.size());
    for (size_t j = 0; j < probes.size(); ++j) probe_world.col(j) = probes[j];
    p.probe_points = config.normalization.ToModel(probe_world);
    for (int i = 0; i < n; ++i)
      if (p.safe[i]) p.disk[i] = -1;  // a safe sample is never inside a hole
  }
  return p;
}

Demonstrations MakeDemonstrations(const TrainConfig& config, const geometry::SafeSet& set) {
  // Its own stream, so that adding demonstrations leaves the data unchanged.
  std::mt19937_64 rng(config.data.seed ^ 0xD3E40000D3E4ull);
  const Box box = config.data.box ? *config.data.box : set.BoundingBox();
  std::vector<Point2> goals = {config.goal_world};
  for (const Point2& g : set.SampleInside(config.demo_goals - 1, box, rng)) goals.push_back(g);
  const int per = config.demo_points;
  Demonstrations d;
  d.start.resize(2, static_cast<Eigen::Index>(goals.size()) * per);
  d.goal.resize(2, d.start.cols());
  d.direction.resize(2, d.start.cols());
  const Eigen::Vector2d scale = config.normalization.scale;
  int at = 0;
  const auto graph = std::make_shared<const geometry::VisibilityGraph>(set);
  for (const Point2& goal : goals) {
    const geometry::GeodesicDistance geo(graph, goal);
    int got = 0;
    while (got < per) {
      const Point2 x = set.SampleInside(1, box, rng)[0];
      if ((x - goal).norm() < 0.5) continue;
      const std::vector<Point2> path = geo.Path(x);
      if (path.size() < 2) continue;
      // Direction in model coordinates: x_model = scale .* x + offset.
      const Eigen::Vector2d u = scale.cwiseProduct(path[1] - path[0]).normalized();
      d.start.col(at) = config.normalization.ToModel(Eigen::VectorXd(x));
      d.goal.col(at) = config.normalization.ToModel(Eigen::VectorXd(goal));
      d.direction(0, at) = u.x();  // per entry: avoids a -Warray-bounds false positive
      d.direction(1, at) = u.y();
      ++at;
      ++got;
    }
  }
  return d;
}

double DiskPenaltyShare(int ramp_epochs, int epoch, int step, int steps_per_epoch) {
  if (ramp_epochs <= 0) return 1.0;
  const double done = static_cast<double>(epoch - 1) * steps_per_epoch + step + 1;
  return std::min(1.0, done / (static_cast<double>(ramp_epochs) * steps_per_epoch));
}

LossTerms LossAndGradient(const DifferentiableBiLipNet& net, const TrainConfig& config, const PreparedData& data,
                          const Demonstrations* demos, const BatchIndices& batch, WeightGradient* grad, bool parallel) {
  LossTerms t;
  if (batch.loss_count > 0) {
    const HingeSums h =
        HingeLoss(net, data, batch.loss, batch.loss_count, 1.0 / batch.loss_count, batch.disks_share, grad, parallel);
    t.safe = h.safe;
    t.unsafe = h.unsafe;
    t.safe_violations = h.safe_violations;
    t.unsafe_violations = h.unsafe_violations;
    t.disks = h.disks;
  }
  t.loss = t.safe + t.unsafe + t.disks;
  if (config.distortion_weight > 0 && batch.distortion_count > 0) {
    MatrixXd x(2, batch.distortion_count);
    for (int i = 0; i < batch.distortion_count; ++i) x.col(i) = data.x.col(batch.distortion[i]);
    t.distortion = Distortion(net, x, config.distortion_target, config.distortion_weight, grad, parallel);
    t.loss += config.distortion_weight * t.distortion;
  }
  if (config.demo_weight > 0 && batch.demo_count > 0) {
    DC_THROW_UNLESS(demos != nullptr);
    t.demo = Demo(net, *demos, batch.demo, batch.demo_count, config.demo_weight, grad, parallel);
    t.loss += config.demo_weight * t.demo;
  }
  return t;
}

double DistortionPenalty(const DifferentiableBiLipNet& net, const MatrixXd& x, double target, WeightGradient* grad,
                         bool parallel) {
  return Distortion(net, x, target, 1.0, grad, parallel);
}

double DemonstrationLoss(const DifferentiableBiLipNet& net, const Demonstrations& demos, WeightGradient* grad,
                         bool parallel) {
  std::vector<int> idx(demos.size());
  for (int i = 0; i < demos.size(); ++i) idx[i] = i;
  return Demo(net, demos, idx.data(), demos.size(), 1.0, grad, parallel);
}

}  // namespace diffeocert::train
