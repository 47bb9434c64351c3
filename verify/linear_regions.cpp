#include <diffeocert/verify/linear_regions_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>

#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/norm_bound.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify::regions {

namespace {

// ProductError of relu_sweep.cpp for a form c + A s, |s| <= R (2 tangent columns).
double FormProductError(double normW_F, double w_W, int inner, double nc, double nA_F, double R, double nb) {
  return Gamma(inner + 2) * (normW_F * nc + nb) + w_W * nc + R * (Gamma(inner + 1) * normW_F * nA_F + w_W * nA_F);
}

void ApplyUni(const UniLayer& L, const UniWeightError& w, int layer, Region* g) {
  const double w_R = w.R, nR = w.R_frobenius, nb = w.b_frobenius;
  const double delta = Up(FormProductError(nR, w_R, 2, g->c.norm(), g->A.norm(), g->R, nb));
  g->c = L.R * g->c + L.b;
  g->A = L.R * g->A;
  g->error = Up(g->error + delta);  // ||R_exact||_2 = 1: input error passes unchanged
  g->layers.push_back({L.R, Up(std::sqrt(2.0) * w_R), false, layer});
}

// A monotone layer applied to a batch of regions; splits them along the
// hidden units' zero lines. Returns the regions after the layer. Its products
// run on the fixed-order kernels (src/fixed_order_product.h): the widest
// vectors, no packing for the 32 x 2 x 2 products of every cell at every
// sublayer (Eigen's GEMM packed both operands of each), and the same bits on
// every CPU; every rounding bound here holds for any summation order.
class MonStep {
 public:
  MonStep(const EnumerationContext& ctx, int layer)
      : ctx_(ctx), k_(layer), L_(ctx.net->mon_layers()[layer]), w_(ctx.w->mon[layer]) {}

  std::vector<Region> Run(std::vector<Region> regions) {
    const int n = static_cast<int>(L_.U.cols());
    const int m = L_.hidden();
    regions_ = std::move(regions);
    // Hidden columns: value (U c + b), e1, e2 (unit tangents of the layer input).
    Eigen::MatrixXd Y(n, 3 * regions_.size());
    const double nU = w_.U_frobenius, nb = w_.b_frobenius;
    for (size_t i = 0; i < regions_.size(); ++i) {
      Region& g = regions_[i];
      Y.col(3 * i) = g.c;
      Y.col(3 * i + 1) = Eigen::Vector2d::UnitX();
      Y.col(3 * i + 2) = Eigen::Vector2d::UnitY();
      g.columns = 3;
      g.ec_u = Up(w_.U * g.c.norm() + Gamma(n + 2) * (nU * g.c.norm() + nb));
      g.el_u = Up(w_.U * std::sqrt(2.0));  // U e_c is a column of U: exact, but U itself is rounded
      g.ec_z = g.ev_z = g.el_z = g.e_z_sq = g.el_z_sq = 0;
    }
    Remap(&H_, &buffers_[0], L_.hidden(), Y.cols());
    FixedOrderProduct(L_.U, Y, H_);  // products with the unit vectors are exact
    for (size_t i = 0; i < regions_.size(); ++i) H_.col(3 * i) += L_.b;
    offsets_.assign(regions_.size(), 0);
    for (size_t i = 0; i < regions_.size(); ++i) offsets_[i] = static_cast<int>(3 * i);
    for (size_t j = 0; j < L_.units.size(); ++j) Sublayer(static_cast<int>(j));
    Output(m);
    return std::move(regions_);
  }

