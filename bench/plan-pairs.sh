#!/usr/bin/env bash
# Issue 26's planning aim, measured as users run the tool: all pairs of 100
# starts x 100 goals (201 time samples: t_0 and 200 steps, the default) with
# `plan --certificate C --starts S --goals G`, whole processes, on the shipped
# corridor model (straight z-lines) and on the sphere-world room
# (models/room-sphere-world, examples/room_pillars.*: shortest z-paths among
# its 3 disks, a graph search per goal). Aim: the room within 2x of the
# corridor. The two commands run alternately (RUNS rounds, default 3); the
# table gives each one's median wall time and the ratio of the medians.
# Starts and goals: the first 100 points of a 14 x 14 grid of the box that
# `plan --skip-outside` keeps (proved in X'), goals in the reverse order.
#
#   bash bench/plan-pairs.sh [BUILD_DIR]      (default: build; THREADS=2 RUNS=3 OUT=bench-out)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-build}/cli/diffeocert")
out=${OUT:-bench-out}
runs=${RUNS:-3}
threads=${THREADS:-2}
[ -x "$bin" ] || { echo "plan-pairs: $bin missing (build first)" >&2; exit 66; }
mkdir -p "$out"
"$bin" certify --model models/corridor.safetensors --scenario corridor --quiet --json "$out/pp-corridor.cert.json"
"$bin" certify --model models/room-sphere-world.safetensors --property examples/room_pillars.property.yaml --quiet \
  --json "$out/pp-room.cert.json"
python3 - "$bin" "$out" "$runs" "$threads" <<'EOF'
import json, os, statistics, subprocess, sys, time
bin, out, runs, threads = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
def points(name, lo, hi):
    grid = [(lo + (hi - lo) * i / 13, lo + (hi - lo) * j / 13) for i in range(14) for j in range(14)]
    path = f"{out}/pp-{name}-grid.csv"
    with open(path, "w") as f:
        f.write("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in grid))
    subprocess.run([bin, "plan", "--certificate", f"{out}/pp-{name}.cert.json", "--starts", path, "--goal", "0,6",
                    "--skip-outside", "--samples", "2", "--json", f"{out}/pp-{name}-kept.json"],
                   check=True, stderr=subprocess.DEVNULL)
    kept = [p["start"] for p in json.load(open(f"{out}/pp-{name}-kept.json"))["pairs"]]
    # The kept starts as the grid's own numbers (the plan prints them back through the normalisation).
    chosen = [min(grid, key=lambda g: (g[0] - k[0]) ** 2 + (g[1] - k[1]) ** 2) for k in kept][:100]
    if len(chosen) < 100:
        sys.exit(f"plan-pairs: only {len(chosen)} grid points in X' of {name}")
    for role, pts in (("starts", chosen), ("goals", chosen[::-1])):
        with open(f"{out}/pp-{name}-{role}.csv", "w") as f:
            f.write("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in pts))
points("corridor", -7.5, 7.5)
points("room", -7.5, 7.5)
def cmd(name):
    return [bin, "plan", "--certificate", f"{out}/pp-{name}.cert.json", "--starts", f"{out}/pp-{name}-starts.csv",
            "--goals", f"{out}/pp-{name}-goals.csv", "--threads", threads, "--json", f"{out}/pp-{name}-plan.json"]
def once(name):
    t0 = time.perf_counter()
    subprocess.run(cmd(name), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0
load0 = os.getloadavg()
times = {"corridor": [], "room": []}
for _ in range(runs):
    for name in times:
        times[name].append(once(name))
load1 = os.getloadavg()
med = {k: statistics.median(v) for k, v in times.items()}
summ = {k: json.load(open(f"{out}/pp-{k}-plan.json"))["summary"] for k in times}
print(f"`plan --certificate C --starts S --goals G`, 100 x 100 pairs, 201 samples, {threads} threads, whole processes, "
      f"alternately, median of {runs}; load average {load0[0]:.1f} before, {load1[0]:.1f} after\n")
print("| model | pairs arrived | wall (median) | runs | ratio to the corridor |")
print("|---|---|---|---|---|")
for k, label in (("corridor", "shipped corridor model (straight z-lines)"),
                 ("room", "room-sphere-world, 3 disks (shortest z-paths)")):
    print(f"| {label} | {summ[k]['arrived']} of {summ[k]['pairs']} | {med[k]:.2f} s | "
          f"{', '.join(f'{t:.2f}' for t in times[k])} | {med[k] / med['corridor']:.2f} |")
EOF
