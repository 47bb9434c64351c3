#include <diffeocert/verify/certificate.h>

#include <diffeocert/src/directed_decimal.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <limits>
#include <sstream>

#include <diffeocert/src/error.h>

namespace diffeocert::verify {

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kCertified:
      return "certified";
    case Verdict::kViolated:
      return "violated";
    case Verdict::kInconclusive:
      return "inconclusive";
  }
  return "?";
}

int ExitCodeFor(Verdict v) { return v == Verdict::kCertified ? 0 : v == Verdict::kViolated ? 1 : 2; }

namespace {

// Ten digits, rounded the safe way for what the number is (src/directed_decimal.h).
std::string Num(double v, Rounding rounding = Rounding::kNearest) { return FormatRounded(v, rounding, 10); }

// One gate: certified if `proved` meets the limit, violated if `attained` breaks it.
GateResult Gate(const std::string& name, double limit, bool upper_limit, double proved, double attained, bool found,
                const std::string& what) {
  GateResult g{name, limit, Verdict::kInconclusive, proved, attained, ""};
  const bool meets = upper_limit ? proved <= limit : proved >= limit;
  const bool breaks = found && (upper_limit ? attained > limit : attained < limit);
  g.status = meets ? Verdict::kCertified : breaks ? Verdict::kViolated : Verdict::kInconclusive;
  const char* cmp = upper_limit ? "<=" : ">=";
  // The proved bound rounds outward (up for an upper limit); the attained value,
  // which bounds the extreme from the other side, rounds inward.
  const Rounding bound = upper_limit ? Rounding::kUp : Rounding::kDown;
  const Rounding witness = upper_limit ? Rounding::kDown : Rounding::kUp;
  if (g.status == Verdict::kCertified)
    g.explanation = what + " proved " + cmp + " " + Num(proved, bound) + ", within the limit " + Num(limit);
  else if (g.status == Verdict::kViolated)
    g.explanation = what + " attains " + Num(attained, witness) + " at the witness, beyond the limit " + Num(limit);
  else
    g.explanation = what + " lies between the witness " + Num(attained, witness) + " and the proved bound " +
                    Num(proved, bound) + ", and the limit " + Num(limit) + " falls between";
  return g;
}

// S9 and S7 on the certified X' (verify/gradient_flow.h, verify/moving_goal.h).
void AddPlannerStatements(const CertifyRequest& q, const MapEnclosure* enclosure, Certificate* c) {
  if (q.compare_gradient_flows) {
    GradientFlowOptions o = q.gradient_flow;
    o.lambda = q.local_constants.lambda;
    c->gradient_flow = CompareGradientFlows(*q.map, q.normalization, c->center, c->radius, o, enclosure);
  }
  if (q.moving_goal) {
    // kappa: the certified M_hull / m over X' (verify/local_constants.h) when
    // proved, else the structural nu/mu (proved by construction).
    double kappa = 0;
    std::string source;
    if (c->local_constants && c->local_constants->proved && c->local_constants->kappa_upper > 0) {
      kappa = WorldKappa(c->local_constants->kappa_upper, q.normalization);
      source = "properties.stability.kappa.upper_bound (certified M_hull / m over X')";
    } else if ((kappa = StructuralKappa(*q.map, q.normalization)) > 0) {
      source = "structural nu/mu of the BiLipNet";
    }
    MovingGoalOptions o = *q.moving_goal;
    o.lambda = q.local_constants.lambda;
    if (kappa > 0)
      c->moving_goal = CheckMovingGoal(*q.map, q.normalization, c->center, c->radius, kappa, source, true, o);
  }
}

}  // namespace

void EvaluateGates(const LocalConstantGates& gates, const LocalConstantsResult* lc, std::vector<GateResult>* out) {
  out->clear();
  auto missing = [](const std::string& name, double limit) {
    // No bound and no witness: NaN (null in the certificate), never a number a reader could compare.
    const double none = std::numeric_limits<double>::quiet_NaN();
    return GateResult{
        name, limit, Verdict::kInconclusive,
        none, none,  name + ": no local constants (the clearance is not certified, or they were skipped)"};
  };
  if (gates.max_velocity_world) {
    const double v = *gates.max_velocity_world;
    out->push_back(lc && lc->proved
                       ? Gate("max_velocity", v, true, lc->velocity.upper_bound_world, lc->velocity.attained_world,
                              lc->velocity.attained_found, "sup |f| over X' (world units / s)")
                       : missing("max_velocity", v));
  }
  if (gates.max_kappa) {
    const double k = *gates.max_kappa;
    out->push_back(lc && lc->proved
                       ? Gate("max_kappa", k, true, lc->kappa_upper, lc->kappa_lower,
                              lc->sigma_min.witness.found && lc->sigma_max_hull.witness.found, "kappa = M_hull / m")
                       : missing("max_kappa", k));
  }
  if (gates.min_sigma) {
    const double m = *gates.min_sigma;
    out->push_back(lc && lc->proved ? Gate("min_sigma", m, false, lc->sigma_min.lower_bound, lc->sigma_min.upper_bound,
                                           lc->sigma_min.witness.found, "min sigma_min(G) over X'")
                                    : missing("min_sigma", m));
  }
}

