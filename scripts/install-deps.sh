#!/usr/bin/env bash
# Installs diffeocert's build and test dependencies from Debian packages.
# Safe to run repeatedly: it only calls apt-get when a package is missing.
# With --ci also the tools of the CI gates (clang-14 with its sanitizer and
# libFuzzer runtimes, clang-tidy, clang-format, git).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev coinor-libipopt-dev libnlopt-cxx-dev libcgal-dev libgmp-dev libmpfr-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev libtbb-dev
  libboost-dev libmatio-dev libssl-dev
)
if [ "${1:-}" = "--ci" ]; then
  packages+=(clang-14 libclang-rt-14-dev clang-tidy-14 clang-format-14 git)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
