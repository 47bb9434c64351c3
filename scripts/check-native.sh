#!/usr/bin/env bash
# Does a native build (-DDIFFEOCERT_NATIVE=ON: -march=native, see
# CMakeLists.txt) give the portable build's certificates, byte for byte?
# Builds `diffeocert` both ways (build/ and build-native/ unless given),
# certifies the shipped models and the four test vectors on the corridor with
# --reproducible, and compares the JSON. Also lists any fused multiply-add
# the compiler emitted outside an explicit std::fma's (it must emit none).
#   bash scripts/check-native.sh [PORTABLE_BUILD_DIR] [NATIVE_BUILD_DIR]
# Off CI (a second full build): run it when build flags or the compiler change.
set -euo pipefail
cd "$(dirname "$0")/.."
portable=${1:-build}
native=${2:-build-native}
shared=${DIFFEOCERT_SHARED_DIR:-../shared}
cmake -S . -B "$portable" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake -S . -B "$native" -DCMAKE_BUILD_TYPE=Release -DDIFFEOCERT_NATIVE=ON > /dev/null
cmake --build "$portable" -j"$(nproc)" --target diffeocert
cmake --build "$native" -j"$(nproc)" --target diffeocert
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
for model in models/corridor.safetensors models/corridor-high-coverage.safetensors \
             "$shared"/testvectors/tv_small.safetensors "$shared"/testvectors/tv_uneven.safetensors \
             "$shared"/testvectors/tv_lognu.safetensors; do
  for b in portable native; do
    dir=$portable; [ "$b" = native ] && dir=$native
    set +e
    "$dir/cli/diffeocert" certify --model "$model" --scenario corridor --reproducible --quiet --json "$tmp/$b.json"
    echo $? > "$tmp/$b.code"
    set -e
  done
  # The source revision is the one field allowed to differ (a -dirty tree builds twice).
  if cmp -s "$tmp/portable.code" "$tmp/native.code" &&
     diff <(grep -v '"revision"' "$tmp/portable.json") <(grep -v '"revision"' "$tmp/native.json") > "$tmp/diff"; then
    echo "check-native: $(basename "$model"): identical (exit $(cat "$tmp/native.code"))"
  else
    echo "check-native: $(basename "$model"): DIFFERENT ($(wc -l < "$tmp/diff") diff lines; first:)" >&2
    head -6 "$tmp/diff" >&2
    status=1
  fi
done
# Fused multiply-adds the compiler formed itself (GCC 12's vectorizer does,
# despite -ffp-contract=off, when FMA instructions are available): none may
# appear outside the functions that call std::fma on purpose.
fused=$(find "$native" -name '*.o' -path '*diffeocert_*' -print0 |
        xargs -0 -n1 sh -c 'objdump -dC "$0" | awk -v o="$0" "/^[0-9a-f]+ <.*>:\$/{f=\$0} /vf(n)?m(add|sub)/{print o\": \"f}"' | sort -u)
if [ -n "$fused" ]; then
  echo "check-native: fused multiply-adds in the native build (each must be an explicit std::fma):" >&2
  echo "$fused" | cut -c1-200 >&2
fi
exit $status
