#!/usr/bin/env bash
# The safety gate as a CI job step: certify MODEL against the property file,
# publish the reports, and fail the job unless the model is certified.
#
#   examples/ci-gate.sh [--out DIR] [--allow-inconclusive] MODEL PROPERTY [BINARY] [-- CERTIFY-FLAGS...]
#
#   MODEL     the trained model (.safetensors)
#   PROPERTY  the property file (.yaml / .json): safe set, centre, radius, gates
#   BINARY    the diffeocert binary (default: diffeocert on PATH, else ./build/cli/diffeocert)
#   --out DIR the reports' folder, emptied first so no report of an earlier run survives
#             (default: diffeocert-reports/<model file name without .safetensors>)
#   --allow-inconclusive  pass the job when the verdict is inconclusive (with a warning)
#   after --   extra flags for `diffeocert certify` (e.g. --radius 2.4 --threads 2)
#
# Writes DIR/certificate.json, report.html, junit.xml, summary.md, figures/*.svg and
# certify.log. Appends summary.md to $GITHUB_STEP_SUMMARY when that is set.
# Exit codes: 0 certified (or inconclusive when allowed), 1 violated, 2 inconclusive,
# 64-70 bad usage or input (see docs/commands.md, "Exit codes"); the summary says which.
set -uo pipefail

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 64; }

out="" allow_inconclusive=0 positional=() extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) [ $# -ge 2 ] || usage; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    --allow-inconclusive) allow_inconclusive=1; shift ;;
    -h|--help) usage ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "ci-gate: unknown option $1" >&2; usage ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#positional[@]} -ge 2 ] && [ ${#positional[@]} -le 3 ] || usage
model=${positional[0]}
property=${positional[1]}
binary=${positional[2]:-}
if [ -z "$binary" ]; then
  binary=$(command -v diffeocert || true)
  [ -n "$binary" ] || binary=./build/cli/diffeocert
fi
if [ -z "$out" ]; then
  name=$(basename "$model")
  out="diffeocert-reports/${name%.safetensors}"
fi
case "$out" in ""|"/"|"."|"..") echo "ci-gate: refusing to empty '$out'" >&2; exit 64 ;; esac

# A fresh folder: a failed run must not leave the previous run's VIOLATED (or CERTIFIED) behind.
rm -rf -- "$out"
mkdir -p -- "$out/figures" || exit 73

publish() {
  if [ -n "${GITHUB_STEP_SUMMARY:-}" ] && [ -f "$out/summary.md" ]; then
    cat "$out/summary.md" >> "$GITHUB_STEP_SUMMARY"
  fi
}

if [ ! -x "$binary" ]; then
  echo "ci-gate: diffeocert binary '$binary' not found or not executable" >&2
  printf '## diffeocert: ERROR for %s\n\nThe gate did not run: binary `%s` not found.\n' "$model" "$binary" > "$out/summary.md"
  publish
  exit 66
fi

"$binary" certify --model "$model" --property "$property" \
  --json "$out/certificate.json" --html "$out/report.html" --junit "$out/junit.xml" \
  --markdown "$out/summary.md" --figures "$out/figures" "${extra[@]}" 2> "$out/certify.log"
code=$?
cat "$out/certify.log" >&2

if [ "$code" -ge 3 ]; then
  # No certificate: say why in the summary instead of leaving none (or an old one).
  {
    printf '## diffeocert: ERROR (exit %s) for %s\n\n' "$code" "$model"
    printf 'The gate could not run on property `%s`:\n\n```\n' "$property"
    tail -n 5 "$out/certify.log"
    printf '```\n\nExit codes: 64 bad usage, 65 bad input data, 66 missing input, 70 internal error.\n'
  } > "$out/summary.md"
fi
publish

case $code in
  0) echo "ci-gate: CERTIFIED: $model (reports in $out)" ;;
  1) echo "ci-gate: VIOLATED: $model - see the witness in $out/report.html" ;;
  2)
    if [ "$allow_inconclusive" = 1 ]; then
      echo "ci-gate: warning: INCONCLUSIVE: $model - allowed by --allow-inconclusive"
      exit 0
    fi
    echo "ci-gate: INCONCLUSIVE: $model - not proved; failing (pass --allow-inconclusive to accept)" ;;
  *) echo "ci-gate: input error (exit $code) - see $out/certify.log" ;;
esac
exit "$code"
