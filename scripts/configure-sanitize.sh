#!/usr/bin/env bash
# Configures the clang-14 ASan + UBSan (+ libFuzzer coverage) build in $1
# (default build-sanitize), shared by scripts/sanitize.sh and scripts/fuzz.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-sanitize}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1" \
  -DDIFFEOCERT_SANITIZE=address,undefined -DDIFFEOCERT_FUZZ=ON -DDIFFEOCERT_WERROR=ON \
  -DDIFFEOCERT_BUILD_BENCH=OFF > /dev/null
