#!/usr/bin/env bash
# Installs diffeocert's build and test dependencies from Debian packages.
# Safe to run repeatedly: it only calls apt-get when a package is missing.
#   --no-test-tools   skip what only the tests need (Chromium for the report's
#                     screenshot test, python3-yaml for the CI-kit test); the
#                     Dockerfile uses this.
#   --ci              also the tools of the CI gates (clang-14 with its sanitizer
#                     and libFuzzer runtimes, clang-tidy, clang-format, git).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev coinor-libipopt-dev libnlopt-cxx-dev libcgal-dev libgmp-dev libmpfr-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev libtbb-dev
  libboost-dev libmatio-dev nettle-dev libyaml-cpp-dev libpng-dev zlib1g-dev
  python3-dev python3-numpy pybind11-dev
)
test_tools=1
for arg in "$@"; do
  case "$arg" in
    --no-test-tools) test_tools=0 ;;
    --ci) packages+=(clang-14 libclang-rt-14-dev clang-tidy-14 clang-format-14 git) ;;
    *) echo "install-deps: unknown option $arg (known: --no-test-tools, --ci)" >&2; exit 64 ;;
  esac
done
if [ "$test_tools" = 1 ]; then
  packages+=(chromium python3-yaml)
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
