#!/usr/bin/env bash
# Issue 25's ratio alone: `certify --no-coverage --no-local-bounds` (no figure
# output, so no figure data) on tv_paper_size against `eval --no-jacobian` of
# 50,000 evenly spread boundary samples (the sampling check of
# bench/ratios.sh), as whole processes, alternately, ROUNDS rounds (one
# warm-up each); prints the medians, the median of the rounds' certify / eval
# ratios with their range, and the load average. With a second binary
# (BASE_BIN, e.g. a copy of the binary before a change) its certify runs in
# the same rounds, and the medians of new / base are printed too: this VM's
# speed drifts by 10-30% within minutes, so only ratios taken round by round
# compare.
#
#   bash bench/certify-vs-eval.sh [BIN] [ROUNDS] [BASE_BIN]
#   bash bench/certify-vs-eval.sh build/cli/diffeocert 9 /tmp/diffeocert-old
#
# Aim (issue 25): certify / eval <= 0.3.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/cli/diffeocert}
rounds=${2:-9}
base=${3:-}
build=$(dirname "$(dirname "$bin")")
mk=$build/tools/diffeocert-make-input
shared=${DIFFEOCERT_SHARED_DIR:-../shared}
paper=$shared/testvectors/tv_paper_size.safetensors
for f in "$bin" "$mk" "$paper" ${base:+"$base"}; do
  [ -e "$f" ] || { echo "certify-vs-eval: $f missing (build first)" >&2; exit 66; }
done
command -v python3 >/dev/null || { echo "certify-vs-eval: needs python3" >&2; exit 69; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$mk" boundary-samples --count 50000 --out "$out/boundary50k.csv" 2>/dev/null
eval_cmd="$bin eval --model $paper --points $out/boundary50k.csv --no-jacobian --input-scale 0.0625 --input-offset 0.5 --json $out/eval.json"
cert_args="certify --model $paper --scenario corridor --no-coverage --no-local-bounds --json $out/cert.json"
python3 - "$rounds" "$eval_cmd" "$bin $cert_args" "${base:+$base $cert_args}" <<'PY'
import os, shlex, statistics, subprocess, sys, time
rounds, eval_cmd, new_cmd, base_cmd = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
def once(cmd):
    t0 = time.perf_counter()
    rc = subprocess.run(shlex.split(cmd), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    if rc not in (0, 1, 2):
        sys.exit(f"certify-vs-eval: exit {rc} from {cmd}")
    return time.perf_counter() - t0
cmds = [eval_cmd, new_cmd] + ([base_cmd] if base_cmd else [])
for c in cmds:
    once(c)
load0 = os.getloadavg()[0]
runs = [[once(c) for c in cmds] for _ in range(rounds)]
load1 = os.getloadavg()[0]
med = statistics.median
def ratio(i, j):
    r = sorted(run[i] / run[j] for run in runs)
    return f"{med(r):.3f} [{r[0]:.3f}-{r[-1]:.3f}]"
print(f"eval {med(r[0] for r in runs) * 1e3:.0f} ms, certify {med(r[1] for r in runs) * 1e3:.0f} ms: "
      f"certify / eval {ratio(1, 0)} (aim <= 0.3)")
if base_cmd:
    print(f"base certify {med(r[2] for r in runs) * 1e3:.0f} ms: base / eval {ratio(2, 0)}, new / base {ratio(1, 2)}")
print(f"{rounds} rounds, alternating; load average {load0:.2f} before, {load1:.2f} after")
PY
