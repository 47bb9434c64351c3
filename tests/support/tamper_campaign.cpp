#include "tests/support/tamper_campaign.h"

#include <sys/wait.h>

#include <Eigen/SVD>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "tests/support/soundness_campaign.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/load_map.h>

namespace diffeocert::campaign {

namespace {

using nlohmann::json;

struct Run {
  int code = 0;
  std::string err;
};

Run RunTool(const std::string& binary, const std::string& args, const std::string& dir) {
  const std::string err = dir + "/stderr.txt";
  const std::string cmd = binary + " " + args + " > /dev/null 2> " + err;
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  std::ifstream in(err);
  std::getline(in, r.err, '\0');
  return r;
}

json ReadJson(const std::string& path) { return json::parse(ReadFileToString(path)); }

void Scale(json* j, double factor) {
  if (j->is_number_float())
    *j = j->get<double>() * factor;
  else if (j->is_array() || j->is_object())
    for (auto& v : *j) Scale(&v, factor);
}

std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

// The certified local constants of `cert` against the Jacobian at a 60 x 60
// grid of the safe set's box, at the points inside it whose image lies in
// the ball (X'); "" or what contradicts them.
std::string CheckConstants(const json& cert, const DiffeoMap& map, const geometry::SafeSet& set, const SavedCase& c,
                           int* checked) {
  const json& lip = cert["properties"]["lipschitz"];
  if (!lip.is_object() || lip.value("status", "") != "certified") return "";
  ++*checked;
  const Eigen::Vector2d center(cert["center"][0].get<double>(), cert["center"][1].get<double>());
  const double r = cert["radius"].get<double>();
  const double m = lip["sigma_min"]["lower_bound"].get<double>(), M = lip["sigma_max"]["upper_bound"].get<double>(),
               M_hull = lip["sigma_max_hull"]["upper_bound"].get<double>();
  const geometry::Box box = set.BoundingBox();
  const int n = 60;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d w(box.lo.x() + (i + 0.5) / n * (box.hi.x() - box.lo.x()),
                              box.lo.y() + (k + 0.5) / n * (box.hi.y() - box.lo.y()));
      if (set.Locate(w) != geometry::Location::kInside) continue;
      const Eigen::VectorXd x = c.normalization.ToModel(Eigen::VectorXd(w));
      const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(Eigen::Matrix2d(map.Jacobian(x))).singularValues();
      if (s(0) > M_hull * (1 + 1e-9)) return "sigma_max_hull <= " + Num(M_hull) + " but " + Num(s(0)) + " sampled";
      if (!((Eigen::Vector2d(map.Evaluate(x)) - center).norm() < r)) continue;
      if (s(1) < m * (1 - 1e-9)) return "sigma_min >= " + Num(m) + " but " + Num(s(1)) + " sampled";
      if (s(0) > M * (1 + 1e-9)) return "sigma_max <= " + Num(M) + " but " + Num(s(0)) + " sampled";
    }
  return "";
}

struct Tamper {
  std::string label;
  std::vector<int> shards;  // 0: the stale case's shard 3
  std::function<void(int, json*)> edit;
};

// The tile holding the largest sigma_max upper bound over the parts: (part, index), or (0, 0).
std::pair<int, size_t> RecordTile(const std::vector<std::string>& parts) {
  std::pair<int, size_t> best{0, 0};
  double value = -1;
  for (size_t k = 0; k < parts.size(); ++k) {
    const json j = ReadJson(parts[k]);
    if (!j.contains("local_constants")) continue;
    const auto& tiles = j["local_constants"]["tiles"];
    for (size_t i = 0; i < tiles.size(); ++i)
      if (tiles[i]["bounds"][1].is_number() && tiles[i]["bounds"][1].get<double>() > value) {
        value = tiles[i]["bounds"][1].get<double>();
        best = {static_cast<int>(k) + 1, i};
      }
  }
  return best;
}

}  // namespace

