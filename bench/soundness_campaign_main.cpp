// diffeocert_campaign: the soundness campaign at a size of your choosing
// (tests/support/soundness_campaign.h; CTest runs a small one).
//   build/bench/diffeocert_campaign --cases 400 --seed 1 [--max-depth 8] [--max-width 64] [--quiet]
//                                   [--save-cases DIR]  (each case as files, to re-run with the CLI)
//   build/bench/diffeocert_campaign --sphere-world --cases 200  (hole rings assigned to disks)
//   build/bench/diffeocert_campaign --tamper --cases 12 [--seed S] [--dir DIR] [--diffeocert BINARY]
//     (merges of tampered and stale parts, plans from tampered certificates: tests/support/tamper_campaign.h)
// Prints one line per case and a Markdown summary; exits 1 on any false
// certificate, bracket failure or witness that does not re-evaluate.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "tests/support/soundness_campaign.h"
#include "tests/support/tamper_campaign.h"

int main(int argc, char** argv) {
  diffeocert::campaign::CampaignOptions o;
  o.cases = 200;
  bool quiet = false;
  bool sphere_world = false;  // the sphere-world campaign (hole rings assigned to disks) instead
  bool tamper = false;        // the tampering campaign (the CLI's merge and plan) instead
  std::string tamper_dir, binary = DIFFEOCERT_BINARY;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> long long {
      if (i + 1 >= argc) {
        std::cerr << "diffeocert_campaign: " << a << " needs a value\n";
        std::exit(64);
      }
      return std::atoll(argv[++i]);
    };
    if (a == "--cases")
      o.cases = static_cast<int>(value());
    else if (a == "--seed")
      o.seed = static_cast<uint64_t>(value());
    else if (a == "--max-depth")
      o.max_depth = static_cast<int>(value());
    else if (a == "--max-width")
      o.max_width = static_cast<int>(value());
    else if (a == "--search-every")
      o.search_every = static_cast<int>(value());
    else if (a == "--coverage-every")
      o.coverage_every = static_cast<int>(value());
    else if (a == "--quiet")
      quiet = true;
    else if (a == "--sphere-world")
      sphere_world = true;
    else if (a == "--tamper")
      tamper = true;
    else if (a == "--dir" || a == "--diffeocert") {
      if (i + 1 >= argc) return 64;
      (a == "--dir" ? tamper_dir : binary) = argv[++i];
    } else if (a == "--save-cases") {
      if (i + 1 >= argc) return 64;
      o.save_cases_to = argv[++i];
    } else {
      std::cerr << "diffeocert_campaign: unknown flag " << a
                << " (--cases N --seed S --max-depth D --max-width W --search-every K --coverage-every K --save-cases "
                   "DIR --quiet --sphere-world --tamper --dir DIR --diffeocert BINARY)\n";
      return 64;
    }
  }
  if (o.cases < 1 || o.max_depth < 1 || o.max_width < 1) {
    std::cerr << "diffeocert_campaign: --cases, --max-depth and --max-width must be >= 1\n";
    return 64;
  }
  // --save-cases DIR: made if missing; anything that stops the campaign (a
  // file that cannot be written) is one line and exit 70, not an abort.
  try {
    if (tamper) {
      diffeocert::campaign::TamperCampaignOptions t;
      t.seed = o.seed;
      t.cases = o.cases;
      t.diffeocert = binary;
      t.dir = tamper_dir.empty() ? (std::filesystem::temp_directory_path() / "diffeocert_tamper_campaign").string()
                                 : tamper_dir;
      const auto s = diffeocert::campaign::RunTamperCampaign(t, quiet ? nullptr : &std::cerr);
      std::cout << diffeocert::campaign::TamperSummaryText(s, t);
      for (const std::string& f : s.failures) std::cout << "FAILURE: " << f << "\n";
      return s.ok() ? 0 : 1;
    }
    if (sphere_world) {
      const auto s = diffeocert::campaign::RunSphereWorldCampaign(o.seed, o.cases, std::min(o.max_depth, 8),
                                                                  std::min(o.max_width, 64));
      std::cout << "sphere-world campaign: " << s.cases << " cases, " << s.runs << " runs, " << s.pieces << " pieces, "
                << s.seconds << " s; false certificates " << s.false_certificates << ", bad witnesses "
                << s.bad_witnesses << ", bracket failures " << s.bracket_failures << "; 1e-6 violations caught "
                << s.caught << " of " << s.cases << ", rings 1e-6 inside certified " << s.certified_inside << " of "
                << s.cases << "\n";
      for (const std::string& f : s.failures) std::cout << "FAILURE: " << f << "\n";
      return s.ok() ? 0 : 1;
    }
    if (!o.save_cases_to.empty()) std::filesystem::create_directories(o.save_cases_to);
    const auto s = diffeocert::campaign::RunCampaign(o, quiet ? nullptr : &std::cerr);
    std::cout << diffeocert::campaign::SummaryMarkdown(s, o);
    for (const std::string& f : s.failures) std::cout << "FAILURE: " << f << "\n";
    return s.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "diffeocert_campaign: " << e.what() << "\n";
    return 70;
  }
}
