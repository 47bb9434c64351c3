# diffeocert safety gate for GitHub Actions. Copy to .github/workflows/diffeocert.yml
# in the repository that trains the planner. It assumes diffeocert's sources in
# ./diffeocert (a git submodule), the trained model in models/planner.safetensors
# and the property file in planner.property.yaml: change the env block below.
#
# The job fails when the model is violated, and when it is inconclusive unless
# ALLOW_INCONCLUSIVE is "1". The HTML report is uploaded as an artifact, the JUnit
# file published as test results, the Markdown summary written to the job summary.
name: diffeocert

on:
  push:
  pull_request:

env:
  DIFFEOCERT_DIR: diffeocert
  MODEL: models/planner.safetensors
  PROPERTY: planner.property.yaml
  ALLOW_INCONCLUSIVE: "0"

jobs:
  certify:
    runs-on: ubuntu-latest
    # Debian's packages are the ones diffeocert is built and tested with. To skip
    # the build, use the image of diffeocert's Dockerfile instead:
    #   container: ghcr.io/<your-org>/diffeocert:0.1.0   (and drop the build steps)
    container: debian:bookworm
    permissions:
      contents: read
      checks: write          # for the JUnit test report
    steps:
      - name: Install git (for checkout with submodules)
        run: apt-get update -qq && apt-get install -y -qq --no-install-recommends git ca-certificates

      - uses: actions/checkout@v4
        with:
          submodules: recursive

      - name: Install diffeocert's dependencies (Debian packages)
        run: bash "$DIFFEOCERT_DIR/scripts/install-deps.sh"

      - name: Cache the build folder
        uses: actions/cache@v4
        with:
          path: ${{ env.DIFFEOCERT_DIR }}/build
          key: diffeocert-${{ runner.os }}-${{ hashFiles(format('{0}/**/CMakeLists.txt', env.DIFFEOCERT_DIR), format('{0}/**/*.cpp', env.DIFFEOCERT_DIR), format('{0}/**/*.h', env.DIFFEOCERT_DIR)) }}
          restore-keys: diffeocert-${{ runner.os }}-

      - name: Build diffeocert
        run: |
          cmake -S "$DIFFEOCERT_DIR" -B "$DIFFEOCERT_DIR/build" -DCMAKE_BUILD_TYPE=Release \
                -DDIFFEOCERT_BUILD_TESTS=OFF -DDIFFEOCERT_BUILD_BENCH=OFF -DDIFFEOCERT_BUILD_PYTHON=OFF
          cmake --build "$DIFFEOCERT_DIR/build" -j"$(nproc)" --target diffeocert

      - name: Certify the model
        run: |
          gate_flags=""
          [ "$ALLOW_INCONCLUSIVE" = "1" ] && gate_flags="--allow-inconclusive"
          bash "$DIFFEOCERT_DIR/examples/ci-gate.sh" $gate_flags --out diffeocert-reports \
               "$MODEL" "$PROPERTY" "$DIFFEOCERT_DIR/build/cli/diffeocert"

      - name: Upload the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: diffeocert-report
          path: |
            diffeocert-reports/report.html
            diffeocert-reports/certificate.json
            diffeocert-reports/figures/
          if-no-files-found: warn

      - name: Publish the JUnit results
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: diffeocert-reports/junit.xml
          check_name: diffeocert
          require_tests: false