TamperCampaignSummary RunTamperCampaign(const TamperCampaignOptions& o, std::ostream* log) {
  const auto start = std::chrono::steady_clock::now();
  TamperCampaignSummary s;
  std::filesystem::create_directories(o.dir);
  const auto fail = [&](int* counter, const std::string& line) {
    ++*counter;
    s.failures.push_back(line);
    if (log) *log << "FAILURE: " << line << "\n";
  };
  const int kShards = 3;
  const SavedCase stale = SaveCase(o.seed + 1000003, o.dir, "stale");
  const std::string stale_part = o.dir + "/stale-part-3.json";
  if (RunTool(o.diffeocert,
              "certify " + stale.CertifyArgs() + " --no-coverage --no-figures --reproducible --shard 3/3 --json " +
                  stale_part,
              o.dir)
          .code != 0)
    fail(&s.bad_exits, "the stale case's shard 3/3 did not run");
  for (int i = 0; i < o.cases; ++i) {
    const std::string name = "case" + std::to_string(i);
    const bool long_boundary = o.long_boundary_every > 0 && i % o.long_boundary_every == 0;
    const SavedCase c = SaveCase(o.seed + static_cast<uint64_t>(i), o.dir, name, 2, 12, long_boundary ? 24 : 1);
    ++s.cases;
    s.long_boundaries += long_boundary;
    const std::string args = "certify " + c.CertifyArgs() + " --no-coverage --no-figures --reproducible";
    const std::string base = o.dir + "/" + name;
    std::vector<std::string> parts;
    bool made = true;
    for (int k = 1; k <= kShards && made; ++k) {
      parts.push_back(base + "-part-" + std::to_string(k) + ".json");
      const Run r = RunTool(
          o.diffeocert,
          args + " --shard " + std::to_string(k) + "/" + std::to_string(kShards) + " --json " + parts.back(), o.dir);
      if (r.code != 0) {
        fail(&s.bad_exits, name + " shard " + std::to_string(k) + ": exit " + std::to_string(r.code) + ": " + r.err);
        made = false;
      }
    }
    if (!made) continue;
    const LoadedMap loaded = LoadMapWithProvenance(c.model);
    const geometry::SafeSet set = geometry::SafeSet::ReadFile(c.safe_set);
    const auto [record_part, record_tile] = RecordTile(parts);
    const std::vector<Tamper> tampers = {
        {"honest", {1, 2, 3}, [](int, json*) {}},
        {"moved-center", {1, 2, 3}, [](int, json* j) { (*j)["center"][0] = (*j)["center"][0].get<double>() + 0.05; }},
        {"scaled-bounds",
         {1, 2, 3},
         [](int, json* j) {
           for (const char* k : {"pass1", "unrefined_lower", "others_lower", "refined", "edge_lower"})
             Scale(&(*j)["clearance"]["sweep"][k], 1.05);
           for (const char* k : {"pass1_witness", "final_witness"}) Scale(&(*j)["clearance"][k]["value"], 1.05);
         }},
        {"relabelled",
         {3},
         [](int, json* j) {
           (*j)["shard"] = {{"index", 1}, {"count", 1}};
         }},
        {"relabelled-padded",
         {3},
         [&](int, json* j) {
           (*j)["shard"] = {{"index", 1}, {"count", 1}};
           json& lower = (*j)["clearance"]["sweep"]["edge_lower"];
           const json own = lower;
           const size_t edges = (*j)["clearance"]["edges"].get<size_t>();
           while (!own.empty() && lower.size() < edges) lower.push_back(own[lower.size() % own.size()]);
         }},
        {"dropped", {1, 2}, [](int, json* j) { (*j)["shard"]["count"] = 2; }},
        {"tiles-raised",
         {1, 2, 3},
         [](int, json* j) {
           if (!j->contains("local_constants")) return;
           for (auto& t : (*j)["local_constants"]["tiles"]) {
             Scale(&t["bounds"][0], 2.0);
             for (auto& rec : t["min_sigma_min"]) Scale(&rec["sigma"][2], 2.0);
           }
         }},
        {"tile-away-from-records",
         {1, 2, 3},
         [&, rp = record_part, rt = record_tile](int k, json* j) {
           if (k != rp || !j->contains("local_constants")) return;
           json& t = (*j)["local_constants"]["tiles"][rt];
           for (const char* l : {"min_sigma_min", "max_sigma_max", "max_sigma_max_hull", "max_velocity"})
             t[l] = json::array();
           for (int b : {1, 2, 3}) Scale(&t["bounds"][b], 0.5);
         }},
        {"stale", {1, 2, 0}, [](int, json*) {}},
    };
    const bool tiles = ReadJson(parts[0]).contains("local_constants");
    for (const Tamper& t : tampers) {
      // (A long boundary's parts bring no tiles: the merge enumerates them.)
      if (t.label.rfind("tile", 0) == 0 && !tiles) continue;
      std::string files;
      for (int k : t.shards) {
        if (k == 0) {
          files += " " + stale_part;
          continue;
        }
        json j = ReadJson(parts[static_cast<size_t>(k - 1)]);
        t.edit(k, &j);
        const std::string path = base + "-" + t.label + "-" + std::to_string(k) + ".json";
        WriteFileAtomically(path, j.dump());
        files += " " + path;
      }
      const std::string out = base + "-" + t.label + "-merged.json";
      std::filesystem::remove(out);
      const Run m = RunTool(o.diffeocert, "merge" + files + " --json " + out, o.dir);
      ++s.merges;
      const bool honest = t.label == "honest";
      s.tampered_merges += !honest;
      const std::string what = name + " " + t.label + ": ";
      if (log)
        *log << what << "exit " << m.code << (m.code == 65 ? ": " + m.err.substr(0, m.err.find('\n')) : "") << "\n";
      if (!(m.code == 0 || m.code == 1 || m.code == 2 || m.code == 65)) {
        fail(&s.bad_exits, what + "exit " + std::to_string(m.code) + ": " + m.err);
        continue;
      }
      if (m.code == 65) {
        ++s.merges_refused;
        s.tampered_refused += !honest;
        if (honest) fail(&s.honest_refused, what + "refused: " + m.err);
        if (std::filesystem::exists(out)) fail(&s.bad_exits, what + "refused, yet wrote " + out);
        continue;
      }
      const json cert = ReadJson(out);
      if (cert["verdict"] != "certified") continue;
      ++s.merges_certified;
      if (static_cast<long double>(cert["radius"].get<double>()) > c.r_star * (1 + 1e-12L))
        fail(&s.false_claims, what + "certified r = " + Num(cert["radius"].get<double>()) +
                                  " above r* = " + Num(static_cast<double>(c.r_star)));
      const std::string wrong = CheckConstants(cert, *loaded.map, set, c, &s.constants_checked);
      if (!wrong.empty()) fail(&s.false_claims, what + wrong);
    }
    // Plans from tampered certificates of the whole run.
    const std::string whole = base + "-whole.json";
    const Run w = RunTool(o.diffeocert, args + " --json " + whole, o.dir);
    if (w.code > 2) {
      fail(&s.bad_exits, name + " whole run: exit " + std::to_string(w.code) + ": " + w.err);
      continue;
    }
    const json cert = ReadJson(whole);
    if (cert["verdict"] != "certified") continue;
    Rng rng(o.seed + static_cast<uint64_t>(i));
    for (int attempt = 0; attempt < 2; ++attempt) {
      const Eigen::Vector2d start_point = RandomInteriorPoint(set, rng);
      for (const auto& [label, edit] : std::vector<std::pair<std::string, std::function<void(json&)>>>{
               {"radius", [](json& j) { j["radius"] = j["radius"].get<double>() * 3; }},
               {"center",
                [](json& j) {
                  j["center"][0] = j["center"][0].get<double>() + 0.5 * j["radius"].get<double>();
                  j["center_point"] = nullptr;
                }},
               {"safe-set", [](json& j) { j["safe_set"]["wkt"] = "POLYGON((-8 -8, 8 -8, 8 8, -8 8, -8 -8))"; }}}) {
        json j = cert;
        edit(j);
        const std::string path = base + "-plan-" + label + ".json", out = base + "-plan-" + label + "-out.json";
        WriteFileAtomically(path, j.dump());
        std::filesystem::remove(out);
        std::ostringstream points;
        points << std::setprecision(17) << " --start=" << start_point.x() << "," << start_point.y()
               << " --goal=" << c.center_point.x() << "," << c.center_point.y();
        const Run p = RunTool(o.diffeocert, "plan --certificate " + path + points.str() + " --json " + out, o.dir);
        ++s.plans;
        const std::string what = name + " plan " + label + ": ";
        if (log) *log << what << "exit " << p.code << "\n";
        if (!(p.code == 0 || p.code == 1 || p.code == 2 || p.code == 65)) {
          fail(&s.bad_exits, what + "exit " + std::to_string(p.code) + ": " + p.err);
          continue;
        }
        if (p.code == 65) {
          ++s.plans_refused;
          continue;
        }
        if (p.code != 0) continue;
        const json plan = ReadJson(out);
        for (const auto& x : plan.at("x_world")) {
          ++s.plan_samples_checked;
          if (set.Locate(Eigen::Vector2d(x[0].get<double>(), x[1].get<double>())) != geometry::Location::kInside) {
            fail(&s.false_claims, what + "planned sample " + x.dump() + " outside the safe set");
            break;
          }
        }
      }
    }
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

std::string TamperSummaryText(const TamperCampaignSummary& s, const TamperCampaignOptions& o) {
  std::ostringstream t;
  t << "tamper campaign (seed " << o.seed << "): " << s.cases << " cases (" << s.long_boundaries
    << " with boundaries of more than 256 edges), " << s.merges << " merges (" << s.tampered_merges << " tampered, "
    << s.tampered_refused << " of them refused with 65; " << s.merges_certified << " certified, " << s.constants_checked
    << " with local constants checked against dense samples), " << s.plans << " plans from tampered certificates ("
    << s.plans_refused << " refused, " << s.plan_samples_checked << " samples checked); false claims " << s.false_claims
    << ", honest merges refused " << s.honest_refused << ", bad exits " << s.bad_exits << "; " << std::fixed
    << std::setprecision(1) << s.seconds << " s\n";
  return t.str();
}

}  // namespace diffeocert::campaign
