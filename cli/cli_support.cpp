#include "cli/cli_support.h"

#include <algorithm>
#include <iostream>

#include <diffeocert/api/model_normalization.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::cli {

void WriteJson(const nlohmann::json& j, const std::string& path) {
  const std::string text = j.dump(1) + "\n";
  if (path.empty() || path == "-") {
    WriteStdout(text);
  } else {
    WriteFileAtomically(path, text);
  }
}

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

namespace {

// The closest of `names` to `word`, if it is close enough to be a typo.
std::string Closest(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  int best_distance = std::max(2, static_cast<int>(word.size()) / 3) + 1;
  for (const std::string& n : names) {
    const int d = EditDistance(word, n);
    if (d < best_distance) {
      best_distance = d;
      best = n;
    }
  }
  return best;
}

std::vector<std::string> FlagNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options())
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
  return names;
}

std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

std::string DescribeParseError(CLI::App& root, const CLI::ParseError& error) {
  CLI::App* app = &root;
  for (CLI::App* sub : root.get_subcommands()) app = sub;  // the parsed subcommand, if any
  const std::string where = app == &root ? std::string() : app->get_name() + ": ";
  const std::string help = app == &root ? "diffeocert --help" : "diffeocert " + app->get_name() + " --help";
  if (app == &root && !root.remaining().empty() && root.remaining().front().rfind("-", 0) != 0) {
    const std::string arg = root.remaining().front();
    std::vector<std::string> commands;
    for (const CLI::App* sub : root.get_subcommands([](CLI::App*) { return true; }))
      commands.push_back(sub->get_name());
    const std::string near = Closest(arg, commands);
    return "unknown command " + arg + (near.empty() ? "" : " (did you mean " + near + "?)") + "; see " + help;
  }
  if (dynamic_cast<const CLI::ExtrasError*>(&error)) {
    std::vector<std::string> extras = app->remaining();
    if (extras.empty()) extras = root.remaining();
    const std::string arg = extras.empty() ? std::string("?") : extras.front();
    if (arg.rfind("-", 0) == 0 && arg.size() > 1) {
      const std::string flag = arg.substr(0, arg.find('='));
      const std::string near = Closest(flag, FlagNames(*app));
      return where + "unknown flag " + flag + (near.empty() ? "" : " (did you mean " + near + "?)") + "; see " + help;
    }
    return where + "unexpected argument \"" + arg + "\"; see " + help;
  }
  return where + FirstLine(error.what()) + "; see " + help;
}

void ReportFlags::Add(CLI::App* app) {
  app->add_option("--html", html, "Write an HTML report with figures");
  app->add_option("--junit", junit, "Write a JUnit XML report (one test case per property)");
  app->add_option("--markdown", markdown,
                  "Write a Markdown summary; appends when it is $GITHUB_STEP_SUMMARY, else replaces the file");
  app->add_flag("--markdown-append", markdown_append,
                "Append the Markdown summary to the file instead of replacing it");
  app->add_option("--figures", figures, "Write each figure as a standalone SVG into this folder");
}

reports::ReportPaths ReportFlags::Paths(const std::string& json) const {
  reports::ReportPaths paths{json, html, junit, markdown, figures};
  paths.markdown_append = markdown_append;
  return paths;
}

std::vector<NamedPath> ReportFlags::Files(const std::string& json) const {
  return {{"--json", json}, {"--html", html}, {"--junit", junit}, {"--markdown", markdown}};
}

CLI::Option* AddThreadsOption(CLI::App* app, int* threads, const std::string& help) {
  return app->add_option("--threads", *threads, help)->check(CLI::Range(1, kMaxThreads));
}

nlohmann::json ToJson(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

nlohmann::json PointsToJson(const Eigen::MatrixXd& columns) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < columns.cols(); ++i) out.push_back(ToJson(columns.col(i)));
  return out;
}

Eigen::Vector2d ParsePoint2(const std::string& text, const std::string& flag) {
  const std::vector<double> v = ParseNumberList(text, flag);
  if (v.size() != 2) ThrowUsageError(flag + ": expected two numbers X,Y");
  return Eigen::Vector2d(v[0], v[1]);
}

void NormalizationFlags::Add(CLI::App* app) {
  app->add_option("--input-scale", scale,
                  "x_model = scale * x_world + offset; one number or one per axis (comma-separated)");
  app->add_option("--input-offset", offset, "see --input-scale");
}

Normalization NormalizationFlags::Resolve(int dim, const Normalization& fallback) const {
  return api::OverrideNormalization(scale, offset, dim, fallback);
}

ResolvedNormalization ResolveModelNormalization(const NormalizationFlags& flags, const DiffeoMap& map,
                                                const std::string& model_path,
                                                const std::optional<Normalization>& fallback,
                                                const std::string& fallback_source) {
  return api::ResolveModelNormalization(flags.scale, flags.offset, map, model_path, fallback, fallback_source);
}

nlohmann::json NormalizationJson(const ResolvedNormalization& n) {
  return {{"scale", ToJson(n.normalization.scale)}, {"offset", ToJson(n.normalization.offset)}, {"source", n.source}};
}

}  // namespace diffeocert::cli