 private:
  void Sublayer(int j) {
    const int off = L_.offsets[j], nj = L_.units[j];
    // Lipschitz bound of this sublayer's pre-activation in the layer input: the
    // input's own error moves the exact pre-activation by at most lp_ * error.
    lp_ = j == 0 ? w_.U_norm_upper : Up(w_.U_norm_upper + w_.C_norm_upper[j] * lp_);
    if (j > 0) {
      const int offp = L_.offsets[j - 1], np = L_.units[j - 1];
      // Norms of the previous sublayer's (masked) columns, before the product.
      zprev_norms_ = ColumnNormsUpper(H_.middleRows(offp, np));
      FixedOrderProduct(L_.C[j], H_.middleRows(offp, np), H_.middleRows(off, nj), ProductUpdate::kAdd);
      const double nC = w_.C_frobenius[j];
      const Eigen::VectorXd npre = ColumnNormsUpper(H_.middleRows(off, nj));
      for (size_t i = 0; i < regions_.size(); ++i) {
        Region& g = regions_[i];
        const int o = offsets_[i];
        const double nzc = zprev_norms_(o), nze = std::hypot(zprev_norms_(o + 1), zprev_norms_(o + 2));
        const double npc = npre(o), npe = std::hypot(npre(o + 1), npre(o + 2));
        g.ec_z = Up(g.ec_u + w_.C_norm_upper[j] * g.ec_z + (w_.C[j] + Gamma(np + 2) * nC) * nzc + u * npc);
        g.ev_z = Up(w_.C_norm_upper[j] * g.ev_z);
        g.el_z = Up(g.el_u + w_.C_norm_upper[j] * g.el_z + (Gamma(np + 2) * nC + w_.C[j]) * nze + u * npe);
        for (Ambiguous& a : g.ambiguous) {
          if (a.column < 0) continue;
          const int col = o + a.column;
          a.et_z = Up(w_.C_norm_upper[j] * a.et_z + (Gamma(np + 2) * nC + w_.C[j]) * zprev_norms_(col) + u * npre(col));
        }
      }
    } else {
      for (Region& g : regions_) {
        g.ec_z = g.ec_u;
        g.ev_z = 0;
        g.el_z = g.el_u;
      }
    }
    // Classify, split, record ambiguous units, per region.
    std::vector<Region> next;
    std::vector<int> parent;              // next[i] came from regions_[parent[i]]
    std::vector<char> masks;              // next[i]'s mask of this sublayer at [i * nj, (i + 1) * nj) (1 = keep)
    std::vector<std::vector<int>> fresh;  // next[i]'s new ambiguous units (indices into its list)
    next.reserve(regions_.size());
    parent.reserve(regions_.size());
    fresh.reserve(regions_.size());
    masks.reserve(regions_.size() * nj);
    for (size_t i = 0; i < regions_.size(); ++i) Classify(static_cast<int>(i), j, &next, &parent, &masks, &fresh);
    // New column layout: each region's columns plus one impulse per new ambiguous unit.
    std::vector<int> new_offsets(next.size());
    int cols = 0;
    for (size_t i = 0; i < next.size(); ++i) {
      new_offsets[i] = cols;
      cols += next[i].columns + static_cast<int>(fresh[i].size());
    }
    Eigen::Map<Eigen::MatrixXd> H(nullptr, 0, 0);
    Remap(&H, &buffers_[1], H_.rows(), cols);
    for (size_t i = 0; i < next.size(); ++i) {
      Region& g = next[i];
      const int o = new_offsets[i], pc = g.columns;
      H.middleCols(o, pc) = H_.middleCols(offsets_[parent[i]], pc);
      // Masks: rows of units that are off (decided, or ambiguous with baseline off).
      for (int r = 0; r < nj; ++r)
        if (!masks[i * nj + r]) H.row(off + r).segment(o, pc).setZero();
      for (int idx : fresh[i]) {
        Ambiguous& a = g.ambiguous[idx];
        a.column = g.columns++;
        H.col(o + a.column).setZero();
        H(a.unit, o + a.column) = 1.0;  // z_unit += 1 after the unit's own relu
        a.et_z = 0;
        a.et_z_sq = 0;
      }
    }
    std::swap(buffers_[0], buffers_[1]);
    Remap(&H_, &buffers_[0], H.rows(), H.cols());
    regions_.swap(next);
    offsets_.swap(new_offsets);
    // Errors of this sublayer's activations enter the output's V product.
    for (Region& g : regions_) {
      g.e_z_sq += g.ec_z * g.ec_z;  // ec_z now holds constant + relaxation parts (see Classify)
      g.el_z_sq += g.el_z * g.el_z;
      for (Ambiguous& a : g.ambiguous)
        if (a.column >= 0) a.et_z_sq += a.et_z * a.et_z;
    }
  }