Eigen::Vector2d CenterOf(const CertifyRequest& q) {
  DC_THROW_UNLESS(q.center.has_value() != q.center_point_world.has_value());
  // The normalisation must keep the request's points finite in model space
  // (--input-scale 1e308 overflowed into a precondition failure, exit 70).
  auto check_finite = [&](const Eigen::Vector2d& world, const char* what) {
    const Eigen::VectorXd model = q.normalization.ToModel(Eigen::VectorXd(world));
    if (model.allFinite()) return;
    std::ostringstream o;
    o << std::setprecision(6) << "normalization: x_model = scale * x_world + offset (scale " << q.normalization.scale(0)
      << ", " << q.normalization.scale(1) << ") overflows: " << what << " (" << world.x() << ", " << world.y()
      << ") maps to (" << model(0) << ", " << model(1) << "); give a smaller --input-scale or --input-offset";
    ThrowUsageError(o.str());
  };
  if (q.center_point_world) check_finite(*q.center_point_world, "the centre point");
  if (q.safe_set) {
    const geometry::Box box = q.safe_set->BoundingBox();
    check_finite(box.lo, "the safe set's lower corner");
    check_finite(box.hi, "the safe set's upper corner");
  }
  if (q.center) return *q.center;
  DC_THROW_UNLESS(q.map != nullptr);
  return q.map->Evaluate(q.normalization.ToModel(Eigen::VectorXd(*q.center_point_world)));
}

ClearanceOptions ClearanceOptionsOf(const CertifyRequest& q) {
  ClearanceOptions o = q.clearance;
  if (q.center_point_world && !o.exact.anchor_model)
    o.exact.anchor_model = Eigen::Vector2d(q.normalization.ToModel(Eigen::VectorXd(*q.center_point_world)));
  return o;
}

Certificate Certify(const CertifyRequest& q) {
  DC_THROW_UNLESS(q.map != nullptr && q.safe_set != nullptr);
  DC_THROW_UNLESS(q.center.has_value() != q.center_point_world.has_value());
  if (q.map->dim() != 2)
    ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(q.map->dim()));
  if (q.radius && !(*q.radius >= 0)) ThrowUsageError("--radius must be >= 0");
  const Eigen::Vector2d center = CenterOf(q);
  // One enclosure for every proof: a BiLipNet's weight rounding bounds are
  // computed once, when a proof first needs them.
  const std::unique_ptr<MapEnclosure> enclosure = MapEnclosure::For(*q.map);
  ClearanceOptions clearance_options = ClearanceOptionsOf(q);
  if (!clearance_options.progress) clearance_options.progress = q.progress;
  if (!q.sphere_world) {
    ClearanceResult clearance = BoundaryClearance(*enclosure, *q.safe_set, q.normalization, center, clearance_options);
    if (q.progress) q.progress(ProgressUpdate{"centre preimage", 0, 0, NAN, NAN});
    CenterCheck center_check =
        CheckCenterPreimage(*enclosure, *q.safe_set, q.normalization, center, q.center_point_world);
    return Conclude(q, enclosure.get(), center, std::move(clearance), std::move(center_check));
  }
  // The sphere world: each disk's hole (refused when a disk finds none), the
  // given disks' condition (3) before any proof (refused when it fails), (1)
  // over the exterior rings, (2) per disk ring, (3) with the certified R and
  // radii, (4) on the whole safe set.
  SphereWorldRequest sphere = *q.sphere_world;
  if (sphere.auto_disks) {
    sphere.world = AutoSphereWorld(*q.map, *q.safe_set, q.normalization);
    sphere.minimal_radii = true;  // auto: the radii are the certified maxima
  }
  const std::vector<HoleRef> holes = AssignDisksToHoles(*q.safe_set, sphere.world, sphere.source);
  if (!sphere.auto_disks && !sphere.minimal_radii) RefuseInvalidDisks(sphere.world, center, q.radius, sphere.source);
  const geometry::SafeSet exterior = ExteriorRings(*q.safe_set, holes);
  ClearanceResult clearance = BoundaryClearance(*enclosure, exterior, q.normalization, center, clearance_options);
  if (q.progress) q.progress(ProgressUpdate{"sphere world: disk rings", 0, 0, NAN, NAN});
  const double radius = q.radius ? *q.radius : std::max(0.0, clearance.lower_bound);
  SphereWorldResult disks = ProveSphereWorld(*enclosure, *q.safe_set, q.normalization, sphere, holes, center, radius);
  if (q.progress) q.progress(ProgressUpdate{"centre preimage", 0, 0, NAN, NAN});
  CenterCheck center_check =
      CheckCenterPreimage(*enclosure, *q.safe_set, q.normalization, center, q.center_point_world);
  return Conclude(q, enclosure.get(), center, std::move(clearance), std::move(center_check), std::move(disks));
}

