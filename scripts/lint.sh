#!/usr/bin/env bash
# Style and bug-prone checks: clang-format (.clang-format: Google, 120
# columns) must leave every tracked C++ file unchanged (reported by folder),
# the libraries' headers must be included as <diffeocert/FOLDER/x.h> (as the
# install tree's users include them), and clang-tidy (.clang-tidy: bugprone-*
# and a few more) must report nothing on the files listed below.
# Needs a configured build with compile_commands.json (default: build/).
#   bash scripts/lint.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
# Every tracked C++ file, folder by folder (the whole tree is formatted).
mapfile -t format_files < <(git ls-files '*.h' '*.cpp' '*.cc' '*.inc' '*.hpp')
tidy_files=(
  src/file_io.cpp src/parse_number.cpp src/model_metadata.cpp src/safetensors.cpp src/points_io.cpp
  src/labelled_data.cpp src/mat_v5_index.cpp src/process_setup.cpp src/sha256.cpp src/eigen_blocking.cpp src/fixed_order_product.cpp cli/cli_support.cpp cli/main.cpp cli/certify_command.cpp
  cli/model_commands.cpp cli/report_command.cpp reports/write_reports.cpp tests/support/soundness_campaign.cpp
  verify/area_bounds.cpp verify/claim_checks.cpp src/directed_decimal.cpp
)
format=$(command -v clang-format-14 || command -v clang-format)
tidy=$(command -v clang-tidy-14 || command -v clang-tidy)
status=0
declare -A unformatted=()
for f in "${format_files[@]}"; do
  if ! diff -u "$f" <("$format" --style=file "$f") > /tmp/lint-format.diff; then
    echo "lint: $f is not clang-formatted (run: $format -i $f):"
    head -20 /tmp/lint-format.diff
    unformatted[${f%%/*}]=$(( ${unformatted[${f%%/*}]:-0} + 1 ))
    status=1
  fi
done
for folder in "${!unformatted[@]}"; do echo "lint: $folder/: ${unformatted[$folder]} file(s) not clang-formatted"; done
# A library header named by its folder alone ("src/bilipnet.h") would build
# here but not for an installed package's users.
if git grep -nE '#include "(src|geometry|planner|verify|train|reports|api)/|#include "diffeocert/(version|revision)\.h"' -- \
     '*.h' '*.cpp' '*.cc' '*.inc' '*.hpp'; then
  echo "lint: include the libraries' headers as <diffeocert/FOLDER/x.h> (lines above)"
  status=1
fi
[ -f "$build/compile_commands.json" ] || { echo "lint: $build/compile_commands.json missing (configure first)"; exit 1; }
# The compile database is GCC's: clang-tidy ignores its GCC-only warning flags
# (-Wno-maybe-uninitialized) instead of reporting them as errors.
printf '%s\n' "${tidy_files[@]}" | xargs -P "$(nproc)" -n 1 "$tidy" -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option > /tmp/lint-tidy.log 2>&1 || status=1
if grep -E "(warning|error):" /tmp/lint-tidy.log; then status=1; fi
[ $status -eq 0 ] && echo "lint: clang-format clean on ${#format_files[@]} files, includes <diffeocert/...>, clang-tidy clean on ${#tidy_files[@]} files"
exit $status
