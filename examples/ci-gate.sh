#!/usr/bin/env bash
# The safety gate in a CI job, after training: certify the trained model for
# the radius the planner will use, fail the job unless it is certified, and
# publish the reports. Exit codes: 0 certified, 1 violated, 2 inconclusive,
# 64-70 bad input (see README).
set -u
MODEL=${1:-models/corridor.safetensors}
RADIUS=${2:-2.4}
mkdir -p reports-out
./build/cli/diffeocert certify --model "$MODEL" --scenario corridor --radius "$RADIUS" \
  --json reports-out/certificate.json --html reports-out/report.html \
  --junit reports-out/junit.xml --markdown reports-out/summary.md
code=$?
# GitHub Actions shows this on the run page; other CIs read junit.xml.
[ -n "${GITHUB_STEP_SUMMARY:-}" ] && cat reports-out/summary.md >> "$GITHUB_STEP_SUMMARY"
case $code in
  0) echo "gate: certified" ;;
  1) echo "gate: VIOLATED - see the witness in reports-out/report.html" ;;
  2) echo "gate: inconclusive - not proved; treat as a failure" ;;
  *) echo "gate: input error ($code)" ;;
esac
exit $code
