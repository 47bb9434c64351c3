#!/usr/bin/env bash
# Byte-identical outputs: runs a fixed list of --reproducible certify and plan
# commands (the examples' and the README's, and test models of
# ../shared/testvectors) into a temporary folder and compares the SHA-256 of
# every output file (and of every exit code) with tests/golden/reproducible.sha256.
# A refactoring that must not change behaviour (issue 25) keeps this passing.
#   bash scripts/check-reproducible.sh [--update] [BINARY]   (default build/cli/diffeocert)
# --update rewrites the manifest from this binary's outputs.
#
# Normalised before hashing: the certificate's "revision" (`git describe` of
# the build, tool.revision in the JSON and the HTML report), which changes with
# every commit although the computation does not; the certificates are
# normalised before the plans read them, since a partial plan records its
# certificate's SHA-256. Nothing else: --reproducible
# leaves out wall times and timestamps, and the commands run inside the
# temporary folder with relative paths (models/, examples/, tv/ are symbolic
# links there), so the paths the outputs record are the same on every machine.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
update=0
if [ "${1:-}" = "--update" ]; then
  update=1
  shift
fi
bin=$(realpath "${1:-$repo/build/cli/diffeocert}")
shared=${DIFFEOCERT_SHARED_DIR:-$repo/../shared}
manifest=$repo/tests/golden/reproducible.sha256
[ -x "$bin" ] || { echo "check-reproducible: no binary $bin" >&2; exit 66; }
[ -d "$shared/testvectors" ] || { echo "check-reproducible: no test vectors in $shared/testvectors" >&2; exit 66; }

tmp=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT  # KEEP=1: keep the outputs (the path is printed)
if [ -n "${KEEP:-}" ]; then echo "check-reproducible: outputs in $tmp/out" >&2; fi
cd "$tmp"
ln -s "$repo/models" models
ln -s "$repo/examples" examples
ln -s "$(realpath "$shared/testvectors")" tv
mkdir out
codes=out/exit-codes.txt
: > "$codes"

# run NAME ARGS...: one command; its exit code goes into the manifest (a
# violated plan's 1 is as much a result as its JSON), its stderr into the log.
run() {
  local name=$1
  shift
  local code=0
  "$bin" "$@" > "out/$name.stdout" 2> "log.$name" || code=$?
  echo "$name $code" >> "$codes"
  # stdout is compared too, except where it is empty.
  [ -s "out/$name.stdout" ] || rm -f "out/$name.stdout"
}

# tool.revision: `git describe` of the build, in the JSON and in the HTML report's inputs table.
normalise() {
  sed -i -E -e 's/"revision": "[^"]*"/"revision": "REVISION"/g' \
    -e 's|<th>revision</th><td><span class="val">[^<]*</span>|<th>revision</th><td><span class="val">REVISION</span>|g' "$@"
}

python3 -c "xs=[-7.5+15*i/8 for i in range(9)]; print('x,y'); [print(f'{x},{y}') for x in xs for y in xs]" > grid.csv
printf 'x,y\n-6,6\n-4,6\n6,-6\n' > starts.csv
printf '{"points": [[0, 6], [3, -1], [-2, 6]]}\n' > goals.json
printf 't,x,y\n0,-5,6\n10,-1,6\n20,3,6.5\n' > goal_path.csv
printf 'x,y\n0.1,0.1\n-0.2,0.3\n0.4,-0.1\n' > shear_points.csv
m=models/corridor.safetensors
R=--reproducible

# ---- certify --------------------------------------------------------------
# The examples' property run (README, docs/commands.md), with every report.
run corridor-property certify --model $m --property examples/corridor.property.yaml $R --quiet \
  --json out/corridor-property.json --html out/corridor-property.html --markdown out/corridor-property.md \
  --junit out/corridor-property.junit.xml
# The certificate the planner uses (docs/commands.md, "plan"), with a moving-goal bound.
run corridor certify --model $m --scenario corridor --goal-speed-bound 0.5 $R --quiet --json out/corridor.json
# A radius above the proved one: violated (exit 1).
run corridor-violated certify --model $m --scenario corridor --radius 2.6 --no-local-bounds $R --quiet \
  --json out/corridor-violated.json
# The paper's Example 1 shear map and test models.
run shear certify --model shear --center 0,0 --radius 1 --safe-set examples/room_with_pillar.geojson $R --quiet \
  --json out/shear.json
run tv_small certify --model tv/tv_small.safetensors --scenario corridor --no-local-bounds $R --quiet \
  --json out/tv_small.json
