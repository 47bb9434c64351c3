#!/usr/bin/env bash
# The sanitizer build: clang-14 with AddressSanitizer + UndefinedBehaviorSanitizer
# (and libFuzzer coverage, so that the same build also gives the fuzzers),
# warnings as errors, assertions on; then tests under CTest. Any sanitizer
# report aborts the test that triggers it (-fno-sanitize-recover).
#   bash scripts/sanitize.sh          # CI: the bounded smoke below
#   bash scripts/sanitize.sh --all    # every target and every test (slow: ~3x the Release suite)
#   SANITIZE_BUILD_DIR=... bash scripts/sanitize.sh
#   SANITIZE_SUITES="core_tests" bash scripts/sanitize.sh   # a chosen set of suites
# The smoke (CI) builds and runs the suites that hold the parsers, the input
# and output checks and the arithmetic the verdicts rest on: core_tests
# (safetensors, points, labelled data, file checks, mutated inputs),
# geometry_tests (WKT/GeoJSON, validation, mutated inputs),
# soundness_campaign_tests (random models and safe sets through the whole
# certify path) and cli_tests (the binary: bad inputs end to end, exit codes,
# write-through outputs, determinism), leaving out what only repeats a code
# path at a larger size (SANITIZE_EXCLUDE, a CTest regex; default: the
# paper-size model's inverse tests, minutes each under the sanitizers; the
# three smaller test models run the same code). The same build gives the fuzzers
# (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SANITIZE_BUILD_DIR:-build-sanitize}
jobs=${JOBS:-$(nproc)}
all=0
[ "${1:-}" = "--all" ] && all=1
bash scripts/install-deps.sh --ci
bash scripts/configure-sanitize.sh "$build"
# intercept_tls_get_addr=0: clang-14's runtime (fixed in LLVM 17) can take a
# malloc'd dynamic TLS block for a pre-2.25 glibc header and read garbage
# from it; LeakSanitizer's tracer then dies at exit ("Tracer caught signal
# 11 ... LeakSanitizer has encountered a fatal error", exit 134) in a process
# that did nothing wrong: CI's run of stop 16 (CliTest.LocalConstants...) and
# one of three local runs of the sanitized CLI suite; google/sanitizers#1353.
# Leak checking stays on. tests/cli/cli_run.h prints the stderr of a process
# that dies, so a CI log shows such a report.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:intercept_tls_get_addr=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$(pwd)/scripts/ubsan.supp}
if [ $all = 1 ]; then
  cmake --build "$build" -j"$jobs"
  ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 3000
  exit
fi
read -r -a suites <<< "${SANITIZE_SUITES:-core_tests geometry_tests soundness_campaign_tests cli_tests}"
cmake --build "$build" -j"$jobs" --target "${suites[@]}"
label=$(IFS='|'; echo "^(${suites[*]})\$")
exclude=${SANITIZE_EXCLUDE-'InverseTest\.[A-Za-z]*/"tv_paper_size"'}
ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 1500 -L "$label" ${exclude:+-E "$exclude"}
