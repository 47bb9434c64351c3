#include "reports/report_text.h"

#include <cmath>

#include "reports/report_util.h"

namespace diffeocert::reports::internal {

namespace {

std::string R(double v, int digits = 5) { return FormatReadable(v, digits); }

// "= 0.00127" when the bounds agree at `digits`, else "in [a, b]".
std::string Interval(double a, double b, int digits) {
  const std::string x = R(a, digits), y = R(b, digits);
  return x == y ? "= " + x : "in [" + x + ", " + y + "]";
}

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
  std::string words = source->rfind(scenario, 0) == 0
                          ? "the built-in " + source->substr(scenario.size()) + " scenario"
                          : *source;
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
  const std::string r = radius ? R(*radius) : "n/a";
  std::string out;
  if (safety == "certified") {
    out = "Proved safe: every point of the safe set's boundary maps at distance at least " +
          (lo ? R(*lo) : std::string("r")) + " from the centre c (floating-point rounding included), so the set "
          "X' = g^-1(B(c, r)) with r = " + r + (max_mode ? " (the largest provable radius)" : "") +
          " lies inside the safe set, and planner trajectories between points of X' stay in it.";
  } else if (safety == "violated") {
    const nlohmann::json* cp = Find(props, "center_preimage");
    const nlohmann::json* data = Find(props, "data");
    if (cp && StatusOf(*cp) == "violated") {
      out = "Not safe: the preimage g^-1(c) of the ball's centre lies outside the safe set, so X' = g^-1(B(c, r)) "
            "is not inside it.";
    } else if (bc && StatusOf(*bc) == "violated") {
      const auto w = PointOf(FindPath(*bc, {"witness", "x_world"}));
      out = "Not safe at r = " + r + ": the boundary point " + (w ? PointText(*w) + " " + unit : std::string("reported")) +
            " maps at distance " + (hi ? R(*hi) : std::string("<= r")) + " <= r from the centre, so g^-1(B(c, r)) "
            "reaches outside the safe set.";
      if (lo && *lo > 0) out += " Radii below " + R(*lo) + " are provably safe.";
    } else if (data && StatusOf(*data) == "violated") {
      const auto n = NumberAt(*data, "unsafe_inside");
      out = "Not safe: " + (n ? R(*n) : std::string("some")) + " unsafe data point(s) lie inside X'.";
    } else {
      out = "Not safe: a property is violated (see the table).";
    }
  } else {
    out = "Neither proved nor refuted";
    if (lo && hi && radius)
      out += ": r = " + r + " lies between the proved lower bound " + R(*lo) + " and the attained upper bound " +
             R(*hi) + " of the boundary's distance from c.";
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
  if (const auto r = NumberAt(c, "radius")) facts.push_back({"radius r", R(*r) + " (z-space)", FormatNumber(*r), ""});
  if (const auto* cov = Find(props, "coverage"); cov && StatusOf(*cov) != "skipped") {
    if (const auto v = NumberAt(*cov, "value")) {
      std::string text = FormatPercent(*v) + " of the safe set";
      const auto a = NumberAt(*cov, "area_x_prime"), s = NumberAt(*cov, "area_safe_set");
      if (a && s) text += " (" + R(*a) + " of " + R(*s) + " " + area_unit + ")";
      const nlohmann::json* proved = Find(*cov, "proved");
      const auto lo = proved ? NumberAt(*proved, "lower") : std::nullopt;
      const auto hi = proved ? NumberAt(*proved, "upper") : std::nullopt;
      if (lo && hi) text += "; proved " + Interval(*lo, *hi, 8);
      facts.push_back({"coverage area(X') / area(X_safe)", text, FormatNumber(*v), lo && hi ? "certified" : "measured"});
    }
  }
  const std::string lambda = NumberAt(c, "lambda") ? " at lambda = " + R(*NumberAt(c, "lambda")) : "";
  bool certified_speed = false, certified_kappa = false;
  if (const auto* v = Find(props, "velocity")) {
    if (const auto ub = NumberAt(*v, "upper_bound_world")) {
      facts.push_back({"planner speed |xdot|", "<= " + R(*ub, 4) + " " + unit + "/s" + lambda, FormatNumber(*ub),
                       StatusOf(*v)});
      certified_speed = true;
    }
  }
  if (const auto* s = FindPath(props, {"stability", "kappa"})) {
    if (const auto ub = NumberAt(*s, "upper_bound")) {
      facts.push_back({"overshoot constant kappa", "<= " + R(*ub, 4), FormatNumber(*ub),
                       StatusOf(*Find(props, "stability"))});
      certified_kappa = true;
    }
  }
  if (const auto* s = FindPath(props, {"lipschitz", "sigma_min"}))
    if (const auto lb = NumberAt(*s, "lower_bound"))
      facts.push_back({"sigma_min(G) on X'", ">= " + R(*lb, 4), FormatNumber(*lb), StatusOf(*s)});
  if (const auto* l = Find(props, "local_bounds"); l && StatusOf(*l) == "measured") {
    if (!certified_speed)
      if (const auto v = NumberAt(*l, "velocity_bound_local_world"))
        facts.push_back({"planner speed |xdot|", "<= " + R(*v, 3) + " " + unit + "/s" +
                                                     (NumberAt(*l, "lambda") ? " at lambda = " + R(*NumberAt(*l, "lambda")) : ""),
                         FormatNumber(*v), "sampled, not proved"});
    if (!certified_kappa)
      if (const auto k = NumberAt(*l, "kappa_local"))
        facts.push_back({"overshoot constant kappa", "~ " + R(*k, 3), FormatNumber(*k), "sampled, not proved"});
  }
  for (const auto& [name, p] : props.items()) {
    if (name.rfind("gate_", 0) != 0) continue;
    const std::string s = StatusOf(p);
    const std::string word = s == "violated" ? "FAILED" : s == "inconclusive" ? "not decided" : s == "skipped" ? "skipped" : "passed";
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
    const std::string a = R(*lo), b = R(*hi);
    std::string gap;
    if (const auto g = NumberAt(p, "relative_gap")) gap = " (relative gap " + R(*g, 2) + ")";
    return (a == b ? "r* = " + a : "r* in [" + a + ", " + b + "]") + gap;
  }
  if (name == "center_preimage") {
    const auto e = NumberAt(p, "enclosure_radius_world");
    const std::string where = status == "certified" ? "inside" : status == "violated" ? "outside" : "undecided";
    return where + (e ? ", enclosure " + R(*e, 2) + " " + unit : "");
  }
  if (name == "coverage") {
    if (const auto v = NumberAt(p, "value")) return FormatPercent(*v) + " of the safe set";
  }
  if (name == "local_bounds") {
    std::string s;
    const auto smin = NumberAt(p, "sigma_min"), smax = NumberAt(p, "sigma_max");
    if (smin && smax) s = "sigma(G) in [" + R(*smin, 3) + ", " + R(*smax, 3) + "]";
    if (const auto v = NumberAt(p, "velocity_bound_local_world"))
      s += (s.empty() ? "" : "; ") + std::string("speed <= ") + R(*v, 3) + " " + unit + "/s";
    if (!s.empty()) return s + " (sampled)";
  }
  if (name == "data") {
    const auto ui = NumberAt(p, "unsafe_inside"), up = NumberAt(p, "unsafe_points"), ss = NumberAt(p, "safe_share");
    std::string s;
    if (ui && up) s = R(*ui) + " of " + R(*up) + " unsafe points inside X'";
    if (ss) s += (s.empty() ? "" : "; ") + FormatPercent(*ss) + " of the safe points inside";
    if (!s.empty()) return s;
  }
  if (name == "lipschitz") {
    std::string s;
    if (const auto* m = Find(p, "sigma_min")) {
      const auto a = NumberAt(*m, "lower_bound"), b = NumberAt(*m, "upper_bound");
      if (a && b) s = "sigma_min " + Interval(*a, *b, 3);
      else if (a) s = "sigma_min >= " + R(*a, 3);
    }
    if (const auto* m = Find(p, "sigma_max")) {
      const auto a = NumberAt(*m, "lower_bound"), b = NumberAt(*m, "upper_bound");
      if (b) s += (s.empty() ? "" : "; ") + std::string("sigma_max <= ") + R(*b, 3) + (a ? " (attained " + R(*a, 3) + ")" : "");
    }
    if (const auto n = NumberAt(p, "regions")) s += (s.empty() ? "" : "; ") + R(*n) + " regions";
    if (!s.empty()) return s;
  }
  if (name == "velocity") {
    std::string s;
    if (const auto ub = NumberAt(p, "upper_bound_world")) s = "|xdot| <= " + R(*ub, 4) + " " + unit + "/s";
    else if (const auto ub2 = NumberAt(p, "upper_bound")) s = "|xdot| <= " + R(*ub2, 4) + " (model units)/s";
    if (const auto* att = Find(p, "attained"))
      if (const auto v = NumberAt(*att, "value_world")) s += (s.empty() ? "" : ", ") + std::string("attained ") + R(*v, 4);
    if (const auto pb = NumberAt(p, "paper_bound_world")) s += (s.empty() ? "" : "; ") + std::string("paper's bound ") + R(*pb, 3);
    if (const auto l = NumberAt(p, "lambda")) s += " at lambda = " + R(*l);
    if (!s.empty()) return s;
  }
  if (name == "stability") {
    if (const auto* k = Find(p, "kappa")) {
      const auto a = NumberAt(*k, "lower_bound"), b = NumberAt(*k, "upper_bound");
      std::string s = b ? (a ? "kappa " + Interval(*a, *b, 3) : "kappa <= " + R(*b, 3)) : "";
      if (const auto ks = NumberAt(p, "kappa_structural")) s += (s.empty() ? "" : "; ") + std::string("structural ") + R(*ks, 3);
      if (!s.empty()) return s;
    }
  }
  if (name == "barrier") {
    std::string s;
    if (const auto m = NumberAt(p, "min_barrier_margin")) s = "min margin " + R(*m, 3);
    if (const auto r = NumberAt(p, "max_pushforward_residual")) s += (s.empty() ? "" : "; ") + std::string("residual ") + R(*r, 2);
    if (!s.empty()) return s;
  }
  if (name == "gradient_flow") {
    // S9: the natural gradient flow is proved; the plain gradient flow is searched for an outward point.
    std::string s;
    if (const auto* ng = Find(p, "natural_gradient"))
      s = "natural gradient flow: " + std::string(StatusOf(*ng) == "certified" ? "X' invariant (proved)"
                                                                               : StatusOf(*ng));
    if (const auto* gr = Find(p, "gradient")) {
      const std::string st = StatusOf(*gr);
      std::string t = "plain gradient flow: ";
      if (st == "violated") {
        t += "leaves X'";
        if (const auto w = PointOf(FindPath(*gr, {"witness", "boundary_world"}))) t += " at " + PointText(*w) + " " + unit;
        if (const auto o = NumberAt(*gr, "max_outward")) t += " (outward speed " + R(*o, 3) + ")";
      } else {
        t += st == "certified" ? "no outward point found" : st;
      }
      s += (s.empty() ? "" : "; ") + t;
    }
    if (!s.empty()) return s;
  }
  if (name == "moving_goal") {
    std::string s;
    if (const auto k = NumberAt(p, "kappa")) s = "kappa " + R(*k, 4);
    if (const auto f = NumberAt(p, "tracking_floor")) s += (s.empty() ? "" : "; ") + std::string("tracking floor ") + R(*f, 3) + " " + unit;
    if (const auto* sm = Find(p, "sampled"))
      if (const auto q = NumberAt(*sm, "max_ratio_to_bound"))
        s += (s.empty() ? "" : "; ") + std::string("sampled error / bound ") + R(*q, 3);
    if (!s.empty()) return s;
  }
  if (name.rfind("gate_", 0) == 0) {
    if (const auto d = StringAt(p, "detail")) return *d;
    const auto limit = NumberAt(p, "limit");
    std::string s = limit ? "limit " + R(*limit, 4) : "";
    if (lo && hi) s += (s.empty() ? "" : "; ") + std::string("[") + R(*lo, 4) + ", " + R(*hi, 4) + "]";
    if (!s.empty()) return s;
  }
  if (lo && hi) return "[" + R(*lo) + ", " + R(*hi) + "]";
  if (lo) return ">= " + R(*lo);
  if (hi) return "<= " + R(*hi);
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
  (void)name;
  std::string s;
  auto add = [&](const std::string& label, const nlohmann::json* v) {
    if (!v || !v->is_number()) return;
    s += (s.empty() ? "" : "; ") + label + " = " + FormatValue(*v);
  };
  add("lower_bound", Find(p, "lower_bound"));
  add("upper_bound", Find(p, "upper_bound"));
  add("value", Find(p, "value"));
  add("upper_bound_world", Find(p, "upper_bound_world"));
  for (const char* sub : {"sigma_min", "sigma_max", "kappa"}) {
    if (const auto* m = Find(p, sub)) {
      add(std::string(sub) + ".lower_bound", Find(*m, "lower_bound"));
      add(std::string(sub) + ".upper_bound", Find(*m, "upper_bound"));
    }
  }
  return s;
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
    if (lo && *lo > 0) s += " (anything below " + R(*lo) + " is provably safe; --radius max picks the largest)";
    s += ", or retrain with more boundary and unsafe samples near the witness";
    if (const auto w = bc ? PointOf(FindPath(*bc, {"witness", "x_world"})) : std::nullopt)
      s += " " + PointText(*w) + " " + unit;
    return s + ". The report's leak figure shows where g^-1(B) leaves the safe set.";
  }
  std::string s = "Not decided within the tolerance or budget: ";
  if (bc && StringAt(*bc, "method").value_or("") == "search")
    return s + "--method search only falsifies; run --method auto (exact for relu models) for a proof.";
  if (lo) s += "a radius below " + R(*lo) + " is certifiable; ";
  return s + "or tighten --tolerance / raise the budget (branch-and-bound), or use a relu model for the exact sweep.";
}

}  // namespace diffeocert::reports::internal