Certificate Conclude(const CertifyRequest& q, const MapEnclosure* enclosure, const Eigen::Vector2d& center,
                     ClearanceResult clearance, CenterCheck center_check,
                     std::optional<SphereWorldResult> sphere_world) {
  if (q.radius && !(*q.radius >= 0)) ThrowUsageError("--radius must be >= 0");
  auto stage = [&](const char* name) {
    if (q.progress) q.progress(ProgressUpdate{name, 0, 0, NAN, NAN});
  };
  Certificate c;
  c.center_point_world = q.center_point_world;
  c.center = center;
  c.clearance = std::move(clearance);
  c.center_check = std::move(center_check);
  c.center_status = c.center_check.status == CenterCheck::Status::kInside    ? Verdict::kCertified
                    : c.center_check.status == CenterCheck::Status::kOutside ? Verdict::kViolated
                                                                             : Verdict::kInconclusive;
  const ClearanceResult& b = c.clearance;
  c.radius_is_max = !q.radius.has_value();
  c.radius = q.radius ? *q.radius : b.lower_bound;
  std::ostringstream why;
  why << std::setprecision(17);  // the witness's coordinates: enough digits to re-evaluate it
  const char* every = sphere_world ? "every point of the rings assigned to the exterior" : "every boundary point";
  // Every digit, each bound on its safe side (it reads back to the same double), r as given.
  const std::string lo = FormatRoundedExact(b.lower_bound, Rounding::kDown);
  const std::string hi = FormatRoundedExact(b.upper_bound, Rounding::kUp);
  const std::string r = FormatRoundedExact(c.radius, Rounding::kNearest);
  if (c.radius_is_max) {
    // The open ball of radius r_lo: boundary points have |g - c| >= r_lo.
    c.clearance_status = (b.proved && b.lower_bound > 0) ? Verdict::kCertified : Verdict::kInconclusive;
    if (b.proved && b.lower_bound > 0)
      why << every << " maps at distance >= " << lo;
    else
      why << "no positive radius proved (lower bound " << lo << ")";
  } else if (b.proved && c.radius < b.lower_bound) {
    c.clearance_status = Verdict::kCertified;
    why << every << " maps at distance >= " << lo << " > r = " << r;
  } else if (c.radius >= b.upper_bound) {
    c.clearance_status = Verdict::kViolated;
    why << "boundary point (" << b.witness.x_world.x() << ", " << b.witness.x_world.y()
        << ") maps at distance <= " << hi << " <= r = " << r;
  } else {
    c.clearance_status = Verdict::kInconclusive;
    why << "r = " << r << " lies between the bounds [" << lo << ", " << hi << "]";
  }
  if (c.center_status == Verdict::kViolated) {
    c.verdict = Verdict::kViolated;
    why << "; " << c.center_check.detail;
  } else if (c.clearance_status == Verdict::kViolated) {
    c.verdict = Verdict::kViolated;
  } else if (c.clearance_status == Verdict::kCertified && c.center_status == Verdict::kCertified) {
    c.verdict = Verdict::kCertified;
  } else {
    c.verdict = Verdict::kInconclusive;
    if (c.center_status != Verdict::kCertified) why << "; " << c.center_check.detail;
  }
  c.sphere_world = std::move(sphere_world);
  std::vector<SphereWorldDisk> disks;  // the certified disks (empty without a sphere world)
  if (c.sphere_world) {
    for (const SphereDiskResult& d : c.sphere_world->disks) disks.push_back(d.disk);
    const SphereWorldResult& s = *c.sphere_world;
    if (s.status == Verdict::kViolated)
      c.verdict = Verdict::kViolated;
    else if (s.status == Verdict::kInconclusive && c.verdict == Verdict::kCertified)
      c.verdict = Verdict::kInconclusive;
    if (s.status == Verdict::kCertified)
      why << "; " << s.disks.size() << " hole ring(s) map inside their disks, " << s.disjoint.detail;
    else
      why << "; sphere world: " << s.explanation;
    // A disk that leaves the ball: say where R comes from (the exterior
    // point that maps nearest the centre), so the user knows which walls to
    // look at; the disks must fit inside that.
    const bool leaves_ball =
        std::any_of(s.disks.begin(), s.disks.end(), [](const SphereDiskResult& d) { return !(d.ball_margin > 0); });
    if (s.status != Verdict::kCertified && leaves_ball && b.witness.edge >= 0)
      why << " (R is set by the boundary point (" << b.witness.x_world.x() << ", " << b.witness.x_world.y()
          << "), which maps nearest the ball's centre)";
  }
  // What follows needs the map (and the certified radius): a merge of shards
  // without the model can only conclude when nothing of it is asked for.
  const bool finishing =
      q.data || ((q.measure_coverage || q.certify_local_constants) && c.verdict == Verdict::kCertified && c.radius > 0);
  if (finishing) DC_THROW_UNLESS(enclosure != nullptr && q.map != nullptr && q.safe_set != nullptr);
  if (q.data) {
    c.data = CheckData(*enclosure, q.normalization, c.center, c.radius, *q.data, disks);
    if (c.data->has_violation()) {
      c.data_status = Verdict::kViolated;
      c.verdict = Verdict::kViolated;
      why << "; " << c.data->unsafe_inside_proved << " unsafe data point(s) inside X'";
    } else {
      c.data_status = Verdict::kCertified;  // checked point by point; none inside
    }
  }
  const bool coverage_wanted = q.measure_coverage && c.verdict == Verdict::kCertified && c.radius > 0;
  // The polygon is g^{-1}(B)'s, not X' = g^{-1}(Z)'s: with a sphere world the
  // coverage is the proof's alone. Without figures the polygon waits: the
  // local constants may prove the coverage.
  const bool polygon_wanted = coverage_wanted && !c.sphere_world;
  const bool polygon_first = !q.certify_local_constants || q.coverage.polygon_when_proved;
  auto measure_polygon = [&] {
    stage("coverage");
    c.coverage = MeasureCoverage(*q.map, *q.safe_set, q.normalization, c.center, c.radius, q.coverage);
  };
  if (polygon_wanted && polygon_first) measure_polygon();
  if (q.certify_local_constants && c.verdict == Verdict::kCertified && c.radius > 0) {
    stage("local constants (regions)");
    LocalConstantsOptions local = q.local_constants;
    if (!local.regions.progress) local.regions.progress = q.progress;
    c.local_constants = CertifyLocalConstants(*enclosure, *q.safe_set, q.normalization, c.center, c.radius, local);
    if (coverage_wanted && c.sphere_world && c.local_constants->coverage) {
      // X' = g^{-1}(B) minus the disks' preimages: each disk's preimage bracketed
      // by the same engine over the same domain conv(X_safe) as the ball's. A
      // disk's preimage holds its hole (not in X_safe) but lies in g^{-1}(B),
      // so within the outer boundary: measured over the hull, not X_safe, it is
      // the whole preimage, and the hole drops out of the difference with the ball's.
      stage("coverage (sphere world disks)");
      const auto start = std::chrono::steady_clock::now();
      std::vector<ProvedCoverage> disk_areas;
      for (const SphereDiskResult& d : c.sphere_world->disks) {
        const auto a =
            ProveBallPreimageArea(*enclosure, *q.safe_set, q.normalization, d.disk.center, d.disk.radius, local);
        if (!a) break;
        disk_areas.push_back(*a);
      }
      if (disk_areas.size() == c.sphere_world->disks.size()) {
        c.coverage = CoverageFromProof(
            SphereWorldCoverage(*c.local_constants->coverage, disk_areas, ProvedSafeSetArea(*q.safe_set)),
            q.safe_set->Area());
        c.coverage->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
    } else if (coverage_wanted && !c.sphere_world && c.local_constants->coverage) {
      const ProvedCoverage& p = *c.local_constants->coverage;
      if (c.coverage)
        AttachProof(p, &*c.coverage);
      else
        c.coverage = CoverageFromProof(p, q.safe_set->Area());
    }
  }
  if (polygon_wanted && !c.coverage) measure_polygon();  // no proof came
  EvaluateGates(q.gates, c.local_constants ? &*c.local_constants : nullptr, &c.gates);
  for (const GateResult& g : c.gates) {
    if (g.status == Verdict::kViolated) {
      c.verdict = Verdict::kViolated;
      why << "; " << g.explanation;
    } else if (g.status == Verdict::kInconclusive && c.verdict == Verdict::kCertified) {
      c.verdict = Verdict::kInconclusive;
      why << "; " << g.explanation;
    }
  }
  // The planner's statements need the map (a merge of shards without the model skips them).
  // Straight z-lines leave Z: the statements about them do not hold in a sphere world.
  if (c.verdict == Verdict::kCertified && c.radius > 0 && q.map && q.safe_set && !c.sphere_world)
    AddPlannerStatements(q, enclosure, &c);
  c.explanation = why.str();
  return c;
}

}  // namespace diffeocert::verify
