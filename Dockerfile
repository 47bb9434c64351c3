# diffeocert in a container: Debian bookworm with the packages of
# scripts/install-deps.sh (the script itself runs here, so the lists cannot
# drift; --no-test-tools leaves out Chromium and python3-yaml, which only the
# tests use), built portably and installed under /usr/local.
#
#   docker build -t diffeocert .
#   docker run --rm -v "$PWD:/work" -w /work diffeocert certify --model m.safetensors --property p.yaml
FROM debian:bookworm

ARG DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --no-test-tools && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh

WORKDIR /usr/src/diffeocert
COPY . .
# Portable (no -march=native: the image runs on other CPUs); no tests or benchmarks in the image.
RUN cmake -S . -B /tmp/build -DCMAKE_BUILD_TYPE=Release -DDIFFEOCERT_NATIVE=OFF \
          -DDIFFEOCERT_BUILD_TESTS=OFF -DDIFFEOCERT_BUILD_BENCH=OFF \
 && cmake --build /tmp/build -j"$(nproc)" \
 && cmake --install /tmp/build --prefix /usr/local \
 && rm -rf /tmp/build

# Run as an unprivileged user by default; CI runners that need root can pass --user.
RUN useradd --create-home --uid 10001 diffeocert
USER diffeocert
WORKDIR /work
ENTRYPOINT ["diffeocert"]
CMD ["--help"]
