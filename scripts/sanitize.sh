#!/usr/bin/env bash
# The sanitizer build: clang-14 with AddressSanitizer + UndefinedBehaviorSanitizer
# (and libFuzzer coverage, so that the same build also gives the fuzzers),
# warnings as errors, assertions on; then the whole test suite under CTest.
# Any sanitizer report aborts the test that triggers it (-fno-sanitize-recover).
#   bash scripts/sanitize.sh            # configure, build, ctest
#   SANITIZE_BUILD_DIR=... bash scripts/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SANITIZE_BUILD_DIR:-build-sanitize}
jobs=${JOBS:-$(nproc)}
bash scripts/install-deps.sh --ci
bash scripts/configure-sanitize.sh "$build"
cmake --build "$build" -j"$jobs"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 1500
