#!/usr/bin/env bash
# The training sweep behind the shipped corridor model: trains every setting of
# models/corridor.sweep.json (2,000 epochs each, about 5-10 minutes per setting on
# 2 cores), evaluates each model as `diffeocert evaluate` does (certified coverage,
# certified local constants and velocity bound, path quality over 780 pairs), and
# writes out/sweep/{sweep.md, sweep.csv, pareto.svg}. It then copies the plot to
# docs/corridor-pareto.svg and puts the table into docs/training.md between the
# "sweep-table" markers. A setting whose model and report already exist in
# out/sweep with the same configuration is not retrained (an interrupted sweep
# continues). Pick a model for your robot from the table: out/sweep/<name>.safetensors.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/sweep}
if [[ ! -x build/cli/diffeocert ]]; then
  bash scripts/install-deps.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build build -j"$(nproc)" --target diffeocert
fi
"${DIFFEOCERT:-./build/cli/diffeocert}" train --sweep models/corridor.sweep.json --scenario corridor --out "$out"

cp "$out/pareto.svg" docs/corridor-pareto.svg
begin='<!-- sweep-table:begin (written by scripts/sweep-corridor.sh) -->'
end='<!-- sweep-table:end -->'
page=docs/training.md
grep -qxF "$begin" "$page" && grep -qxF "$end" "$page" || {
  echo "$page: no sweep-table markers; the table is in $out/sweep.md" >&2
  exit 0
}
tmp=$(mktemp)
awk -v b="$begin" -v e="$end" -v table="$out/sweep.md" '
  $0 == b { print; while ((getline line < table) > 0) print line; skip = 1; next }
  $0 == e { skip = 0 }
  !skip { print }' "$page" > "$tmp"
cat "$tmp" > "$page"
rm -f "$tmp"
echo "wrote $out/sweep.md, docs/corridor-pareto.svg and the sweep table of $page"
