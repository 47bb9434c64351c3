#include <diffeocert/train/sweep.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/directed_decimal.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/own_map.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::train {

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

bool ValidName(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return s != "." && s != "..";
}

std::string Fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

}  // namespace

Sweep ReadSweep(const std::string& path) {
  const std::string text = ReadFileToString(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    ThrowDataError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) ThrowDataError(path + ": expected a JSON object");
  for (const auto& [k, v] : j.items())
    if (k != "base" && k != "overrides" && k != "settings") ThrowDataError(path + ": " + k + ": unknown key");
  TrainConfig base;
  if (j.contains("base")) {
    if (!j["base"].is_string()) ThrowDataError(path + ": base: expected a file name");
    const fs::path b = fs::path(path).parent_path() / j["base"].get<std::string>();
    base = ReadTrainConfig(b.string());
  }
  if (j.contains("overrides")) {
    if (!j["overrides"].is_object()) ThrowDataError(path + ": overrides: expected an object");
    base = MergeTrainConfig(base, j["overrides"].dump(), path + ": overrides");
  }
  if (!j.contains("settings") || !j["settings"].is_array() || j["settings"].empty())
    ThrowDataError(path + ": settings: expected a non-empty array");
  Sweep s;
  for (size_t i = 0; i < j["settings"].size(); ++i) {
    const json& e = j["settings"][i];
    const std::string where = path + ": settings[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string())
      ThrowDataError(where + ": expected {\"name\": ..., \"overrides\": {...}}");
    for (const auto& [k, v] : e.items())
      if (k != "name" && k != "overrides") ThrowDataError(where + ": " + k + ": unknown key");
    SweepSetting st;
    st.name = e["name"].get<std::string>();
    if (!ValidName(st.name)) ThrowDataError(where + ": name: use letters, digits, '_', '-', '.'");
    for (const auto& other : s.settings)
      if (other.name == st.name) ThrowDataError(where + ": name: \"" + st.name + "\" appears twice");
    const json o = e.contains("overrides") ? e["overrides"] : json::object();
    if (!o.is_object()) ThrowDataError(where + ": overrides: expected an object");
    st.overrides = o.dump();
    st.config = MergeTrainConfig(base, st.overrides, where + ": overrides");
    s.settings.push_back(std::move(st));
  }
  return s;
}

std::vector<SweepRow> RunSweep(const Sweep& sweep, const geometry::SafeSet& map, const std::string& out_dir,
                               const std::function<void(const std::string&)>& status) {
  fs::create_directories(out_dir);
  auto say = [&](const std::string& s) {
    if (status) status(s);
  };
  std::vector<SweepRow> rows;
  for (const SweepSetting& st : sweep.settings) {
    // A setting's robot_radius erodes the map for that setting (train/own_map.h).
    const std::optional<geometry::SafeSet> eroded =
        st.config.robot_radius > 0 ? std::optional(SafeSetForRobot(map, st.config.robot_radius)) : std::nullopt;
    const geometry::SafeSet& set = eroded ? *eroded : map;
    SweepRow row;
    row.name = st.name;
    row.overrides = st.overrides;
    const std::string model = (fs::path(out_dir) / (st.name + ".safetensors")).string();
    const std::string report = (fs::path(out_dir) / (st.name + ".report.json")).string();
    const std::string config_json = RecordedTrainConfigJson(st.config);
    bool reuse = false;
    if (fs::exists(model) && fs::exists(report)) {
      const TensorFile f = ReadSafetensors(model);
      const auto it = f.metadata.find("diffeocert_train_config");
      // The same configuration, also when the model was written before a field that
      // now has its default value existed (the stored text is read as a config file).
      if (it != f.metadata.end()) {
        try {
          reuse = RecordedTrainConfigJson(TrainConfigFromJson(it->second, model)) == config_json;
        } catch (const Error&) {
          reuse = false;
        }
      }
    }
    if (reuse) {
      json j;
      try {
        j = json::parse(ReadFileToString(report));
        row.train_seconds = j.at("train_seconds").get<double>();
        row.train_cpu_seconds = j.value("train_cpu_seconds", 0.0);
      } catch (const json::exception&) {
        reuse = false;  // not a report of ours: train again
      }
    }
    if (reuse) {
      row.reused = true;
      const json j = json::parse(ReadFileToString(report));
      try {
        row.report = PlannerReportFromJson(j.at("report").dump(), report);
        say(st.name + ": reused " + model);
      } catch (const Error&) {
        // An older report format: evaluate the model again, keep its training time.
        row.report = EvaluatePlanner(*BiLipNet::Load(model), set, st.config.normalization, st.config.goal_world);
        json k = j;
        k["report"] = json::parse(PlannerReportJson(row.report));
        WriteFileAtomically(report, k.dump(2) + "\n");
        say(st.name + ": reused " + model + " (evaluated again)");
      }
    } else {
      say(st.name + ": training (" + std::to_string(st.config.epochs) + " epochs) " + st.overrides);
      const LabelledData data = MakeTrainingData(st.config, set);
      TrainOptions o;
      o.set = &set;
      const TrainResult r = Train(st.config, data, o);
      WriteModel(model, r);
      WriteTrainingLog((fs::path(out_dir) / (st.name + ".log.jsonl")).string(), r.log);
      row.train_seconds = r.seconds;
      row.train_cpu_seconds = r.cpu_seconds;
      // Evaluate what ships: the float32 file read back.
      const auto net = BiLipNet::Load(model);
      row.report = EvaluatePlanner(*net, set, st.config.normalization, st.config.goal_world);
      json j;
      j["name"] = st.name;
      j["overrides"] = json::parse(st.overrides);
      j["train_seconds"] = row.train_seconds;
      j["train_cpu_seconds"] = row.train_cpu_seconds;
      j["config"] = json::parse(config_json);
      j["report"] = json::parse(PlannerReportJson(row.report));
      WriteFileAtomically(report, j.dump(2) + "\n");
    }
    const PlannerReport& p = row.report;
    say(st.name + ": " + p.verdict + ", coverage " + Fmt("%.3f", p.coverage) + ", kappa " + Fmt("%.3g", p.kappa_local) +
        " (" + p.constants_method + "), length ratio " + Fmt("%.3f", p.paths.length_ratio_median) + ", train " +
        Fmt("%.0f", row.train_seconds) + " s");
    rows.push_back(std::move(row));
  }
  MarkPareto(&rows);
  WriteFileAtomically((fs::path(out_dir) / "sweep.md").string(), SweepMarkdown(rows));
  WriteFileAtomically((fs::path(out_dir) / "sweep.csv").string(), SweepCsv(rows));
  WriteFileAtomically((fs::path(out_dir) / "pareto.svg").string(), ParetoSvg(rows));
  return rows;
}

