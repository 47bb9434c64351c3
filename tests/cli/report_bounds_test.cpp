// Every bound the reports display, against its exact value in the certificate
// JSON: a displayed upper bound must be >= the double, a lower bound <= it
// (issue 28: "kappa <= 1059" for a proved 1059.45). Real certificates: the
// shipped model through examples/corridor.property.yaml (certified, and
// violated at r = 2.6), and the test vector tv_uneven on the corridor. The
// walk reads the HTML (text, tooltips, embedded figures), the Markdown, the
// JUnit XML, the figures' SVG files and stderr; any number after <= or >= (or
// in a [lo, hi] bracket) that no rule below names fails the test, so a new
// displayed bound cannot slip past it unchecked.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/cli/cli_run.h"
#include "tests/support/exact_decimal.h"
#include "tests/support/test_support.h"

namespace diffeocert {
namespace {

using testing::Compare;
using testing::Diffeocert;
using testing::OfDecimal;
using testing::OfDouble;
using testing::Slurp;

const std::string kSource = DIFFEOCERT_SOURCE_DIR;

// How a displayed number relates to the JSON value it shows.
enum class Side {
  kUpper,   // displayed >= value
  kLower,   // displayed <= value
  kEqual,   // a count: displayed == value
  kRadius,  // the radius as a claim: safe at r needs r <= the proved clearance, violated at r needs r >= the
            // witness's distance (boundary_clearance's lower / upper bound)
  kBoth,    // "= x" for a bracket: x <= .../lower and x >= .../upper (the path names the pair's parent)
  kNone,    // a limit or parameter the user gave, not a bound
};

struct Target {
  std::string path;  // JSON pointer below /properties ("" for kNone), or "/radius"
  Side side;
  bool percent = false;
};

struct Rule {
  std::string name;
  std::string pattern;          // # stands for a number
  std::vector<Target> targets;  // one per capture group
};

const std::string kNumber = R"((-?[0-9]+(?:\.[0-9]+)?(?:e[-+][0-9]+)?))";

// # in a pattern: a number.
std::string Expand(const std::string& pattern) {
  std::string out;
  for (char ch : pattern) out += ch == '#' ? kNumber : std::string(1, ch);
  return out;
}

Target Up(const std::string& p) { return {p, Side::kUpper}; }
Target Down(const std::string& p) { return {p, Side::kLower}; }
Target UpPct(const std::string& p) { return {p, Side::kUpper, true}; }
Target DownPct(const std::string& p) { return {p, Side::kLower, true}; }
Target Count(const std::string& p) { return {p, Side::kEqual}; }
Target Both(const std::string& p) { return {p, Side::kBoth}; }
Target R() { return {"/radius", Side::kRadius}; }
Target Limit() { return {"", Side::kNone}; }

const std::string P = "/properties";

// The displayed bounds and where each comes from, for every renderer: regular
// expressions with # for a number, one target per number.
std::vector<Rule> Rules() {
  const std::string bc = P + "/boundary_clearance", lip = P + "/lipschitz", vel = P + "/velocity",
                    kap = P + "/stability/kappa", bar = P + "/barrier", cov = P + "/coverage/proved";
  return {
      // Headline, next step, key facts (HTML and Markdown, report_text.cpp).
      {"headline lower bound", R"(at distance at least # from the centre)", {Down(bc + "/lower_bound")}},
      {"headline r", R"(with r = #)", {R()}},
      {"violated headline",
       R"(Not safe at r = #: the boundary point \(#, #\) m maps at distance # <= r)",
       {R(), Limit(), Limit(), Up(bc + "/upper_bound")}},
      {"provably safe below", R"(Radii below # are provably safe)", {Down(bc + "/lower_bound")}},
      {"anything below", R"(anything below # is provably safe)", {Down(bc + "/lower_bound")}},
      {"radius fact", R"(radius r\W+# \(z-space\))", {R()}},
      {"coverage fact", R"(#% to #% of the safe set)", {DownPct(cov + "/lower"), UpPct(cov + "/upper")}},
      {"coverage proved", R"(proved in \[#, #\])", {Down(cov + "/lower"), Up(cov + "/upper")}},
      {"speed fact", R"(planner speed \|xdot\|\W+<= # m/s)", {Up(vel + "/upper_bound_world")}},
      {"kappa fact", R"(overshoot constant kappa\W+<= #\b)", {Up(kap + "/upper_bound")}},
      {"sigma_min fact", R"(sigma_min\(G\) on X'\W+>= #)", {Down(lip + "/sigma_min/lower_bound")}},
      {"coverage gate",
       R"(proved coverage >= #% >= required #%)",
       {DownPct(P + "/gate_min_coverage/proved_lower"), Limit()}},
      {"coverage gate statement", R"(area\(X_safe\) >= #)", {Limit()}},
      // Statements of identities, not bounds: "... >= 0 for the exact flow", "margin is >= 0 by Prop. 1".
      {"barrier identity", R"(\) >= # for the exact flow)", {Limit()}},
      {"margin identity", R"(margin is >= # by Prop)", {Limit()}},
      // The properties table's results.
      {"r* bracket", R"(r\* in \[#, #\])", {Down(bc + "/lower_bound"), Up(bc + "/upper_bound")}},
      {"r* equal", R"(r\* = #)", {Both(bc)}},
      {"relative gap", R"(relative gap #)", {Up(bc + "/relative_gap")}},
      {"enclosure", R"(enclosure # m)", {Up(P + "/center_preimage/enclosure_radius_world")}},
      {"sigma_min bracket",
       R"(sigma_min in \[#, #\])",
       {Down(lip + "/sigma_min/lower_bound"), Up(lip + "/sigma_min/upper_bound")}},
      {"sigma_min equal", R"(sigma_min = #)", {Both(lip + "/sigma_min")}},
      {"sigma_max result",
       R"(sigma_max <= # \(attained #\))",
       {Up(lip + "/sigma_max/upper_bound"), Down(lip + "/sigma_max/witness/value")}},
      {"regions result",
       R"(# linear regions of g over conv\(X_safe\), # of them meet X')",
       {Count(lip + "/regions"), Count(lip + "/regions_x_prime")}},
      {"velocity result",
       R"(\|xdot\| <= # m/s, attained #; paper's bound #)",
       {Up(vel + "/upper_bound_world"), Down(vel + "/attained/value_world"), Up(vel + "/paper_bound_world")}},
      {"kappa bracket", R"(kappa in \[#, #\])", {Down(kap + "/lower_bound"), Up(kap + "/upper_bound")}},
      {"kappa equal", R"(kappa = #)", {Both(kap)}},
      {"structural kappa", R"(structural <= #)", {Up(P + "/stability/kappa_structural")}},
      {"barrier result",
       R"(min margin >= #; residual <= #)",
       {Down(bar + "/min_barrier_margin"), Up(bar + "/max_pushforward_residual")}},
      {"outward speed", R"(outward speed >= #)", {Down(P + "/gradient_flow/gradient/max_outward")}},
      // The HTML's constants table: the rounded bound, then every digit.
      {"sigma_min row",
       R"(sigma_min\(G\(x\)\) over X' \[#, #\] lower #, upper #)",
       {Down(lip + "/sigma_min/lower_bound"), Up(lip + "/sigma_min/upper_bound"), Down(lip + "/sigma_min/lower_bound"),
        Up(lip + "/sigma_min/upper_bound")}},
      {"sigma_max row",
       R"(sigma_max\(G\(x\)\) over X' \[#, #\] lower #, upper #)",
       {Down(lip + "/sigma_max/lower_bound"), Up(lip + "/sigma_max/upper_bound"), Down(lip + "/sigma_max/lower_bound"),
        Up(lip + "/sigma_max/upper_bound")}},
      {"sigma_max hull row",
       R"(over the hull of the safe set, conv\(X_safe\) \[#, #\] lower #, upper #)",
       {Down(lip + "/sigma_max_hull/lower_bound"), Up(lip + "/sigma_max_hull/upper_bound"),
        Down(lip + "/sigma_max_hull/lower_bound"), Up(lip + "/sigma_max_hull/upper_bound")}},
      {"mu row",
       R"(structural mu_g \(sigma_min everywhere\) >= # #)",
       {Down(lip + "/structural_mu"), Down(lip + "/structural_mu")}},
      {"nu row",
       R"(structural nu_g \(sigma_max everywhere\) <= # #)",
       {Up(lip + "/structural_nu"), Up(lip + "/structural_nu")}},
      {"regions row",
       R"(linear regions of g over conv\(X_safe\) # #)",
       {Count(lip + "/regions"), Count(lip + "/regions")}},
      {"regions X' row",
       R"(linear regions of g that meet X' # #)",
       {Count(lip + "/regions_x_prime"), Count(lip + "/regions_x_prime")}},
      {"speed row",
       R"(planner speed \|f\(x, x\*\)\|, certified <= # m/s #)",
       {Up(vel + "/upper_bound_world"), Up(vel + "/upper_bound_world")}},
      {"speed model row",
       R"(planner speed, model units <= # /s #)",
       {Up(vel + "/upper_bound"), Up(vel + "/upper_bound")}},
      {"attained row",
       R"(planner speed attained >= # m/s #)",
       {Down(vel + "/attained/value_world"), Down(vel + "/attained/value_world")}},
      {"paper row",
       R"(paper's structural speed bound <= # m/s #)",
       {Up(vel + "/paper_bound_world"), Up(vel + "/paper_bound_world")}},
      {"finite-time row",
       R"(finite-time speed bound \[#, #\] m/s #, #)",
       {Down(vel + "/finite_time/lower_bound_world"), Up(vel + "/finite_time/upper_bound_world"),
        Down(vel + "/finite_time/lower_bound_world"), Up(vel + "/finite_time/upper_bound_world")}},
      {"kappa row",
       R"(overshoot constant kappa \[#, #\] lower #, upper #)",
       {Down(kap + "/lower_bound"), Up(kap + "/upper_bound"), Down(kap + "/lower_bound"), Up(kap + "/upper_bound")}},
      {"structural kappa row",
       R"(structural kappa nu_g / mu_g <= # #)",
       {Up(P + "/stability/kappa_structural"), Up(P + "/stability/kappa_structural")}},
      {"residual row",
       R"(max push-forward residual <= # #)",
       {Up(bar + "/max_pushforward_residual"), Up(bar + "/max_pushforward_residual")}},
      {"margin row",
       R"(min barrier margin \(units of lambda r\^2\) >= # \(negative only[^)]*\) #)",
       {Down(bar + "/min_barrier_margin"), Down(bar + "/min_barrier_margin")}},
      {"margin row (positive)",
       R"(min barrier margin \(units of lambda r\^2\) >= # #)",
       {Down(bar + "/min_barrier_margin"), Down(bar + "/min_barrier_margin")}},
      // Tooltips: "boundary_clearance.lower_bound = 2.44..." (title attributes, dotted paths).
      // Figures (SVG, standalone and inside the HTML).
      {"clearance witness", R"(witness: r\* <= # at s = )", {Up("/figures/clearance_profile/witness/distance")}},
      {"world witness", R"(witness: r\* <= #(?![0-9.]| at s))", {Up(bc + "/witness/value")}},
      {"ball label", R"(ball B\(c, r\), r = #)", {R()}},
      {"sigma_min witness", R"(sigma_min witness: sigma_min <= #)", {Up(lip + "/sigma_min/witness/value")}},
      {"sigma_max witness", R"(sigma_max witness: sigma_max >= #)", {Down(lip + "/sigma_max/witness/value")}},
      {"colour bar minimum", R"(colorbar-minimum >= #)", {Down(lip + "/sigma_min/lower_bound")}},
      {"leak depth", R"(deepest: <= # m outside)", {Up("/figures/leak/depth")}},
      {"leak caption", R"(\(at most # m outside\))", {Up("/figures/leak/depth")}},
      // JUnit (every digit) and stderr; the explanation is in both.
      {"junit bounds", R"(@([a-z_]+)@[^@]*?bounds \[#, #\])", {}},
      {"explanation lower", R"(maps at distance >= #)", {Down(bc + "/lower_bound")}},
      {"explanation upper", R"(maps at distance <= # <= r = #)", {Up(bc + "/upper_bound"), R()}},
      {"explanation r", R"(> r = #)", {R()}},
      {"stderr radius", R"((?:certified|violated|inconclusive) at radius #)", {R()}},
      {"junit radius", R"((?:; r = |radius: )#)", {R()}},
      {"clearance r line", R"(\br = #)", {R()}},
  };
}

// HTML/SVG/XML to text: tags become spaces (a colour bar's bottom tick is marked),
// entities decoded, title attributes kept as "@title: ...@" lines.
std::string MarkupToText(std::string s, std::vector<std::string>* titles) {
  static const std::regex title(R"re(title="([^"]*)")re");
  for (std::sregex_iterator it(s.begin(), s.end(), title), end; it != end; ++it) titles->push_back((*it)[1]);
  // The colour bar's ticks: its first text is the certified minimum.
  for (std::size_t at = s.find("<g class=\"colorbar\">"); at != std::string::npos;
       at = s.find("<g class=\"colorbar\">", at + 1)) {
    const std::size_t text = s.find("<text", at);
    if (text != std::string::npos) s.insert(text, " colorbar-minimum ");
  }
  std::string out;
  bool in_tag = false;
  for (char ch : s) {
    if (ch == '<') in_tag = true;
    if (!in_tag) out += ch;
    if (ch == '>') {
      in_tag = false;
      out += ' ';
    }
  }
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&#39;", "'"}, {"&amp;", "&"}}) {
    for (std::size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + to.size()))
      out.replace(at, from.size(), to);
    for (auto& t : *titles)
      for (std::size_t at = t.find(from); at != std::string::npos; at = t.find(from, at + to.size()))
        t.replace(at, from.size(), to);
  }
  return out;
}

std::string Collapse(const std::string& s) {
  std::string out;
  for (char ch : s) {
    const bool space = ch == ' ' || ch == '\n' || ch == '\t' || ch == '\r';
    if (space && (out.empty() || out.back() == ' ')) continue;
    out += space ? ' ' : ch;
  }
  return out;
}

// Markdown: drop the escapes and the table bars.
std::string MarkdownToText(const std::string& md) {
  std::string out;
  for (std::size_t i = 0; i < md.size(); ++i) {
    if (md[i] == '\\' && i + 1 < md.size()) {
      out += md[++i];
    } else if (md[i] == '|') {
      out += ' ';
    } else {
      out += md[i];
    }
  }
  return out;
}

struct Walk {
  int checked = 0;
  std::set<std::string> paths;       // every JSON value a displayed bound was checked against
  std::vector<std::string> wrong;    // a displayed bound on the wrong side of its value
  std::vector<std::string> unknown;  // a displayed bound no rule names
};

const nlohmann::json* At(const nlohmann::json& c, const std::string& pointer) {
  try {
    const nlohmann::json& v = c.at(nlohmann::json::json_pointer(pointer));
    return v.is_number() ? &v : nullptr;
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

void Check(const nlohmann::json& c, const std::string& where, const std::string& shown, const Target& t, Walk* w) {
  if (t.side == Side::kNone) return;
  if (t.side == Side::kRadius) {
    const std::string safety = c.value("safety_verdict", c.value("verdict", ""));
    const std::string bc = "/properties/boundary_clearance";
    if (safety == "certified")
      Check(c, where + " (r)", shown, Down(bc + "/lower_bound"), w);
    else if (safety == "violated" && c["properties"]["boundary_clearance"].value("status", "") == "violated")
      Check(c, where + " (r)", shown, Up(bc + "/upper_bound"), w);
    w->paths.insert(t.path);
    return;
  }
  if (t.side == Side::kBoth) {
    Check(c, where, shown, Down(t.path + "/lower_bound"), w);
    Check(c, where, shown, Up(t.path + "/upper_bound"), w);
    return;
  }
  const nlohmann::json* v = At(c, t.path);
  if (!v) {
    w->wrong.push_back(where + ": " + shown + " shows " + t.path + ", which the certificate does not hold");
    return;
  }
  testing::Exact d = OfDecimal(shown);
  if (t.percent) d.e10 -= 2;
  const int cmp = Compare(d, OfDouble(v->get<double>()));
  const Side side = t.side;
  const bool ok = side == Side::kUpper ? cmp >= 0 : side == Side::kLower ? cmp <= 0 : cmp == 0;
  ++w->checked;
  w->paths.insert(t.path);
  if (!ok)
    w->wrong.push_back(where + ": " + shown + (t.percent ? "%" : "") +
                       (side == Side::kUpper   ? " is below the upper bound "
                        : side == Side::kLower ? " is above the lower bound "
                                               : " is not ") +
                       t.path + " = " + v->dump());
}

// Applies the rules to one text, then looks for any bound-like number left unchecked.
void WalkText(const nlohmann::json& c, const std::string& where, const std::string& raw, Walk* w) {
  const std::string text = Collapse(raw);
  std::vector<bool> consumed(text.size(), false);
  for (const Rule& rule : Rules()) {
    const std::regex re(Expand(rule.pattern));
    for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) {
      const std::smatch& m = *it;
      if (rule.name == "junit bounds") {  // "@name@ ... bounds [lo, hi]": the testcase's own property
        const std::string prop = "/properties/" + m[1].str();
        Check(c, where + " (" + rule.name + ")", m[2], Down(prop + "/lower_bound"), w);
        Check(c, where + " (" + rule.name + ")", m[3], Up(prop + "/upper_bound"), w);
        for (int g : {2, 3})
          for (auto k = m.position(g); k < m.position(g) + m.length(g); ++k) consumed[k] = true;
        continue;
      }
      for (std::size_t g = 0; g < rule.targets.size() && g + 1 < m.size(); ++g) {
        bool already = true;
        for (auto k = m.position(g + 1); k < m.position(g + 1) + m.length(g + 1); ++k) already = already && consumed[k];
        if (already) continue;  // an earlier, more specific rule checked it
        Check(c, where + " (" + rule.name + ")", m[g + 1], rule.targets[g], w);
        for (auto k = m.position(g + 1); k < m.position(g + 1) + m.length(g + 1); ++k) consumed[k] = true;
      }
    }
  }
  // A number after <= / >= or in a bracket that no rule named.
  static const std::regex bound_like(Expand(R"((?:<=|>=|<|>) ~?#|(?:in|bounds) \[#, #\])"));
  for (std::sregex_iterator it(text.begin(), text.end(), bound_like), end; it != end; ++it)
    for (std::size_t g = 1; g < it->size(); ++g) {
      if (!(*it)[g].matched || consumed[it->position(g)]) continue;
      const auto from = std::max<std::ptrdiff_t>(0, it->position() - 60);
      w->unknown.push_back(where + ": \"" + text.substr(from, it->position() - from + it->length() + 10) + "\"");
    }
}

// Tooltips: "lipschitz.sigma_min.lower_bound = 0.296...; radius = 2.44..." (dotted paths below properties).
void WalkTitles(const nlohmann::json& c, const std::string& where, const std::vector<std::string>& titles, Walk* w) {
  static const std::regex item(Expand(R"(([a-z_]+(?:\.[a-z_]+)*) = #)"));
  for (const std::string& t : titles)
    for (std::sregex_iterator it(t.begin(), t.end(), item), end; it != end; ++it) {
      const std::string dotted = (*it)[1];
      std::string pointer = dotted == "radius" ? "/radius" : "/properties/" + dotted;
      for (char& ch : pointer)
        if (ch == '.') ch = '/';
      const std::string last = dotted.substr(dotted.find_last_of('.') + 1);
      const Side side = dotted == "radius"                        ? Side::kRadius
                        : last.find("lower") != std::string::npos ? Side::kLower
                        : last.find("upper") != std::string::npos ? Side::kUpper
                                                                  : Side::kNone;
      Check(c, where + " (title)", (*it)[2], {pointer, side}, w);
    }
}

// JUnit: each testcase's text tagged with its name ("@lipschitz@ ...").
std::string JunitToText(const std::string& xml, std::vector<std::string>* titles) {
  std::string tagged = xml;
  static const std::regex testcase(R"re(<testcase name="([^"]*)")re");
  tagged = std::regex_replace(tagged, testcase, " @$1@ $&");
  return MarkupToText(tagged, titles);
}

struct Reports {
  nlohmann::json certificate;
  std::map<std::string, std::string> texts;  // what -> text, walked with the rules
  std::vector<std::string> titles;           // the HTML's tooltips
};

Reports Certify(const std::string& args, int expected_code) {
  const std::string dir = testing::TempDir();
  const testing::CliRun run = Diffeocert(args + " --json " + dir + "/c.json --html " + dir + "/r.html --markdown " +
                                             dir + "/r.md --junit " + dir + "/r.xml --figures " + dir + "/fig",
                                         "cd " + kSource + " &&");
  EXPECT_EQ(run.code, expected_code) << run.err;
  Reports r;
  r.certificate = nlohmann::json::parse(Slurp(dir + "/c.json"));
  std::vector<std::string> ignored;
  r.texts["html"] = MarkupToText(Slurp(dir + "/r.html"), &r.titles);
  r.texts["markdown"] = MarkdownToText(Slurp(dir + "/r.md"));
  r.texts["junit"] = JunitToText(Slurp(dir + "/r.xml"), &ignored);
  r.texts["stderr"] = run.err;
  for (const auto& f : std::filesystem::directory_iterator(dir + "/fig"))
    if (f.path().extension() == ".svg")
      r.texts["figure " + f.path().filename().string()] = MarkupToText(Slurp(f.path()), &ignored);
  std::filesystem::remove_all(dir);
  return r;
}

Walk WalkAll(const Reports& r) {
  Walk w;
  for (const auto& [what, text] : r.texts) WalkText(r.certificate, what, text, &w);
  WalkTitles(r.certificate, "html", r.titles, &w);
  return w;
}

std::string Lines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "\n  " + x;
  return s;
}

const std::string kShipped = "certify --model models/corridor.safetensors --property examples/corridor.property.yaml";

TEST(ReportBoundsTest, ShippedModelEveryDisplayedBoundIsOnItsSafeSide) {
  const Reports r = Certify(kShipped, 0);
  ASSERT_EQ(r.certificate["verdict"], "certified");
  const Walk w = WalkAll(r);
  EXPECT_TRUE(w.wrong.empty()) << w.wrong.size() << " displayed bounds on the wrong side:" << Lines(w.wrong);
  EXPECT_TRUE(w.unknown.empty()) << "displayed bounds no rule checks:" << Lines(w.unknown);
  // The walk saw the bounds the review named, in the renderers that show them.
  for (const char* path :
       {"/properties/stability/kappa/upper_bound", "/properties/lipschitz/sigma_min/lower_bound",
        "/properties/boundary_clearance/lower_bound", "/properties/coverage/proved/lower",
        "/properties/velocity/upper_bound_world", "/properties/lipschitz/sigma_max_hull/upper_bound",
        "/properties/barrier/min_barrier_margin", "/properties/lipschitz/regions", "/radius",
        "/properties/lipschitz/sigma_min/witness/value", "/figures/clearance_profile/witness/distance"})
    EXPECT_TRUE(w.paths.count(path)) << path << " was not displayed (or no rule matched it)";
  EXPECT_GT(w.checked, 80);
  // Issue 28's kind (kappa 1059.45 showed as <= 1059 on the model shipped before): the retrained
  // model's kappa 565.1131 shows as <= 565.2 (not 565.1), sigma_min 0.3256390 as >= 0.3256.
  const std::string md = Collapse(r.texts.at("markdown"));
  EXPECT_NE(md.find("overshoot constant kappa <= 565.2 certified"), std::string::npos) << md;
  EXPECT_NE(md.find("sigma_min(G) on X' >= 0.3256 certified"), std::string::npos) << md;
}

TEST(ReportBoundsTest, ShippedModelViolatedRadiusRoundsUp) {
  const Reports r = Certify(kShipped + " --radius 2.6", 1);
  ASSERT_EQ(r.certificate["verdict"], "violated");
  const Walk w = WalkAll(r);
  EXPECT_TRUE(w.wrong.empty()) << Lines(w.wrong);
  EXPECT_TRUE(w.unknown.empty()) << Lines(w.unknown);
  EXPECT_TRUE(w.paths.count("/properties/boundary_clearance/upper_bound"));
  EXPECT_TRUE(w.paths.count("/figures/leak/depth"));
  // The world figure says what it shows: not a certified set.
  EXPECT_EQ(r.texts.at("figure figure-world.svg").find("the certified set X'"), std::string::npos);
}

TEST(ReportBoundsTest, TestVectorEveryDisplayedBoundIsOnItsSafeSide) {
  const Reports r =
      Certify("certify --model " + testing::TestVector("tv_uneven.safetensors") + " --scenario corridor", 0);
  ASSERT_EQ(r.certificate["verdict"], "certified");
  const Walk w = WalkAll(r);
  EXPECT_TRUE(w.wrong.empty()) << Lines(w.wrong);
  EXPECT_TRUE(w.unknown.empty()) << Lines(w.unknown);
  EXPECT_GT(w.checked, 60);
}

// The committed examples are reports users read first: the same walk over
// them (the leak figure is of another, violated run; plan-*.svg of `plan`).
TEST(ReportBoundsTest, CommittedExamplesRoundTheSafeWay) {
  const std::string ex = kSource + "/examples/";
  Reports r;
  r.certificate = nlohmann::json::parse(Slurp(ex + "corridor.certificate.json"));
  std::vector<std::string> ignored;
  r.texts["html"] = MarkupToText(Slurp(ex + "corridor.report.html"), &r.titles);
  r.texts["markdown"] = MarkdownToText(Slurp(ex + "corridor.summary.md"));
  r.texts["junit"] = JunitToText(Slurp(ex + "corridor.junit.xml"), &ignored);
  for (const char* f : {"figure-world.svg", "figure-zspace.svg", "figure-clearance.svg", "figure-sigma-min.svg"})
    r.texts[std::string("figure ") + f] = MarkupToText(Slurp(ex + "figures/" + f), &ignored);
  const Walk w = WalkAll(r);
  EXPECT_TRUE(w.wrong.empty()) << "examples/ (bash scripts/regenerate-examples.sh):" << Lines(w.wrong);
  EXPECT_TRUE(w.unknown.empty()) << Lines(w.unknown);
  EXPECT_GT(w.checked, 80);
}

// The walk catches a bound rounded the wrong way (as the old banner's "kappa <= 1059" for
// 1059.45 was): "kappa <= 565.1" and "sigma_min >= 0.3257", planted into the real reports.
TEST(ReportBoundsTest, APlantedWrongWayRoundingIsCaught) {
  Reports r = Certify(kShipped, 0);
  std::string& md = r.texts.at("markdown");
  md = Collapse(md);
  const std::size_t kappa = md.find("overshoot constant kappa <= 565.2 ");
  ASSERT_NE(kappa, std::string::npos) << md;
  md.replace(md.find("565.2", kappa), 5, "565.1");
  std::string& html = r.texts.at("html");
  const std::size_t sigma = html.find("sigma_min(G) on X'");
  ASSERT_NE(sigma, std::string::npos);
  const std::size_t value = html.find(">= 0.3256", sigma);
  ASSERT_NE(value, std::string::npos);
  html.replace(value, 9, ">= 0.3257");
  r.titles.push_back("stability.kappa.upper_bound = 565.11313981121");  // digits cut: below the bound
  const Walk w = WalkAll(r);
  ASSERT_EQ(w.wrong.size(), 3u) << Lines(w.wrong);
  EXPECT_NE(w.wrong[0].find(
                "html (sigma_min fact): 0.3257 is above the lower bound /properties/lipschitz/sigma_min/lower_bound"),
            std::string::npos)
      << Lines(w.wrong);
  EXPECT_NE(
      w.wrong[1].find("markdown (kappa fact): 565.1 is below the upper bound /properties/stability/kappa/upper_bound"),
      std::string::npos)
      << Lines(w.wrong);
  EXPECT_NE(w.wrong[2].find("html (title): 565.11313981121 is below the upper bound"), std::string::npos)
      << Lines(w.wrong);
  // And a displayed bound no rule knows is reported, not skipped.
  r = Certify(kShipped, 0);
  r.texts.at("html") += " new bound <= 3.5 ";
  EXPECT_EQ(WalkAll(r).unknown.size(), 1u);
}

}  // namespace
}  // namespace diffeocert