  // Rigorous ranges lo <= form_r <= hi over the inflated cell, for every unit r
  // of the sublayer at once (see RangeOver: the same bounds, batched).
  void Ranges(const Eigen::Ref<const Eigen::VectorXd>& pc, const Eigen::MatrixXd& Px, const ConvexCell& cell,
              Eigen::VectorXd* lo, Eigen::VectorXd* hi) {
    // One pass per unit over the vertices, in registers. The arithmetic is
    // that of the batched form it replaced, operation for operation (value
    // 0 + p0 dx + p1 dy + c as FixedOrderProduct sums, its magnitudes the
    // same way, min/max as std::min/std::max in vertex order), so the bounds
    // are bit for bit the same; it only skips the temporaries (this runs for
    // every cell at every sublayer: ~20% of the enumeration as matrices).
    const int nv = static_cast<int>(cell.vertices.size());
    dv_.resize(4, nv);  // dx, dy, |dx|, |dy|
    for (int v = 0; v < nv; ++v) {
      const Eigen::Vector2d d = cell.vertices[v] - ctx_.x0;
      dv_.col(v) << d(0), d(1), std::abs(d(0)), std::abs(d(1));
    }
    // Differences, products and sums: gamma_4 of the magnitudes; then the
    // rounding of value -/+ error itself.
    const double g4 = Gamma(4) * (1 + 4 * u), grow = 1 + 4 * u, tiny = std::numeric_limits<double>::denorm_min() * 16;
    const double inflation = cell.inflation * (1 + 8 * u);
    const Eigen::Index rows = Px.rows();
    lo->resize(rows);
    hi->resize(rows);
    // Vertex-major, units innermost: the unit loop runs over contiguous
    // columns and vectorizes (the lanes are different units: same bits).
    const double* p0 = Px.data();
    const double* p1 = Px.data() + rows;
    const double* c = pc.data();
    double* l = lo->data();
    double* h = hi->data();
    for (int v = 0; v < nv; ++v) {
      const double dx = dv_(0, v), dy = dv_(1, v), adx = dv_(2, v), ady = dv_(3, v);
      for (Eigen::Index r = 0; r < rows; ++r) {
        double val = 0;
        val += p0[r] * dx;
        val += p1[r] * dy;
        val += c[r];
        double err = 0;
        err += std::abs(p0[r]) * adx;
        err += std::abs(p1[r]) * ady;
        err += std::abs(c[r]);
        err = (g4 * err + u * std::abs(val)) * grow + tiny;
        const double vl = val - err, vh = val + err;
        l[r] = v == 0 ? vl : std::min(l[r], vl);
        h[r] = v == 0 ? vh : std::max(h[r], vh);
      }
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double slack = std::sqrt(p0[r] * p0[r] + p1[r] * p1[r]) * inflation + tiny;
      const double vl = l[r] - slack, vh = h[r] + slack;
      // The final subtraction/addition: one more relative u.
      l[r] = vl - u * std::abs(vl);
      h[r] = vh + u * std::abs(vh);
    }
  }

