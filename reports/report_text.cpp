#include <diffeocert/reports/report_text.h>

#include <cmath>

#include <diffeocert/reports/report_util.h>

namespace diffeocert::reports::internal {

namespace {

// Values that bound nothing (areas, coordinates, parameters) to the nearest;
// bounds only through Up / Down (report_util.h).
std::string R(double v, int digits = 5) { return FormatReadable(v, digits); }
std::string Up(double v, int digits = 5) { return FormatUpper(v, digits); }
std::string Down(double v, int digits = 5) { return FormatLower(v, digits); }

// A proved interval [a, b] widened outward to `digits`: "in [0.296, 0.2961]";
// "= 0.5" only when both ends are that decimal exactly.
std::string Interval(double a, double b, int digits) {
  const std::string x = Down(a, digits), y = Up(b, digits);
  return x == y ? "= " + x : "in [" + x + ", " + y + "]";
}

// A proved coverage share: "95.03% to 95.04% of the safe set" (outward), one
// number when both ends print the same.
std::string CoverageBracket(double lo, double hi) {
  const std::string a = FormatPercentLower(lo), b = FormatPercentUpper(hi);
  return (a == b ? a : a + " to " + b) + " of the safe set";
}

// Why a certified barrier may show a margin below zero.
constexpr const char* kNegativeMarginWords =
    "negative only by rounding: the exact flow's margin is >= 0 by Prop. 1's identity, and this bound is "
    "-4 x the proved push-forward residual of the implemented LU solve";

// The radius as a claim: rounded down when certified, up when violated.
std::string Radius(const nlohmann::json& c, double r, int digits = 5) { return FormatRadius(c, r, digits); }

std::string PointText(const std::array<double, 2>& p, int digits = 4) {
  return "(" + R(p[0], digits) + ", " + R(p[1], digits) + ")";
}

}  // namespace

std::string ModelName(const nlohmann::json& c) {
  const nlohmann::json* p = FindPath(c, {"model", "path"});
  if (!p || !p->is_string() || p->get<std::string>().empty()) return "(model not named)";
  const std::string s = p->get<std::string>();
  const std::size_t slash = s.find_last_of('/');
  return slash == std::string::npos ? s : s.substr(slash + 1);
}

std::string WorldUnit(const nlohmann::json& c) { return StringAt(c, "world_unit").value_or("world units"); }

std::string SafeSetWords(const nlohmann::json& c) {
  const nlohmann::json* set = Find(c, "safe_set");
  const auto source = set ? StringAt(*set, "source") : std::nullopt;
  if (!source) return "";
  const std::string scenario = "scenario:";
  std::string words =
      source->rfind(scenario, 0) == 0 ? "the built-in " + source->substr(scenario.size()) + " scenario" : *source;
  if (const auto area = NumberAt(*set, "area"); area && *area > 0)
    words += " (" + FormatReadable(*area, 4) + " " + WorldUnit(c) + "^2)";
  return words;
}

std::string Headline(const nlohmann::json& c) {
  const std::string verdict = StringAt(c, "verdict").value_or("inconclusive");
  const std::string safety = StringAt(c, "safety_verdict").value_or(verdict);
  const auto radius = NumberAt(c, "radius");
  const std::string unit = WorldUnit(c);
  const nlohmann::json& props = Properties(c);
  const nlohmann::json* bc = Find(props, "boundary_clearance");
  const auto lo = bc ? NumberAt(*bc, "lower_bound") : std::nullopt;
  const auto hi = bc ? NumberAt(*bc, "upper_bound") : std::nullopt;
  const bool max_mode = StringAt(c, "radius_mode").value_or("").rfind("max", 0) == 0;
  const std::string r = radius ? Radius(c, *radius) : "n/a";
  std::string out;
  if (safety == "certified") {
    out = "Proved safe: every point of the safe set's boundary maps at distance at least " +
          (lo ? Down(*lo) : std::string("r")) +
          " from the centre c (floating-point rounding included), so the set "
          "X' = g^-1(B(c, r)) with r = " +
          r + (max_mode ? " (the largest provable radius)" : "") +
          " lies inside the safe set, and planner trajectories between points of X' stay in it.";
  } else if (safety == "violated") {
    const nlohmann::json* cp = Find(props, "center_preimage");
    const nlohmann::json* data = Find(props, "data");
    if (cp && StatusOf(*cp) == "violated") {
      out =
          "Not safe: the preimage g^-1(c) of the ball's centre lies outside the safe set, so X' = g^-1(B(c, r)) "
          "is not inside it.";
    } else if (bc && StatusOf(*bc) == "violated") {
      const auto w = PointOf(FindPath(*bc, {"witness", "x_world"}));
      out = "Not safe at r = " + r + ": the boundary point " +
            (w ? PointText(*w) + " " + unit : std::string("reported")) + " maps at distance " +
            (hi ? Up(*hi) : std::string("<= r")) +
            " <= r from the centre, so g^-1(B(c, r)) "
            "reaches outside the safe set.";
      if (lo && *lo > 0) out += " Radii below " + Down(*lo) + " are provably safe.";
    } else if (data && StatusOf(*data) == "violated") {
      const auto n = NumberAt(*data, "unsafe_inside");
      out = "Not safe: " + (n ? FormatCount(*n) : std::string("some")) + " unsafe data point(s) lie inside X'.";
    } else {
      out = "Not safe: a property is violated (see the table).";
    }
  } else {
    out = "Neither proved nor refuted";
    if (lo && hi && radius)
      out += ": r = " + r + " lies between the proved lower bound " + Down(*lo) + " and the attained upper bound " +
             Up(*hi) + " of the boundary's distance from c.";
    else
      out += " (see the table).";
  }
  // Gates that changed the verdict.
  if (verdict != safety) {
    std::string gates;
    for (const auto& [name, p] : props.items()) {
      if (name.rfind("gate_", 0) != 0) continue;
      const std::string s = StatusOf(p);
      if (s == "violated" || s == "inconclusive")
        gates += (gates.empty() ? "" : "; ") + name.substr(5) + " " + (s == "violated" ? "failed" : "not decided") +
                 " (" + StringAt(p, "detail").value_or(StringAt(p, "statement").value_or("")) + ")";
    }
    out += " But the property file's gates do not pass: " + gates + ".";
  }
  return out;
}

std::vector<Fact> KeyFacts(const nlohmann::json& c) {
  std::vector<Fact> facts;
  const nlohmann::json& props = Properties(c);
  const std::string unit = WorldUnit(c);
  const std::string area_unit = unit == "world units" ? "square world units" : unit + "^2";
  if (const auto r = NumberAt(c, "radius"))
    facts.push_back({"radius r", Radius(c, *r) + " (z-space)", "radius = " + FormatRadius(c, *r, 0), ""});
  if (const auto* cov = Find(props, "coverage"); cov && StatusOf(*cov) != "skipped") {
    if (const auto v = NumberAt(*cov, "value")) {
      const nlohmann::json* proved = Find(*cov, "proved");
      const auto lo = proved ? NumberAt(*proved, "lower") : std::nullopt;
      const auto hi = proved ? NumberAt(*proved, "upper") : std::nullopt;
      // Proved: the bracket, outward; measured: the measurement.
      std::string text = lo && hi ? CoverageBracket(*lo, *hi) : FormatPercent(*v) + " of the safe set";
      const auto a = NumberAt(*cov, "area_x_prime"), s = NumberAt(*cov, "area_safe_set");
      if (a && s) text += " (" + R(*a) + " of " + R(*s) + " " + area_unit + ")";
      if (lo && hi) text += "; proved " + Interval(*lo, *hi, 8);
      facts.push_back({"coverage area(X') / area(X_safe)", text,
                       lo && hi ? "coverage.proved.lower = " + FormatLowerExact(*lo) +
                                      "; coverage.proved.upper = " + FormatUpperExact(*hi)
                                : "coverage.value = " + FormatNumber(*v),
                       lo && hi ? "certified" : "measured"});
    }
  }
  const std::string lambda = NumberAt(c, "lambda") ? " at lambda = " + R(*NumberAt(c, "lambda")) : "";
  bool certified_speed = false, certified_kappa = false;
  if (const auto* v = Find(props, "velocity")) {
    if (const auto ub = NumberAt(*v, "upper_bound_world")) {
      facts.push_back({"planner speed |xdot|", "<= " + Up(*ub, 4) + " " + unit + "/s" + lambda,
                       "velocity.upper_bound_world = " + FormatUpperExact(*ub), StatusOf(*v)});
      certified_speed = true;
    }
  }
  if (const auto* s = FindPath(props, {"stability", "kappa"})) {
    if (const auto ub = NumberAt(*s, "upper_bound")) {
      facts.push_back({"overshoot constant kappa", "<= " + Up(*ub, 4),
                       "stability.kappa.upper_bound = " + FormatUpperExact(*ub), StatusOf(*Find(props, "stability"))});
      certified_kappa = true;
    }
  }
  // The robot's units: its top speed (--max-speed) and how long paths take at lambda.
  if (const auto* m = Find(props, "max_speed"); m && StatusOf(*m) == "certified") {
    const auto v = NumberAt(*m, "max_speed"), l = NumberAt(*m, "lambda"), u = NumberAt(*m, "certified_speed");
    if (v && l && u)
      facts.push_back(
          {"robot top speed",
           R(*v) + " " + unit + "/s: lambda = " + R(*l) + " (certified speed <= " + Up(*u, 4) + " " + unit + "/s)",
           "max_speed.lambda = " + FormatNumber(*l) + "; max_speed.certified_speed = " + FormatUpperExact(*u),
           "certified"});
  }
  if (const auto* t = Find(c, "typical_path")) {
    const auto z99 = NumberAt(*t, "z_line_99_percent_time"), ft = NumberAt(*t, "finite_time_arrival_time_median_pair");
    if (z99 && ft) {
      std::string text = R(*z99, 4) + " s to 99% of the way (any pair, the planner's z-line e^{-lambda t}); " +
                         R(*ft, 4) + " s for the median pair (finite-time flow, |z0 - z*| / lambda)";
      std::string exact = "typical_path.z_line_99_percent_time = " + FormatNumber(*z99) +
                          "; typical_path.finite_time_arrival_time_median_pair = " + FormatNumber(*ft);
      if (const auto c1 = NumberAt(*t, "certified_1_percent_time")) {
        text += "; every path within 1% of its start distance by " + Up(*c1, 4) + " s (certified kappa)";
        exact += "; typical_path.certified_1_percent_time = " + FormatUpperExact(*c1);
      }
      facts.push_back({"path time" + lambda, text, exact, ""});
    }
  }
  if (const auto* s = FindPath(props, {"lipschitz", "sigma_min"}))
    if (const auto lb = NumberAt(*s, "lower_bound"))
      facts.push_back({"sigma_min(G) on X'", ">= " + Down(*lb, 4),
                       "lipschitz.sigma_min.lower_bound = " + FormatLowerExact(*lb), StatusOf(*s)});
  if (const auto* l = Find(props, "local_bounds"); l && StatusOf(*l) == "measured") {
    if (!certified_speed)
      if (const auto v = NumberAt(*l, "velocity_bound_local_world"))
        facts.push_back({"planner speed |xdot|",
                         "<= " + Up(*v, 3) + " " + unit + "/s" +
                             (NumberAt(*l, "lambda") ? " at lambda = " + R(*NumberAt(*l, "lambda")) : ""),
                         "local_bounds.velocity_bound_local_world = " + FormatNumber(*v), "sampled, not proved"});
    if (!certified_kappa)
      if (const auto k = NumberAt(*l, "kappa_local"))
        facts.push_back({"overshoot constant kappa", "~ " + R(*k, 3), "local_bounds.kappa_local = " + FormatNumber(*k),
                         "sampled, not proved"});
  }
  for (const auto& [name, p] : props.items()) {
    if (name.rfind("gate_", 0) != 0) continue;
    const std::string s = StatusOf(p);
    const std::string word = s == "violated"       ? "FAILED"
                             : s == "inconclusive" ? "not decided"
                             : s == "skipped"      ? "skipped"
                                                   : "passed";
    const auto why = StringAt(p, "detail") ? StringAt(p, "detail") : StringAt(p, "statement");
    facts.push_back({"gate " + name.substr(5), word + (why ? ": " + *why : ""), "", s});
  }
  return facts;
}

std::string ResultText(const std::string& name, const nlohmann::json& p, const nlohmann::json& c) {
  const std::string unit = WorldUnit(c);
  const std::string status = StatusOf(p);
  if (status == "skipped") return StringAt(p, "detail").value_or("not run");
  const auto lo = NumberAt(p, "lower_bound"), hi = NumberAt(p, "upper_bound");
  if (name == "boundary_clearance" && lo && hi) {
    const std::string a = Down(*lo), b = Up(*hi);
    std::string gap;
    if (const auto g = NumberAt(p, "relative_gap")) gap = " (relative gap " + Up(*g, 2) + ")";
    return (a == b ? "r* = " + a : "r* in [" + a + ", " + b + "]") + gap;
  }
  if (name == "sphere_world") {
    const nlohmann::json* disks = Find(p, "disks");
    std::string s = std::to_string(disks ? disks->size() : 0) + " disk(s)";
    if (disks)
      for (const auto& d : *disks) {
        const nlohmann::json* m = Find(d, "ring_maximum");
        const auto hi = m ? NumberAt(*m, "upper_bound") : std::nullopt;
        const auto rho = NumberAt(d, "radius");
        s += "; ring max " + (hi ? "<= " + Up(*hi) : std::string("unbounded")) + (rho ? ", rho " + Up(*rho) : "") +
             " (" + StatusOf(d) + ")";
      }
    if (const nlohmann::json* di = Find(p, "disjoint_inside")) s += "; disks disjoint and inside: " + StatusOf(*di);
    return s;
  }
  if (name == "center_preimage") {
    const auto e = NumberAt(p, "enclosure_radius_world");
    const std::string where = status == "certified" ? "inside" : status == "violated" ? "outside" : "undecided";
    return where + (e ? ", enclosure " + Up(*e, 2) + " " + unit : "");
  }
  if (name == "coverage") {
    const nlohmann::json* proved = Find(p, "proved");
    const auto plo = proved ? NumberAt(*proved, "lower") : std::nullopt;
    const auto phi = proved ? NumberAt(*proved, "upper") : std::nullopt;
    if (plo && phi) return CoverageBracket(*plo, *phi);
    if (const auto v = NumberAt(p, "value")) return FormatPercent(*v) + " of the safe set";
  }
  if (name == "local_bounds") {
    std::string s;
    const auto smin = NumberAt(p, "sigma_min"), smax = NumberAt(p, "sigma_max");
    if (smin && smax) s = "sigma(G) in [" + Down(*smin, 3) + ", " + Up(*smax, 3) + "]";
    if (const auto v = NumberAt(p, "velocity_bound_local_world"))
      s += (s.empty() ? "" : "; ") + std::string("speed <= ") + Up(*v, 3) + " " + unit + "/s";
    if (!s.empty()) return s + " (sampled)";
  }
  if (name == "data") {
    const auto ui = NumberAt(p, "unsafe_inside"), up = NumberAt(p, "unsafe_points"), ss = NumberAt(p, "safe_share");
    std::string s;
    if (ui && up) s = FormatCount(*ui) + " of " + FormatCount(*up) + " unsafe points inside X'";
    if (ss) s += (s.empty() ? "" : "; ") + FormatPercent(*ss) + " of the safe points inside";
    if (!s.empty()) return s;
  }
  if (name == "lipschitz") {
    std::string s;
    if (const auto* m = Find(p, "sigma_min")) {
      const auto a = NumberAt(*m, "lower_bound"), b = NumberAt(*m, "upper_bound");
      if (a && b)
        s = "sigma_min " + Interval(*a, *b, 3);
      else if (a)
        s = "sigma_min >= " + Down(*a, 3);
    }
    if (const auto* m = Find(p, "sigma_max")) {
      const auto a = NumberAt(*m, "lower_bound"), b = NumberAt(*m, "upper_bound");
      if (b)
        s += (s.empty() ? "" : "; ") + std::string("sigma_max <= ") + Up(*b, 3) +
             (a ? " (attained " + Down(*a, 3) + ")" : "");
    }
    if (const auto n = NumberAt(p, "regions")) {
      s += (s.empty() ? "" : "; ") + FormatCount(*n) + " linear regions of g over conv(X_safe)";
      if (const auto in = NumberAt(p, "regions_x_prime")) s += ", " + FormatCount(*in) + " of them meet X'";
    }
    if (!s.empty()) return s;
  }
  if (name == "velocity") {
    std::string s;
    if (const auto ub = NumberAt(p, "upper_bound_world"))
      s = "|xdot| <= " + Up(*ub, 4) + " " + unit + "/s";
    else if (const auto ub2 = NumberAt(p, "upper_bound"))
      s = "|xdot| <= " + Up(*ub2, 4) + " (model units)/s";
    if (const auto* att = Find(p, "attained"))
      if (const auto v = NumberAt(*att, "value_world"))
        s += (s.empty() ? "" : ", ") + std::string("attained ") + Down(*v, 4);
    if (const auto pb = NumberAt(p, "paper_bound_world"))
      s += (s.empty() ? "" : "; ") + std::string("paper's bound ") + Up(*pb, 3);
    if (const auto l = NumberAt(p, "lambda")) s += " at lambda = " + R(*l);
    if (!s.empty()) return s;
  }
  if (name == "stability") {
    if (const auto* k = Find(p, "kappa")) {
      const auto a = NumberAt(*k, "lower_bound"), b = NumberAt(*k, "upper_bound");
      std::string s = b ? (a ? "kappa " + Interval(*a, *b, 6) : "kappa <= " + Up(*b, 4)) : "";
      if (const auto ks = NumberAt(p, "kappa_structural"))
        s += (s.empty() ? "" : "; ") + std::string("structural <= ") + Up(*ks, 3);
      if (!s.empty()) return s;
    }
  }
  if (name == "barrier") {
    std::string s;
    const auto m = NumberAt(p, "min_barrier_margin");
    if (m) s = "min margin >= " + Down(*m, 3);
    if (const auto r = NumberAt(p, "max_pushforward_residual"))
      s += (s.empty() ? "" : "; ") + std::string("residual <= ") + Up(*r, 2);
    if (m && *m < 0) s += "; " + std::string(kNegativeMarginWords);
    if (!s.empty()) return s;
  }
  if (name == "gradient_flow") {
    // S9: the natural gradient flow is proved; the plain gradient flow is searched for an outward point.
    std::string s;
    if (const auto* ng = Find(p, "natural_gradient"))
      s = "natural gradient flow: " +
          std::string(StatusOf(*ng) == "certified" ? "X' invariant (proved)" : StatusOf(*ng));
    if (const auto* gr = Find(p, "gradient")) {
      const std::string st = StatusOf(*gr);
      std::string t = "plain gradient flow: ";
      if (st == "violated") {
        t += "leaves X'";
        if (const auto w = PointOf(FindPath(*gr, {"witness", "boundary_world"})))
          t += " at " + PointText(*w) + " " + unit;
        if (const auto o = NumberAt(*gr, "max_outward")) t += " (outward speed " + Down(*o, 3) + ")";
      } else {
        t += st == "certified" ? "no outward point found" : st;
      }
      s += (s.empty() ? "" : "; ") + t;
    }
    if (!s.empty()) return s;
  }
  if (name == "moving_goal") {
    std::string s;
    if (const auto k = NumberAt(p, "kappa")) s = "kappa <= " + Up(*k, 4);
    if (const auto f = NumberAt(p, "tracking_floor"))
      s += (s.empty() ? "" : "; ") + std::string("tracking floor <= ") + Up(*f, 3) + " " + unit;
    if (const auto* sm = Find(p, "sampled"))
      if (const auto q = NumberAt(*sm, "max_ratio_to_bound"))
        s += (s.empty() ? "" : "; ") + std::string("sampled error / bound ") + Up(*q, 3);
    if (!s.empty()) return s;
  }
  if (name.rfind("gate_", 0) == 0) {
    if (const auto d = StringAt(p, "detail")) return *d;
    const auto limit = NumberAt(p, "limit");
    std::string s = limit ? "limit " + R(*limit, 4) : "";
    if (lo && hi) s += (s.empty() ? "" : "; ") + std::string("[") + Down(*lo, 4) + ", " + Up(*hi, 4) + "]";
    if (!s.empty()) return s;
  }
  if (lo && hi) return "[" + Down(*lo) + ", " + Up(*hi) + "]";
  if (lo) return ">= " + Down(*lo);
  if (hi) return "<= " + Up(*hi);
  if (const auto v = NumberAt(p, "value")) return "value " + R(*v);
  if (const auto* v = Find(p, "value")) return "value " + FormatValue(*v);
  return StringAt(p, "detail").value_or("");
}

std::string MethodText(const nlohmann::json& p) {
  const std::string m = StringAt(p, "method").value_or("");
  if (m.size() <= 40) return m;
  // A method written as a description: its first clause, the rest in the details.
  const size_t cut = m.find_first_of(";,(");
  return (cut != std::string::npos && cut > 0 && cut <= 40 ? m.substr(0, cut) : m.substr(0, 37)) + "...";
}

std::string ExactText(const std::string& name, const nlohmann::json& p) {
  std::string s;
  // Bounds on their safe side (the shortest such decimal that reads back to the double).
  auto add = [&](const std::string& label, const nlohmann::json* v, Rounding r) {
    if (!v || !v->is_number()) return;
    s += (s.empty() ? "" : "; ") + name + "." + label + " = " + FormatBoundExact(v->get<double>(), r);
  };
  add("lower_bound", Find(p, "lower_bound"), Rounding::kDown);
  add("upper_bound", Find(p, "upper_bound"), Rounding::kUp);
  add("value", Find(p, "value"), Rounding::kNearest);
  add("upper_bound_world", Find(p, "upper_bound_world"), Rounding::kUp);
  for (const char* sub : {"sigma_min", "sigma_max", "kappa"}) {
    if (const auto* m = Find(p, sub)) {
      add(std::string(sub) + ".lower_bound", Find(*m, "lower_bound"), Rounding::kDown);
      add(std::string(sub) + ".upper_bound", Find(*m, "upper_bound"), Rounding::kUp);
    }
  }
  return s;
}

std::vector<PropertyRow> PropertyRows(const nlohmann::json& c) {
  std::vector<PropertyRow> rows;
  const std::string unit = WorldUnit(c);
  for (const auto& [name, p] : Properties(c).items()) {
    PropertyRow row;
    row.name = name;
    row.status = StatusOf(p);
    row.statement = StringAt(p, "statement").value_or("");
    row.result = ResultText(name, p, c);
    row.exact = ExactText(name, p);
    row.method = MethodText(p);
    row.seconds = NumberAt(p, "seconds");
    row.property = &p;
    const nlohmann::json* natural = name == "gradient_flow" ? Find(p, "natural_gradient") : nullptr;
    const nlohmann::json* plain = name == "gradient_flow" ? Find(p, "gradient") : nullptr;
    if (!natural || !plain) {
      rows.push_back(row);
      continue;
    }
    PropertyRow n = row;
    n.name = name + ".natural_gradient";
    n.status = StatusOf(*natural);
    n.statement =
        "S9, the planner's flow: X' is forward invariant under the natural gradient flow "
        "G(x) xdot = lambda (z* - g(x)) for every goal in X'";
    n.result = n.status == "certified" ? "X' invariant (proved by an identity, no rounding enters)" : n.status;
    n.exact.clear();
    PropertyRow g = row;
    g.name = name + ".gradient";
    g.status = StatusOf(*plain);
    g.statement =
        "S9, a comparison outside the verdict (not the planner's flow): is X' forward invariant under the "
        "plain gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2?";
    if (g.status == "violated") {
      g.result = "no: it leaves X'";
      if (const auto w = PointOf(FindPath(*plain, {"witness", "boundary_world"})))
        g.result += " at " + PointText(*w) + " " + unit;
      if (const auto o = NumberAt(*plain, "max_outward")) g.result += " (outward speed >= " + Down(*o, 3) + ")";
      g.result += "; why the planner uses the natural gradient";
    } else {
      g.result = g.status == "certified" ? "no outward point found (searched, not proved)" : g.status;
    }
    g.exact.clear();
    g.seconds.reset();  // the parent's time covers both
    rows.push_back(n);
    rows.push_back(g);
  }
  return rows;
}

std::string NextStep(const nlohmann::json& c) {
  const std::string verdict = StringAt(c, "verdict").value_or("inconclusive");
  if (verdict == "certified") return "";
  const std::string safety = StringAt(c, "safety_verdict").value_or(verdict);
  const nlohmann::json& props = Properties(c);
  const nlohmann::json* bc = Find(props, "boundary_clearance");
  const auto lo = bc ? NumberAt(*bc, "lower_bound") : std::nullopt;
  const std::string unit = WorldUnit(c);
  if (safety == "certified") {
    return "The safety proof holds; a gate does not. Either relax the gate in the property file, or retrain: "
           "coverage grows with epochs and boundary samples, speed and kappa shrink with a smaller nu/mu "
           "(init_nu, init_mu in the training config).";
  }
  if (safety == "violated") {
    const nlohmann::json* cp = Find(props, "center_preimage");
    if (cp && StatusOf(*cp) == "violated")
      return "Choose a centre point inside the safe set (--center-point X,Y or center_point in the property file).";
    std::string s = "Certify a smaller radius";
    if (lo && *lo > 0) s += " (anything below " + Down(*lo) + " is provably safe; --radius max picks the largest)";
    s += ", or retrain with more boundary and unsafe samples near the witness";
    if (const auto w = bc ? PointOf(FindPath(*bc, {"witness", "x_world"})) : std::nullopt)
      s += " " + PointText(*w) + " " + unit;
    return s + ". The report's leak figure shows where g^-1(B) leaves the safe set.";
  }
  std::string s = "Not decided within the tolerance or budget: ";
  if (bc && StringAt(*bc, "method").value_or("") == "search")
    return s + "--method search only falsifies; run --method auto (exact for relu models) for a proof.";
  if (lo) s += "a radius below " + Down(*lo) + " is certifiable; ";
  return s + "or tighten --tolerance / raise the budget (branch-and-bound), or use a relu model for the exact sweep.";
}

}  // namespace diffeocert::reports::internal
