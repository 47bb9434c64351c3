# GitHub Actions: certify a model as a matrix of shards, then merge.
# Copy to .github/workflows/certify-sharded.yml. Each shard proves its share
# of the boundary edges (`certify --shard K/N`); the merge job checks that the
# parts cover the whole (same model, safe set, centre, radius; disjoint shards,
# none missing) and writes the certificate a single run would give. The merge
# step's exit code is the verdict (0 certified, 1 violated, 2 inconclusive).
name: certify-sharded
on: [push, workflow_dispatch]

env:
  SHARDS: 4
  CERTIFY_ARGS: --model models/corridor.safetensors --scenario corridor --radius max

jobs:
  build:
    runs-on: ubuntu-latest
    container: debian:bookworm
    steps:
      - uses: actions/checkout@v4
      - run: bash scripts/install-deps.sh
      - run: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDIFFEOCERT_NATIVE=OFF -DDIFFEOCERT_BUILD_TESTS=OFF && cmake --build build -j4 --target diffeocert
      - uses: actions/upload-artifact@v4
        with: {name: diffeocert, path: build/cli/diffeocert}

  shard:
    needs: build
    runs-on: ubuntu-latest
    container: debian:bookworm
    strategy:
      fail-fast: true
      matrix:
        shard: [1, 2, 3, 4]   # 1..SHARDS
    steps:
      - uses: actions/checkout@v4
      - run: bash scripts/install-deps.sh   # the binary's shared libraries
      - uses: actions/download-artifact@v4
        with: {name: diffeocert, path: bin}
      - run: chmod +x bin/diffeocert && bin/diffeocert certify $CERTIFY_ARGS --shard ${{ matrix.shard }}/$SHARDS --json part-${{ matrix.shard }}.json
      - uses: actions/upload-artifact@v4
        with: {name: "part-${{ matrix.shard }}", path: "part-${{ matrix.shard }}.json"}

  merge:
    needs: shard
    runs-on: ubuntu-latest
    container: debian:bookworm
    steps:
      - uses: actions/checkout@v4
      - run: bash scripts/install-deps.sh
      - uses: actions/download-artifact@v4
        with: {name: diffeocert, path: bin}
      - uses: actions/download-artifact@v4
        with: {pattern: "part-*", merge-multiple: true, path: parts}
      - run: chmod +x bin/diffeocert && bin/diffeocert merge parts/part-*.json --json certificate.json --markdown "$GITHUB_STEP_SUMMARY"
      - uses: actions/upload-artifact@v4
        if: always()
        with: {name: certificate, path: certificate.json}