  // One region at sublayer j: its children (itself if no unit's line crosses it).
  void Classify(int i, int j, std::vector<Region>* next, std::vector<int>* parent, std::vector<char>* masks,
                std::vector<std::vector<int>>* fresh) {
    const int off = L_.offsets[j], nj = L_.units[j];
    Region& g = regions_[i];
    const int o = offsets_[i];
    // Pre-activations as functions of x: value + (Pe A) (x - x0).
    const auto pc = H_.col(o).segment(off, nj);
    const auto Pe = H_.block(off, o + 1, nj, 2);
    px_.resize(nj, 2);
    FixedOrderProduct(Pe, g.A, px_);
    const double nA = g.A.norm(), npe = Pe.norm();
    // |pre(exact layer on the form) - form| <= e_pre on the cell (the value recursion);
    // |pre(exact layer on the exact input) - form| <= tol (what decides a unit's sign).
    const double e_pre = Up(g.ec_z + g.ev_z + g.R * (g.el_z * nA + Gamma(3) * npe * nA), 6);
    const double tol = Up(e_pre + lp_ * g.error, 2);
    auto form = [&](int r) { return AffineFunction2{pc(r), px_.row(r).transpose(), ctx_.x0}; };
    Ranges(pc, px_, g.cell, &lo_, &hi_);
    // Units whose line crosses the cell beyond the error bound: split there
    // (the cell is copied only then: most cells cross no line of a sublayer).
    cells_.clear();
    bool was_split = false;
    for (int r = 0; r < nj; ++r) {
      if (!(lo_(r) < -tol && hi_(r) > tol)) continue;
      if (cells_.empty()) cells_.push_back(g.cell);
      const AffineFunction2 f = form(r);
      split_.clear();
      for (auto& c : cells_) {
        if (cells_.size() > 1) {
          const auto [clo, chi] = RangeOver(f, c);
          if (!(clo < -tol && chi > tol)) {
            split_.push_back(std::move(c));
            continue;
          }
        }
        CellSplit s = SplitCell(c, f);
        was_split = true;
        if (s.nonnegative) split_.push_back(std::move(*s.nonnegative));
        if (s.nonpositive) split_.push_back(std::move(*s.nonpositive));
      }
      cells_.swap(split_);
    }
    const size_t parent_columns = static_cast<size_t>(g.columns);
    const size_t children = was_split ? cells_.size() : 1;
    for (size_t q = 0; q < children; ++q) {
      // The last child takes the parent's state; the others copy it.
      Region child = q + 1 == children ? std::move(g) : g;
      if (was_split) {
        child.cell = std::move(cells_[q]);
        child.R = RadiusAbout(child.cell, ctx_.x0);
        PruneDecided(&child);
        Ranges(pc, px_, child.cell, &lo_, &hi_);
      }
      const size_t mask_at = masks->size();
      masks->resize(mask_at + nj, 1);
      std::vector<int> created;
      double dev2 = 0;
      for (int r = 0; r < nj; ++r) {
        const double lo = lo_(r), hi = hi_(r);
        if (lo > tol) continue;  // on on the whole cell
        if (hi < -tol) {         // off
          (*masks)[mask_at + r] = 0;
          continue;
        }
        Ambiguous a;
        a.layer = k_;
        a.sublayer = j;
        a.unit = off + r;
        a.on = lo >= -tol || (hi > tol && hi >= -lo);  // mostly positive: keep the unit's form
        if (!a.on) (*masks)[mask_at + r] = 0;
        // relu deviation from the chosen pattern, on the inflated cell.
        const double dev = a.on ? std::max(0.0, -lo) : std::max(0.0, hi);
        dev2 += dev * dev;
        a.r = Pe.row(r);
        a.r_error = child.el_z;
        a.form = form(r);
        a.tolerance = tol;
        a.cross_begin = static_cast<int>(child.cross.size());
        for (size_t b = 0; b < child.ambiguous.size(); ++b) {
          const Ambiguous& x = child.ambiguous[b];
          if (x.column < 0 || x.pruned) continue;  // other layers, or decided here
          child.cross.push_back({static_cast<int>(b), H_(off + r, o + x.column), x.et_z});
        }
        a.cross_end = static_cast<int>(child.cross.size());
        created.push_back(static_cast<int>(child.ambiguous.size()));
        child.ambiguous.push_back(std::move(a));
      }
      // ec_z carries the constant part and the relaxations of this sublayer
      // onwards (both enter the next sublayer and V through ||.||_2).
      child.ec_z = Up(child.ec_z + child.ev_z + std::sqrt(dev2));
      child.ev_z = 0;
      child.columns = static_cast<int>(parent_columns);
      next->push_back(std::move(child));
      parent->push_back(i);
      fresh->push_back(std::move(created));
    }
  }

  // Ambiguous units that a smaller cell decides (in the baseline's direction) need no flips there.
  static void PruneDecided(Region* g) {
    for (Ambiguous& a : g->ambiguous) {
      if (a.pruned) continue;
      const auto [lo, hi] = RangeOver(a.form, g->cell);
      if ((a.on && lo > a.tolerance) || (!a.on && hi < -a.tolerance)) a.pruned = true;
    }
  }

  void Output(int m) {
    Eigen::MatrixXd Out(L_.V.rows(), H_.cols());
    FixedOrderProduct(L_.V, H_, Out);
    const Eigen::VectorXd ncol = ColumnNormsUpper(H_);
    const double nV = w_.V_frobenius;
    const double mu = L_.mu;
    for (size_t i = 0; i < regions_.size(); ++i) {
      Region& g = regions_[i];
      const int o = offsets_[i];
      Eigen::Matrix2d J;
      J.col(0) = mu * Eigen::Vector2d::UnitX() + Out.col(o + 1);
      J.col(1) = mu * Eigen::Vector2d::UnitY() + Out.col(o + 2);
      const double nze = std::hypot(ncol(o + 1), ncol(o + 2));
      const double eJ = Up(w_.V_norm_upper * std::sqrt(g.el_z_sq) + (Gamma(m + 2) * nV + w_.V) * nze +
                               (w_.mu + 2 * u * mu) * std::sqrt(2.0) + 2 * u * J.norm(),
                           6);
      const Eigen::Vector2d c_new = mu * g.c + Out.col(o) + L_.by;
      const double nA = g.A.norm();
      const double local_c = w_.V_norm_upper * std::sqrt(g.e_z_sq) + (Gamma(m + 2) * nV + w_.V) * ncol(o) +
                             (w_.mu + 2 * u * mu) * g.c.norm() + u * L_.by.norm() + 2 * u * c_new.norm();
      const double local_l = g.R * (eJ * nA + Gamma(3) * J.norm() * nA);
      g.error = Up(w_.nu_upper * g.error + Up(local_c + local_l, 6), 4);
      g.c = c_new;
      g.A = J * g.A;
      g.layers.push_back({J, eJ, true, k_});
      for (Ambiguous& a : g.ambiguous) {
        if (a.column < 0) continue;
        a.s = Out.col(o + a.column);
        a.s_error = Up(w_.V_norm_upper * std::sqrt(a.et_z_sq) + (Gamma(m + 2) * nV + w_.V) * ncol(o + a.column) +
                           2 * u * a.s.norm(),
                       6);
        a.column = -1;
      }
      g.columns = 3;
    }
    Remap(&H_, &buffers_[0], 0, 0);
  }

