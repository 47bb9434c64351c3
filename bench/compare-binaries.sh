#!/usr/bin/env bash
# A/B of two builds on one command, as whole processes: the two binaries run
# alternately (one warm-up each), ROUNDS rounds; prints both medians and the
# median of the rounds' new / base ratios with their range. This VM's speed
# drifts by 10-30% within minutes, so only ratios taken round by round compare.
#
#   bash bench/compare-binaries.sh BASE_BIN NEW_BIN ROUNDS ARGS...
#   bash bench/compare-binaries.sh /tmp/base/build/cli/diffeocert build/cli/diffeocert 11 \
#     certify --model ../shared/testvectors/tv_paper_size.safetensors --scenario corridor --radius max \
#     --no-coverage --no-local-bounds --no-gradient-flow --no-figures --json /tmp/ab.json
#
# (BASE_BIN from a worktree of the base revision: git worktree add /tmp/base REV,
# then cmake -S /tmp/base -B /tmp/base/build -DCMAKE_BUILD_TYPE=Release -DDIFFEOCERT_NATIVE=OFF.)
set -euo pipefail
[ $# -ge 4 ] || { sed -n '2,13p' "$0" >&2; exit 64; }
base=$1 new=$2 rounds=$3
shift 3
for b in "$base" "$new"; do [ -x "$b" ] || { echo "compare-binaries: $b is not an executable" >&2; exit 66; }; done
python3 - "$base" "$new" "$rounds" "$@" <<'PY'
import statistics, subprocess, sys, time
base, new, rounds, args = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
def once(binary):
    t0 = time.perf_counter()
    rc = subprocess.run([binary] + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    if rc not in (0, 1, 2):
        sys.exit(f"compare-binaries: exit {rc} from {binary}")
    return time.perf_counter() - t0
once(base), once(new)
runs = [(once(base), once(new)) for _ in range(rounds)]
b = [x for x, _ in runs]
n = [y for _, y in runs]
r = sorted(y / x for x, y in runs)
print(f"base {statistics.median(b) * 1e3:.1f} ms  new {statistics.median(n) * 1e3:.1f} ms  "
      f"new/base {statistics.median(r):.3f} [{r[0]:.3f}-{r[-1]:.3f}] ({rounds} rounds)")
PY