void MarkPareto(std::vector<SweepRow>* rows) {
  for (SweepRow& a : *rows) {
    a.pareto = a.report.coverage > 0;
    for (const SweepRow& b : *rows) {
      if (&a == &b || b.report.coverage <= 0) continue;
      const bool no_worse = b.report.coverage >= a.report.coverage && b.report.kappa_local <= a.report.kappa_local;
      const bool better = b.report.coverage > a.report.coverage || b.report.kappa_local < a.report.kappa_local;
      if (no_worse && better) a.pareto = false;
    }
  }
}

std::string SweepMarkdown(const std::vector<SweepRow>& rows) {
  std::ostringstream s;
  s << "| setting | overrides | coverage (proved, at least) | kappa = M_hull / m | M / m over X' | velocity bound "
       "(m/s, lambda 1) "
    << "| structural kappa | path length / geodesic (median, p95) | max / median speed (median, p95) "
    << "| training: wall s (CPU s) | Pareto |\n";
  s << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SweepRow& r : rows) {
    const PlannerReport& p = r.report;
    const std::string mark = p.constants_method == "certified" ? "" : " (" + p.constants_method + ")";
    // Bounds on their safe sides (src/directed_decimal.h): the proved coverage's lower end rounded
    // down, the kappas and the speed (upper bounds) rounded up; the path measures are samples.
    const double coverage = p.coverage_upper > 0 ? p.coverage_lower : p.coverage;
    const auto up = [](double x) { return FormatRounded(x, Rounding::kUp, 3); };
    s << "| " << r.name << " | `" << r.overrides << "` | " << FormatRoundedFixed(coverage, Rounding::kDown, 3) << " | "
      << up(p.kappa_local) << mark << " | " << up(p.kappa_x_prime) << mark << " | " << up(p.velocity_bound_world)
      << mark << " | " << up(p.kappa_structural) << " | " << Fmt("%.3f", p.paths.length_ratio_median) << ", "
      << Fmt("%.3f", p.paths.length_ratio_p95) << " | " << Fmt("%.2f", p.paths.speed_ratio_median) << ", "
      << Fmt("%.2f", p.paths.speed_ratio_p95) << " | " << Fmt("%.0f", r.train_seconds)
      << (r.train_cpu_seconds > 0 ? " (" + Fmt("%.0f", r.train_cpu_seconds) + ")" : "") << " | "
      << (r.pareto ? "yes" : "") << " |\n";
  }
  return s.str();
}

std::string SweepCsv(const std::vector<SweepRow>& rows) {
  std::ostringstream s;
  s << "name,verdict,coverage,constants_method,sigma_min,sigma_max,sigma_max_hull,kappa,kappa_x_prime,"
       "velocity_bound_world,kappa_structural,"
       "pairs,length_ratio_median,length_ratio_p95,speed_ratio_median,speed_ratio_p95,train_seconds,train_cpu_seconds,"
       "pareto\n";
  s.precision(10);
  for (const SweepRow& r : rows) {
    const PlannerReport& p = r.report;
    s << r.name << "," << p.verdict << "," << p.coverage << "," << p.constants_method << "," << p.sigma_min << ","
      << p.sigma_max << "," << p.sigma_max_hull << "," << p.kappa_local << "," << p.kappa_x_prime << ","
      << p.velocity_bound_world << "," << p.kappa_structural << "," << p.paths.pairs << ","
      << p.paths.length_ratio_median << "," << p.paths.length_ratio_p95 << "," << p.paths.speed_ratio_median << ","
      << p.paths.speed_ratio_p95 << "," << r.train_seconds << "," << r.train_cpu_seconds << "," << (r.pareto ? 1 : 0)
      << "\n";
  }
  return s.str();
}