  const EnumerationContext& ctx_;
  const int k_;
  const MonLayer& L_;
  const MonWeightError& w_;
  std::vector<Region> regions_;
  std::vector<int> offsets_;
  // The hidden columns of every region (value, tangents, impulses), over
  // two buffers that only grow (no allocation per sublayer).
  static void Remap(Eigen::Map<Eigen::MatrixXd>* m, std::vector<double>* buffer, Eigen::Index rows, Eigen::Index cols) {
    if (buffer->size() < static_cast<size_t>(rows * cols)) buffer->resize(static_cast<size_t>(rows * cols));
    new (m) Eigen::Map<Eigen::MatrixXd>(buffer->data(), rows, cols);
  }
  static thread_local std::vector<double> buffers_[2];
  Eigen::Map<Eigen::MatrixXd> H_{nullptr, 0, 0};
  double lp_ = 0;
  // Scratch of Classify / Ranges (reused: no allocation per region).
  Eigen::MatrixXd px_, dv_;
  Eigen::VectorXd lo_, hi_;
  std::vector<ConvexCell> cells_, split_;
  Eigen::VectorXd zprev_norms_;
};

thread_local std::vector<double> MonStep::buffers_[2];

// The network from layer `from` on, for a batch of regions. Batches larger
// than kChunk continue in chunks, one after another: memory stays bounded by
// the chunk, and each chunk's products are still wide enough for GEMM.
constexpr size_t kChunk = 1024;

bool Process(const EnumerationContext& ctx, std::vector<Region> regions, int from, std::atomic<int64_t>* budget,
             std::chrono::steady_clock::time_point deadline, const FinalCells& finish) {
  const BiLipNet& net = *ctx.net;
  for (int k = from; k < net.depth(); ++k) {
    if (regions.size() > kChunk) {
      for (size_t at = 0; at < regions.size(); at += kChunk) {
        std::vector<Region> chunk(std::make_move_iterator(regions.begin() + static_cast<std::ptrdiff_t>(at)),
                                  std::make_move_iterator(regions.begin() + static_cast<std::ptrdiff_t>(std::min(
                                                                                regions.size(), at + kChunk))));
        if (!Process(ctx, std::move(chunk), k, budget, deadline, finish)) return false;
      }
      return true;
    }
    for (Region& g : regions) ApplyUni(net.uni_layers()[k], ctx.w->uni[k], 2 * k, &g);
    const int64_t before = static_cast<int64_t>(regions.size());
    regions = MonStep(ctx, k).Run(std::move(regions));
    const int64_t grown = static_cast<int64_t>(regions.size()) - before;
    if (budget->fetch_sub(grown) - grown < 0 || std::chrono::steady_clock::now() > deadline) {
      return false;
    }
  }
  for (Region& g : regions) ApplyUni(net.uni_layers()[net.depth()], ctx.w->uni[net.depth()], 2 * net.depth(), &g);
  finish(regions);
  return true;
}

}  // namespace

bool EnumerateLinearRegions(const EnumerationContext& ctx, const ConvexCell& tile, std::atomic<int64_t>* budget,
                            std::chrono::steady_clock::time_point deadline, const FinalCells& finish) {
  Region start;
  start.cell = tile;
  start.R = RadiusAbout(tile, ctx.x0);
  start.c = ctx.x0;  // the input itself: y(x) = x0 + I (x - x0), exact
  start.A.setIdentity();
  std::vector<Region> regions;
  regions.push_back(std::move(start));
  return Process(ctx, std::move(regions), 0, budget, deadline, finish);
}

}  // namespace diffeocert::verify::regions
