#!/usr/bin/env bash
# Style and bug-prone checks of the files listed below (new code and the
# files reworked for issue 9; extend the list as files are brought in):
# clang-format (.clang-format: Google, 120 columns) must leave them unchanged
# and clang-tidy (.clang-tidy: bugprone-* and a few more) must report nothing.
# Needs a configured build with compile_commands.json (default: build/).
#   bash scripts/lint.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
format_files=(
  src/file_io.h src/file_io.cpp src/parse_number.h src/parse_number.cpp src/model_metadata.h src/model_metadata.cpp
  src/safetensors.h src/safetensors.cpp src/points_io.h src/points_io.cpp src/labelled_data.h src/labelled_data.cpp
  src/mat_v5_index.h src/mat_v5_index.cpp tests/core/mat_file_test.cpp
  src/load_map.h src/process_setup.h src/process_setup.cpp reports/json_field_reader.h tests/core/process_setup_test.cpp
  src/sha256.h src/sha256.cpp tests/core/sha256_test.cpp src/eigen_blocking.h src/eigen_blocking.cpp
  src/fixed_order_product.h src/fixed_order_product*.cpp src/fixed_order_product_kernel.inc src/cayley.h tests/core/fixed_order_product_test.cpp
  cli/cli_support.h cli/cli_support.cpp cli/main.cpp
  fuzz/*.h fuzz/*.cpp tests/support/*.h tests/support/*.cpp tests/cli/cli_run.h tests/cli/bad_inputs_test.cpp
  tests/core/file_io_test.cpp tests/core/points_io_test.cpp tests/verify/soundness_campaign_test.cpp
  tests/verify/engines_test.cpp tests/cli/determinism_test.cpp bench/soundness_campaign_main.cpp
  verify/area_bounds.h verify/area_bounds.cpp tests/verify/area_bounds_test.cpp
  verify/claim_checks.h verify/claim_checks.cpp tests/cli/trust_campaign_test.cpp
  src/directed_decimal.h src/directed_decimal.cpp tests/core/directed_decimal_test.cpp tests/cli/report_bounds_test.cpp
  src/sphere_world.h src/sphere_world.cpp tests/core/sphere_world_test.cpp
  planner/all_pairs.h planner/all_pairs.cpp api/plan_job.h api/plan_job.cpp api/plan_merge.h api/plan_merge.cpp
  api/model_normalization.h api/model_normalization.cpp cli/plan_command.cpp cli/plan_cli.h
)
tidy_files=(
  src/file_io.cpp src/parse_number.cpp src/model_metadata.cpp src/safetensors.cpp src/points_io.cpp
  src/labelled_data.cpp src/mat_v5_index.cpp src/process_setup.cpp src/sha256.cpp src/eigen_blocking.cpp src/fixed_order_product.cpp cli/cli_support.cpp cli/main.cpp cli/certify_command.cpp
  cli/model_commands.cpp cli/report_command.cpp reports/write_reports.cpp tests/support/soundness_campaign.cpp
  verify/area_bounds.cpp verify/claim_checks.cpp src/directed_decimal.cpp
)
format=$(command -v clang-format-14 || command -v clang-format)
tidy=$(command -v clang-tidy-14 || command -v clang-tidy)
status=0
for f in "${format_files[@]}"; do
  if ! diff -u "$f" <("$format" --style=file "$f") > /tmp/lint-format.diff; then
    echo "lint: $f is not clang-formatted (run: $format -i $f):"
    head -20 /tmp/lint-format.diff
    status=1
  fi
done
[ -f "$build/compile_commands.json" ] || { echo "lint: $build/compile_commands.json missing (configure first)"; exit 1; }
# The compile database is GCC's: clang-tidy ignores its GCC-only warning flags
# (-Wno-maybe-uninitialized) instead of reporting them as errors.
printf '%s\n' "${tidy_files[@]}" | xargs -P "$(nproc)" -n 1 "$tidy" -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option > /tmp/lint-tidy.log 2>&1 || status=1
if grep -E "(warning|error):" /tmp/lint-tidy.log; then status=1; fi
[ $status -eq 0 ] && echo "lint: clang-format and clang-tidy clean on ${#format_files[@]} + ${#tidy_files[@]} files"
exit $status
