#!/usr/bin/env bash
# Certify one model on one safe set as a Slurm job array: N shards, each
# proving its share of the boundary edges (`certify --shard K/N`), then a
# dependent job that checks the parts cover the whole and merges them into
# the certificate a single run gives (`diffeocert merge`).
#
#   bash examples/scale/slurm-array.sh [-n N] [-o DIR] [-w] [-p] -- CERTIFY_ARGS...
#
#   -n N    shards (default 4)        -o DIR  output folder (default slurm-certify)
#   -p      all-pairs planning instead: the arguments are `plan`'s (`plan --shard
#           K/N`), merged into DIR/plan.json and DIR/plan.csv
#   -w      wait for the merge job and exit with its code (the verdict: 0
#           certified, 1 violated, 2 inconclusive; 65 if the parts do not merge)
#
# e.g.  bash examples/scale/slurm-array.sh -n 8 -o out -w -- \
#         --model models/corridor.safetensors --scenario corridor --radius max
#
# DIR/part-K.json are the partial certificates, DIR/certificate.json the merged
# one, DIR/*.log the jobs' output. The diffeocert binary is $DIFFEOCERT
# (default: `diffeocert` on PATH); the folder must be visible to every node
# (a shared file system), as must the model and safe-set files.
set -euo pipefail
shards=4
out=slurm-certify
wait=0
command=certify
while getopts "n:o:wp" opt; do
  case $opt in
    n) shards=$OPTARG ;;
    o) out=$OPTARG ;;
    w) wait=1 ;;
    p) command=plan ;;
    *) echo "usage: $0 [-n N] [-o DIR] [-w] [-p] -- CERTIFY_ARGS..." >&2; exit 64 ;;
  esac
done
shift $((OPTIND - 1))
[ "${1:-}" = "--" ] && shift
[ $# -gt 0 ] || { echo "slurm-array: no certify arguments (e.g. -- --model M --scenario corridor)" >&2; exit 64; }
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "slurm-array: -n must be a positive integer" >&2; exit 64; }
bin=${DIFFEOCERT:-diffeocert}
mkdir -p "$out"
out=$(cd "$out" && pwd)
args=$(printf '%q ' "$@")

# One array task per shard; a failed task fails the dependency (afterok).
array=$(sbatch --parsable --job-name=diffeocert-shard --array="1-$shards" \
  --output="$out/shard-%a.log" --chdir="$PWD" \
  --wrap="$(printf '%q' "$bin") $command $args --shard \$SLURM_ARRAY_TASK_ID/$shards --json $(printf '%q' "$out")/part-\$SLURM_ARRAY_TASK_ID.json")
parts=""
for k in $(seq 1 "$shards"); do parts+=" $(printf '%q' "$out/part-$k.json")"; done
merge_args=(--parsable --job-name=diffeocert-merge --dependency="afterok:$array" --kill-on-invalid-dep=yes
  --output="$out/merge.log" --chdir="$PWD")
[ "$wait" = 1 ] && merge_args+=(--wait)
echo "slurm-array: shards job $array (1-$shards), merge job after it; output in $out" >&2
set +e
outputs="--json $(printf '%q' "$out")/certificate.json"
[ "$command" = plan ] && outputs="--json $(printf '%q' "$out")/plan.json --csv $(printf '%q' "$out")/plan.csv"
merge=$(sbatch "${merge_args[@]}" --wrap="$(printf '%q' "$bin") merge$parts $outputs")
code=$?
set -e
echo "$merge"
if [ "$wait" = 1 ]; then
  # sbatch --wait returns the job's exit code: the merged verdict.
  cat "$out/merge.log" >&2 || true
  exit $code
fi
