#!/usr/bin/env bash
# Retrains the shipped models with the README's commands and compares their
# weights bit for bit with the committed files (scripts/compare-weights.py:
# names, dtypes, shapes and bytes of every tensor; the metadata, which records
# the revision that trained a model, is left out). A change to the trainer that
# changes its results fails here until the models, examples/ and the README's
# numbers are re-made with it (scripts/regenerate-examples.sh).
#   bash scripts/check-shipped-models.sh [--all] [BINARY]
#     default: models/corridor.safetensors only (2,000 epochs, about 4 minutes on 2 idle cores)
#     --all:   also models/corridor-high-coverage.safetensors (4,000 epochs, about 8 more) and the
#              room with pillars, models/room-sphere-world and room-single-ball (1,500 epochs, about 3 each)
# CI runs the default (.ci/run, stage "shipped model").
set -euo pipefail
cd "$(dirname "$0")/.."
models=(corridor)
bin=build/cli/diffeocert
for arg in "$@"; do
  case "$arg" in
    --all) models+=(corridor-high-coverage room-sphere-world room-single-ball) ;;
    -*) echo "check-shipped-models: unknown option $arg (known: --all)" >&2; exit 64 ;;
    *) bin=$arg ;;
  esac
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
for m in "${models[@]}"; do
  start=$(date +%s)
  # The README's command, with the output elsewhere.
  "$bin" train --config "models/$m.train.json" --out "$tmp/$m.safetensors" --quiet
  echo "check-shipped-models: trained $m in $(( $(date +%s) - start )) s"
  python3 scripts/compare-weights.py "models/$m.safetensors" "$tmp/$m.safetensors" || {
    status=1
    echo "check-shipped-models: models/$m.safetensors is not what 'diffeocert train --config models/$m.train.json' gives;" \
      "retrain it with that command and re-make examples/ (scripts/regenerate-examples.sh) and the README's numbers" >&2
  }
done
exit $status
