#!/usr/bin/env bash
# Issue 19, item 2, the training-side candidates, one at a time: generators trained with
# tools/train-gen/configs/small.yaml on the tiny synthetic corpus and the shipped tokenizer
# (models/demo/rvq.pt, whose reconstruction of the held-out clips keeps their wrist speed and
# emotion: inference-sweep.sh), each with one change; then every run generates the held-out
# clips and `socialhumanoid eval` scores them side by side (inference-sweep.sh).
#
#   experiments/affect-generation/generator-ablation.sh [WORK_DIR]   (default: out/affect-ablation)
#
# RUNS overrides the list below, each "name|train-gen options". A finished run is kept, an
# interrupted one resumes. THREADS (default 2) per run; PARALLEL=1 trains the runs side by side.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/affect-ablation}"
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work"
[ -f "$work/corpus/synthetic.json" ] || "$bin" data synth --out "$work/corpus" --profile tiny --seed 1 > /dev/null
if [ -z "${RUNS:-}" ]; then
  RUNS="recipe|
token-difference loss 1.0|--set model.lambda_delta=1.0"
fi
train() {  # name, options
  local dir="$work/gen/$1"
  [ -f "$dir/done" ] && return 0
  # shellcheck disable=SC2086  # $2 is a list of options
  /usr/bin/time -f "$1: %e s wall" "$bin" train-gen --data "$work/corpus" --rvq "$root/models/demo/rvq.pt" \
    --config "$root/tools/train-gen/configs/small.yaml" --threads "${THREADS:-2}" --out "$dir" --quiet $2 \
    > "$dir.log" 2>&1 && touch "$dir/done"
}
mkdir -p "$work/gen"
pids=()
variants=""
while IFS='|' read -r name opts; do
  if [ "${PARALLEL:-0}" = 1 ]; then train "$name" "$opts" & pids+=($!); else train "$name" "$opts"; fi
  variants+="$name|--cfg 1.8|$work/gen/$name"$'\n'
done <<< "$RUNS"
for p in "${pids[@]}"; do wait "$p"; done
VARIANTS="${variants%$'\n'}" MODEL="$root/models/demo" "$here/inference-sweep.sh" "$work"
