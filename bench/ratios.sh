#!/usr/bin/env bash
# The ratios of issue 11 ("speed and scale"), measured as users run the tool:
# whole processes with default flags, every command of one table in one run
# of this script: the gate and the sampling check alternately (at least 9
# rounds; the ratio is the median of the rounds' ratios), the rest by
# hyperfine (Debian package), medians of RUNS runs.
#
#   bash bench/ratios.sh [BUILD_DIR]        (default: build)
#   RUNS=9 THREADS=2 OUT=bench-out bash bench/ratios.sh
#
# Prints a Markdown table (docs/performance.md, "Whole processes") and keeps the raw
# hyperfine JSON and certificates in $OUT. The gate is `certify --radius max`
# deciding the boundary statement only: without the measurements made on the
# certified X' (--no-coverage --no-local-bounds --no-gradient-flow) and
# without the figures' data (--no-figures); the sampling check it is compared with is `eval
# --no-jacobian` of 50,000 points spread evenly over the same boundary (what
# the paper's code evaluates to estimate the level, without a proof).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bin=$build/cli/diffeocert
mk=$build/tools/diffeocert-make-input
out=${OUT:-bench-out}
runs=${RUNS:-5}
threads=${THREADS:-2}
shared=${DIFFEOCERT_SHARED_DIR:-../shared}
paper=$shared/testvectors/tv_paper_size.safetensors
shipped=models/corridor.safetensors
for f in "$bin" "$mk" "$paper" "$shipped"; do
  [ -e "$f" ] || { echo "ratios: $f missing (build first: cmake --build $build)" >&2; exit 66; }
done
command -v hyperfine >/dev/null || { echo "ratios: needs hyperfine (apt-get install hyperfine)" >&2; exit 69; }
command -v python3 >/dev/null || { echo "ratios: needs python3" >&2; exit 69; }
mkdir -p "$out"
"$mk" boundary-samples --count 50000 --out "$out/boundary50k.csv" 2>/dev/null
"$mk" polygon --vertices 100000 --out "$out/poly100k.wkt" 2>/dev/null
"$mk" polygon --vertices 200000 --out "$out/poly200k.wkt" 2>/dev/null

