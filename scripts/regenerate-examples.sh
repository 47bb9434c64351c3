#!/usr/bin/env bash
# Re-make everything in examples/ that the binary produces, with the commands
# README.md and docs/commands.md show: the shipped model's certificate and reports through the
# corridor property, the figures, the leak figure of a violated radius and the
# all-pairs plan figure. `git diff --stat examples/` then shows what moved
# (the reports' timings and timestamps always do).
#   bash scripts/regenerate-examples.sh [BINARY]   (default build/cli/diffeocert)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/cli/diffeocert}
model=models/corridor.safetensors
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Exit codes: 0 certified is expected here, anything else stops the script.
"$bin" certify --model "$model" --property examples/corridor.property.yaml --quiet \
  --json examples/corridor.certificate.json --html examples/corridor.report.html \
  --markdown examples/corridor.summary.md --junit examples/corridor.junit.xml --figures "$tmp/figures"

# A radius above the proved one: the leak figure (exit 1, violated, is the point).
set +e
"$bin" certify --model "$model" --property examples/corridor.property.yaml --radius 2.6 --quiet \
  --json "$tmp/violated.json" --figures "$tmp/violated-figures"
code=$?
set -e
if [ "$code" -ne 1 ]; then
  echo "regenerate-examples: --radius 2.6 gave exit $code, expected 1 (violated)" >&2
  exit 1
fi
cp "$tmp/violated-figures/figure-leak.svg" "$tmp/figures/"

# The all-pairs plan of a 9 x 9 grid inside X' (docs/commands.md, "plan").
python3 -c "xs=[-7.5+15*i/8 for i in range(9)]; print('x,y'); [print(f'{x},{y}') for x in xs for y in xs]" > "$tmp/grid.csv"
"$bin" certify --model "$model" --scenario corridor --quiet --json "$tmp/cert.json"
"$bin" plan --certificate "$tmp/cert.json" --starts "$tmp/grid.csv" --goals "$tmp/grid.csv" --skip-outside \
  --svg-max-trajectories 80 --json "$tmp/plan.json" --svg "$tmp/figures/plan-all-pairs.svg" 2> "$tmp/plan.log" ||
  { cat "$tmp/plan.log" >&2; exit 1; }  # (its log names the 37 grid points outside X')

# Replace the folder only now: a failed step above leaves examples/figures as it was.
rm -rf examples/figures
cp -r "$tmp/figures" examples/figures
echo "regenerated examples/ with $bin"