run tv_uneven certify --model tv/tv_uneven.safetensors --scenario corridor --no-coverage --no-local-bounds $R --quiet \
  --json out/tv_uneven.json

# The plans below read these certificates, and the partial plans record their
# SHA-256: normalised now, so that hash does not carry the revision either.
normalise out/*.json

# ---- plan -----------------------------------------------------------------
# All pairs of the 9 x 9 grid inside X' (docs/commands.md), with its figure.
run plan-grid plan --certificate out/corridor.json --starts grid.csv --goals grid.csv --skip-outside \
  --svg-max-trajectories 80 $R --json out/plan-grid.json --svg out/plan-grid.svg
# --starts x --goals all pairs with CSV, closed loop and the gradient-flow comparison.
run plan-pairs plan --certificate out/corridor.json --starts starts.csv --goals goals.json --samples 41 \
  --closed-loop --compare-gradient-flow $R --json out/plan-pairs.json --csv out/plan-pairs.csv --svg out/plan-pairs.svg
# The same split in two shards and merged.
run plan-shard1 plan --certificate out/corridor.json --starts starts.csv --goals goals.json --samples 41 \
  --closed-loop --compare-gradient-flow $R --shard 1/2 --json out/plan-shard1.json
run plan-shard2 plan --certificate out/corridor.json --starts starts.csv --goals goals.json --samples 41 \
  --closed-loop --compare-gradient-flow $R --shard 2/2 --json out/plan-shard2.json
run plan-merged merge out/plan-shard2.json out/plan-shard1.json $R --json out/plan-merged.json \
  --csv out/plan-merged.csv --svg out/plan-merged.svg
# One pair: the whole trajectory in the JSON; finite-time flow; a moving goal (Thm 2).
run plan-one plan --certificate out/corridor.json --start -6,6 --goal 3,-1 $R --json out/plan-one.json
run plan-finite plan --certificate out/corridor.json --start -6,6 --goal 0,6 --flow finite-time $R \
  --json out/plan-finite.json
run plan-moving plan --certificate out/corridor.json --start 6,-6 --goal-path goal_path.csv --t-final 25 \
  --closed-loop $R --json out/plan-moving.json --svg out/plan-moving.svg
# Refusals: a start outside X' (exit 1), and without a certificate a path through the obstacle (exit 1).
run plan-outside plan --certificate out/corridor.json --start 0,-6 --goal 0,6 $R --json out/plan-outside.json
run plan-samples plan --model $m --scenario corridor --start 0,-6 --goal 0,6 $R --json out/plan-samples.json \
  --csv out/plan-samples.csv
# The shear map's gradient-flow figure (the paper's Fig. 5(b)), all pairs without a safe set.
run plan-shear plan --model shear --center 0,0 --radius 1 --compare-gradient-flow --start 0.5,0.2 \
  --goal -0.3,0.4 $R --json out/plan-shear.json --svg out/plan-shear.svg
run plan-shear-pairs plan --model shear --starts shear_points.csv --goals shear_points.csv --samples 51 $R \
  --json out/plan-shear-pairs.json --csv out/plan-shear-pairs.csv
# Test models: a certificate of tv_small, and tv_uneven with the corridor's safe set checked by samples.
run plan-tv_small plan --certificate out/tv_small.json --starts grid.csv --goals goals.json --skip-outside \
  --samples 41 $R --json out/plan-tv_small.json --csv out/plan-tv_small.csv
run plan-tv_uneven plan --model tv/tv_uneven.safetensors --scenario corridor --starts starts.csv --goals goals.json \
  --samples 41 --closed-loop $R --json out/plan-tv_uneven.json

# ---- compare -------------------------------------------------------------
normalise out/*
(cd out && sha256sum -- * | sort -k2) > actual.sha256
if [ "$update" = 1 ]; then
  mkdir -p "$(dirname "$manifest")"
  cp actual.sha256 "$manifest"
  echo "check-reproducible: wrote $manifest ($(wc -l < "$manifest") files)"
  exit 0
fi
[ -f "$manifest" ] || { echo "check-reproducible: no manifest $manifest (run with --update)" >&2; exit 66; }
if ! diff -u "$manifest" actual.sha256 > diff.txt; then
  echo "check-reproducible: outputs differ from $manifest:" >&2
  grep '^[-+][0-9a-f]' diff.txt >&2 || cat diff.txt >&2
  exit 1
fi
echo "check-reproducible: $(wc -l < actual.sha256) outputs byte-identical to $manifest"