corridor_norm="--input-scale 0.0625 --input-offset 0.5"
t="--threads $threads"
# hyperfine NAME COMMAND...: median wall seconds and mean user+sys CPU seconds.
time_it() {
  local name=$1
  shift
  hyperfine -N --warmup 1 --runs "$runs" --export-json "$out/$name.json" -i "$*" >/dev/null 2>&1 ||
    hyperfine -N --warmup 1 --runs "$runs" --export-json "$out/$name.json" -i "$*" >/dev/null
}
# pair_it NAME ROUNDS COMMAND_A COMMAND_B: A and B alternately (one warm-up
# each), wall and user+sys CPU seconds of every run. The gate's ratio is the
# median of the rounds' B/A: this machine's speed drifts by 10-30% within
# minutes, and a drift between two blocks of runs moved the ratio more than
# the changes it is meant to show.
pair_it() {
  python3 - "$out/$1.json" "$2" "$3" "$4" <<'PY'
import json, resource, shlex, subprocess, sys, time
path, rounds, a, b = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
def once(cmd):
    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    rc = subprocess.run(shlex.split(cmd), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    t, r1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
    if rc not in (0, 1, 2):
        sys.exit(f"ratios: exit {rc} from {cmd}")
    return t, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
once(a), once(b)
runs = [(once(a), once(b)) for _ in range(rounds)]
json.dump({"a": [x for x, _ in runs], "b": [y for _, y in runs]}, open(path, "w"))
PY
}
for m in paper shipped; do
  model=$paper
  [ $m = shipped ] && model=$shipped
  pair_it "eval-gate-$m" "$(( runs > 9 ? runs : 9 ))" \
    "$bin eval --model $model --points $out/boundary50k.csv --no-jacobian $corridor_norm --json $out/eval-$m.out.json" \
    "$bin certify --model $model --scenario corridor --radius max --no-coverage --no-local-bounds --no-gradient-flow --no-figures $t --json $out/gate-$m.cert.json"
  time_it "certify-$m" "$bin certify --model $model --scenario corridor --radius max $t --json $out/certify-$m.cert.json"
  time_it "nosearch-$m" "$bin certify --model $model --scenario corridor --radius max --no-coverage --no-local-bounds --no-gradient-flow --no-figures --no-search $t --json $out/nosearch-$m.cert.json"
done
# Issue 25: certify without coverage or local constants, as a user runs it
# with no figure output (the figures' data is computed only for --html or
# --figures), against the same sampling check; aim <= 0.3.
pair_it "eval-nofig-paper" "$(( runs > 9 ? runs : 9 ))" \
  "$bin eval --model $paper --points $out/boundary50k.csv --no-jacobian $corridor_norm --json $out/eval-nofig.out.json" \
  "$bin certify --model $paper --scenario corridor --no-coverage --no-local-bounds $t --json $out/nofig-paper.cert.json"
time_it "info-paper" "$bin info --model $paper"
time_it "help" "$bin --help"
# 100,000 and 200,000 vertices: time and peak memory of the default certify
# (the difference gives the memory a vertex costs, apart from the fixed part).
for v in 100k 200k; do
  /usr/bin/time -f "%e %M" -o "$out/poly$v.time" "$bin" certify --model "$shipped" --safe-set "$out/poly$v.wkt" \
    $corridor_norm --center-point 0,6 --radius max $t --json "$out/poly$v.cert.json" 2>/dev/null || true
done

python3 - "$out" "$runs" "$threads" <<'EOF'
import json, statistics, sys
out, runs, threads = sys.argv[1], sys.argv[2], sys.argv[3]
def t(name):
    r = json.load(open(f"{out}/{name}.json"))["results"][0]
    return r["median"], r["user"] + r["system"]
def paired(m):
    r = json.load(open(f"{out}/eval-gate-{m}.json"))
    med = statistics.median
    walls = [y[0] / x[0] for x, y in zip(r["a"], r["b"])]
    cpus = [y[1] / x[1] for x, y in zip(r["a"], r["b"])]
    ew, gw = med(x[0] for x in r["a"]), med(y[0] for y in r["b"])
    return ew, gw, med(walls), med(cpus), (min(walls), max(walls)), len(walls)
def cert(name):
    return json.load(open(f"{out}/{name}.cert.json"))
rows = []
for m, label in (("paper", "tv_paper_size (1.39 M parameters)"), ("shipped", "shipped corridor model")):
    ew, gw, ratio, cpu, spread, rounds = paired(m)
    cw, cc = t(f"certify-{m}")
    c = cert(f"gate-{m}")["properties"]["boundary_clearance"]
    s = c.get("search", {})
    proof = c["seconds"] - s.get("seconds", 0)
    full = cert(f"certify-{m}")["properties"]
    extra = full.get("coverage", {}).get("seconds", 0) + full.get("lipschitz", {}).get("seconds", 0)
    rows.append((label, ew, gw, ratio, cpu, cw, cw / ew, s.get("seconds", 0) / proof if proof > 0 else 0,
                 extra / full["boundary_clearance"]["seconds"], c["relative_gap"], spread, rounds))
print(f"Whole processes, {threads} threads; eval and gate alternately, {rows[0][11]} rounds each, their medians "
      f"and the median of the rounds' gate / eval (range in brackets); the rest medians of {runs} runs (hyperfine).\n")
print("| model | eval 50k samples | gate | **gate / eval** [range] (CPU) | certify (defaults) | certify / eval | search / proof | coverage + local bounds / clearance | relative gap |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r[0]} | {r[1]*1e3:.0f} ms | {r[2]*1e3:.0f} ms | **{r[3]:.2f}** [{r[10][0]:.2f}-{r[10][1]:.2f}] ({r[4]:.2f}) | {r[5]*1e3:.0f} ms | {r[6]:.2f} | {r[7]:.3f} | {r[8]:.2f} | {r[9]:.1e} |")
r = json.load(open(f"{out}/eval-nofig-paper.json"))
walls = [y[0] / x[0] for x, y in zip(r["a"], r["b"])]
print(f"\n`certify --no-coverage --no-local-bounds` (no figure output) on tv_paper_size: "
      f"{statistics.median(y[0] for y in r['b'])*1e3:.0f} ms, **{statistics.median(walls):.2f}** "
      f"[{min(walls):.2f}-{max(walls):.2f}] of `eval` of the 50,000 samples (aim <= 0.3), {len(walls)} rounds.")
iw, _ = t("info-paper")
hw, _ = t("help")
print(f"\n`info` on tv_paper_size: {iw*1e3:.0f} ms (process start alone, `--help`: {hw*1e3:.0f} ms).")
try:
    secs, kb = open(f"{out}/poly100k.time").read().split()
    c = cert("poly100k")
    secs2, kb2 = open(f"{out}/poly200k.time").read().split()
    per_vertex = (int(kb2) - int(kb)) * 1024 / 100000
    print(f"`certify` (defaults) on a 100,000-vertex polygon with the shipped model: {float(secs):.2f} s, "
          f"peak {int(kb)/1024:.0f} MB ({int(kb)*1024/100000:.0f} bytes per vertex, the fixed part included), "
          f"verdict {c['verdict']}; 200,000 vertices: {float(secs2):.2f} s, peak {int(kb2)/1024:.0f} MB, so "
          f"{per_vertex:.0f} bytes per added vertex.")
except Exception as e:
    print(f"100,000-vertex polygon: not measured ({e})")
EOF