std::string ParetoSvg(const std::vector<SweepRow>& rows) {
  // Two panels, x = coverage (linear), y = log10 of the constant.
  const double W = 420, H = 340, ml = 64, mr = 16, mt = 36, mb = 48;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << 2 * W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  double xmin = 1, xmax = 0;
  for (const SweepRow& r : rows)
    if (r.report.coverage > 0) {
      xmin = std::min(xmin, r.report.coverage);
      xmax = std::max(xmax, r.report.coverage);
    }
  if (xmin > xmax) xmin = 0, xmax = 1;
  xmin = std::floor(xmin * 20 - 1) / 20;
  xmax = std::min(1.0, std::ceil(xmax * 20 + 0.5) / 20);
  const std::string method = rows.empty() ? "sampled" : rows.front().report.constants_method;
  for (int panel = 0; panel < 2; ++panel) {
    auto value = [&](const SweepRow& r) { return panel == 0 ? r.report.kappa_local : r.report.velocity_bound_world; };
    double ymin = 1e300, ymax = -1e300;
    for (const SweepRow& r : rows)
      if (r.report.coverage > 0 && value(r) > 0) {
        ymin = std::min(ymin, std::log10(value(r)));
        ymax = std::max(ymax, std::log10(value(r)));
      }
    if (ymin > ymax) ymin = 0, ymax = 1;
    ymin = std::floor(ymin);
    ymax = std::max(ymin + 1, std::ceil(ymax));
    const double ox = panel * W;
    auto X = [&](double c) { return ox + ml + (c - xmin) / (xmax - xmin) * (W - ml - mr); };
    auto Y = [&](double l) { return mt + (ymax - l) / (ymax - ymin) * (H - mt - mb); };
    s << "<g>\n<text x=\"" << ox + W / 2 << "\" y=\"20\" text-anchor=\"middle\" font-weight=\"bold\">"
      << (panel == 0 ? "kappa = M_hull / m" : "velocity bound over X' (m/s, lambda = 1)") << " (" << method
      << ")</text>\n";
    s << "<rect x=\"" << ox + ml << "\" y=\"" << mt << "\" width=\"" << W - ml - mr << "\" height=\"" << H - mt - mb
      << "\" fill=\"none\" stroke=\"black\"/>\n";
    for (double c = xmin; c <= xmax + 1e-9; c += 0.05) {
      s << "<line x1=\"" << X(c) << "\" y1=\"" << H - mb << "\" x2=\"" << X(c) << "\" y2=\"" << H - mb + 5
        << "\" stroke=\"black\"/><text x=\"" << X(c) << "\" y=\"" << H - mb + 18 << "\" text-anchor=\"middle\">"
        << Fmt("%.2f", c) << "</text>\n";
    }
    for (double l = ymin; l <= ymax + 1e-9; l += 1) {
      s << "<line x1=\"" << ox + ml - 5 << "\" y1=\"" << Y(l) << "\" x2=\"" << ox + ml << "\" y2=\"" << Y(l)
        << "\" stroke=\"black\"/><text x=\"" << ox + ml - 8 << "\" y=\"" << Y(l) + 4 << "\" text-anchor=\"end\">1e"
        << static_cast<int>(l) << "</text>\n";
    }
    s << "<text x=\"" << ox + ml + (W - ml - mr) / 2 << "\" y=\"" << H - 10
      << "\" text-anchor=\"middle\">coverage area(X') / area(X_safe)</text>\n";
    // The front, then the points.
    std::vector<const SweepRow*> front;
    for (const SweepRow& r : rows)
      if (r.pareto && value(r) > 0) front.push_back(&r);
    std::sort(front.begin(), front.end(),
              [](const SweepRow* a, const SweepRow* b) { return a->report.coverage < b->report.coverage; });
    if (panel == 0 && front.size() > 1) {
      s << "<polyline fill=\"none\" stroke=\"#c33\" stroke-dasharray=\"4 3\" points=\"";
      for (const SweepRow* r : front) s << X(r->report.coverage) << "," << Y(std::log10(value(*r))) << " ";
      s << "\"/>\n";
    }
    for (const SweepRow& r : rows) {
      if (r.report.coverage <= 0 || value(r) <= 0) continue;
      const double x = X(r.report.coverage), y = Y(std::log10(value(r)));
      s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"4\" fill=\"" << (r.pareto ? "#c33" : "#36c")
        << "\"/><text x=\"" << x + 6 << "\" y=\"" << y - 6 << "\" font-size=\"10\">" << r.name << "</text>\n";
    }
    s << "</g>\n";
  }
  s << "<text x=\"" << 2 * W - 10 << "\" y=\"" << mt + 14 << "\" font-size=\"10\" text-anchor=\"end\" fill=\"#c33\">"
    << "red: Pareto front (coverage up, kappa down)</text>\n</svg>\n";
  return s.str();
}

}  // namespace diffeocert::train
