#!/usr/bin/env bash
# The main job: build, then certify the built-in corridor example at the
# largest provable radius, through the property file the committed example
# was made with (examples/corridor.property.yaml: the corridor, the training
# goal, the min_coverage gate), so out/ holds what examples/ holds.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target diffeocert
mkdir -p out
model=models/corridor.safetensors

set +e
./build/cli/diffeocert certify --model "$model" --property examples/corridor.property.yaml \
  --json out/corridor.certificate.json --html out/corridor.report.html \
  --markdown out/corridor.summary.md --junit out/corridor.junit.xml --figures out/figures "$@"
code=$?
set -e
echo "certificate: out/corridor.certificate.json, report: out/corridor.report.html, figures: out/figures/ (exit code $code: 0 certified, 1 violated, 2 inconclusive)"
exit $code
