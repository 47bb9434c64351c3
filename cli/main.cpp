// diffeocert: certify learned motion planners. See README.md.
#include <iostream>

#include "cli/cli_support.h"
#include "cli/shard_support.h"
#include <diffeocert/src/eigen_blocking.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/process_setup.h>
#include <diffeocert/version.h>

namespace {

constexpr const char* kExitCodes =
    "Exit codes:\n"
    "  0   success (certify: every property certified)\n"
    "  1   violated: a property fails, a witness is reported\n"
    "  2   inconclusive: neither proved nor refuted within tolerance/budget\n"
    "  64  bad usage (unknown flag, bad value)\n"
    "  65  bad input data (malformed safetensors, wrong shapes, missing tensors,\n"
    "      NaN/Inf weights, unsupported dtype, invalid polygon, bad points)\n"
    "  66  an input file is missing, unreadable or not a regular file\n"
    "  70  internal error\n"
    "  73  an output file cannot be written (missing folder, disk full)\n"
    "  130, 143  train interrupted by SIGINT / SIGTERM: checkpoint written (continue with --resume)\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace diffeocert;
  TuneAllocatorForBatchWork();
  PinEigenBlocking();
  CLI::App root{"diffeocert " DIFFEOCERT_VERSION
                ": prove that a learned BiLipNet motion planner is safe, or find the counterexample"};
  root.footer(kExitCodes);
  root.require_subcommand(1);
  root.set_version_flag("--version", DIFFEOCERT_VERSION);
  std::vector<cli::Command> commands = {
      cli::AddInfoCommand(root),    cli::AddEvalCommand(root),   cli::AddInverseCommand(root),
      cli::AddCertifyCommand(root), cli::AddTrainCommand(root),  cli::AddEvaluateCommand(root),
      cli::AddPlanCommand(root),    cli::AddReportCommand(root), cli::AddMergeCommand(root)};
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return root.exit(e);  // --help, --version
    std::cerr << "diffeocert: " << cli::DescribeParseError(root, e) << "\n";
    return static_cast<int>(ExitCode::kUsage);
  }
  try {
    for (auto& c : commands)
      if (c.app->parsed()) return c.action();
  } catch (const Error& e) {
    std::cerr << "diffeocert: " << e.what() << "\n";
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::cerr << "diffeocert: internal error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kInternal);
  }
  return static_cast<int>(ExitCode::kInternal);
}
