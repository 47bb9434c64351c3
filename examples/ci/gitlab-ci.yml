# diffeocert safety gate for GitLab CI. Copy into .gitlab-ci.yml of the repository
# that trains the planner. It assumes diffeocert's sources in ./diffeocert (a git
# submodule), the trained model in models/planner.safetensors and the property
# file in planner.property.yaml: change the variables below.
#
# The job fails when the model is violated, and when it is inconclusive unless
# ALLOW_INCONCLUSIVE is "1". report.html is kept as an artifact (exposed in merge
# requests), junit.xml feeds GitLab's test report, and the Markdown summary is
# printed in the job log (GitLab has no job summary page).
variables:
  GIT_SUBMODULE_STRATEGY: recursive
  DIFFEOCERT_DIR: diffeocert
  MODEL: models/planner.safetensors
  PROPERTY: planner.property.yaml
  ALLOW_INCONCLUSIVE: "0"

diffeocert:
  stage: test
  # Debian's packages are the ones diffeocert is built and tested with. To skip
  # the build, use the image of diffeocert's Dockerfile instead:
  #   image: registry.example.com/<group>/diffeocert:0.1.0   (and drop the build lines)
  image: debian:bookworm
  cache:
    key: diffeocert-build
    paths:
      - diffeocert/build/
  script:
    - bash "$DIFFEOCERT_DIR/scripts/install-deps.sh"
    - cmake -S "$DIFFEOCERT_DIR" -B "$DIFFEOCERT_DIR/build" -DCMAKE_BUILD_TYPE=Release
        -DDIFFEOCERT_BUILD_TESTS=OFF -DDIFFEOCERT_BUILD_BENCH=OFF -DDIFFEOCERT_BUILD_PYTHON=OFF
    - cmake --build "$DIFFEOCERT_DIR/build" -j"$(nproc)" --target diffeocert
    - gate_flags=""
    - if [ "$ALLOW_INCONCLUSIVE" = "1" ]; then gate_flags="--allow-inconclusive"; fi
    - code=0
    - bash "$DIFFEOCERT_DIR/examples/ci-gate.sh" $gate_flags --out diffeocert-reports
        "$MODEL" "$PROPERTY" "$DIFFEOCERT_DIR/build/cli/diffeocert" || code=$?
    - echo -e "\e[0Ksection_start:$(date +%s):summary\r\e[0KSafety certificate (Markdown summary)"
    - cat diffeocert-reports/summary.md || true
    - echo -e "\e[0Ksection_end:$(date +%s):summary\r\e[0K"
    - exit $code
  artifacts:
    when: always
    expose_as: diffeocert report
    paths:
      - diffeocert-reports/report.html
      - diffeocert-reports/certificate.json
      - diffeocert-reports/figures/
    reports:
      junit: diffeocert-reports/junit.xml
