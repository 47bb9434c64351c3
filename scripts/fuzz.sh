#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ on its committed seed corpus
# (fuzz/corpus/<target>/) for FUZZ_SECONDS seconds each (default 60), two at
# a time, in the sanitizer build (scripts/configure-sanitize.sh). Fails on a
# crash, a leak, a timeout (> 10 s for one input), an out-of-memory (> 2 GB) or
# any sanitizer report; the offending inputs are kept in out/fuzz/.
#   bash scripts/fuzz.sh                 # all targets, 60 s each
#   FUZZ_SECONDS=10 bash scripts/fuzz.sh points_fuzzer wkt_fuzzer
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SANITIZE_BUILD_DIR:-build-sanitize}
seconds=${FUZZ_SECONDS:-60}
jobs=${JOBS:-$(nproc)}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(safetensors_fuzzer wkt_fuzzer geojson_fuzzer points_fuzzer labelled_csv_fuzzer
           labelled_mat_fuzzer certificate_fuzzer train_config_fuzzer partial_certificate_fuzzer)
fi
bash scripts/install-deps.sh --ci
[ -f "$build/CMakeCache.txt" ] || bash scripts/configure-sanitize.sh "$build"
cmake --build "$build" -j"$jobs" --target "${targets[@]}"
mkdir -p out/fuzz
# intercept_tls_get_addr=0: see scripts/sanitize.sh (a sanitizer-runtime fault at exit, not ours).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

run_one() {
  local t=$1 work
  work=$(mktemp -d)
  cp -r "fuzz/corpus/$t/." "$work/"
  local dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
  if "$build/fuzz/$t" "$work" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -artifact_prefix="out/fuzz/$t-" -print_final_stats=1 > "out/fuzz/$t.log" 2>&1; then
    echo "fuzz: $t ok ($(grep -o 'stat::number_of_executed_units: *[0-9]*' "out/fuzz/$t.log" | grep -o '[0-9]*$') runs in ${seconds} s)"
    rm -rf "$work"
  else
    echo "fuzz: $t FAILED (log out/fuzz/$t.log, input out/fuzz/$t-*):"
    grep -E "ERROR|fuzz:|SUMMARY|Test unit written" "out/fuzz/$t.log" | head -20
    rm -rf "$work"
    return 1
  fi
}

failed=0
pids=()
names=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
if [ $failed -ne 0 ]; then
  echo "fuzz: at least one target failed"
  exit 1
fi
echo "fuzz: every target ran ${seconds} s without a finding"
