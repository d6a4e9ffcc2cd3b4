#!/usr/bin/env bash
# Issue 19, item 2, the inference-time candidates for the generator's jitter and weak emotion
# contrast, one at a time on a trained generator (no training): the guidance scale, the seam
# cross-fade and the noise seed. Each variant generates every held-out clip of the tiny
# synthetic corpus with its own emotion and speaker; `socialhumanoid eval` scores them all
# against the ground truth (BC and BC against mismatched speech, diversity, emotion match,
# wrist speed), beside the tokenizer's own reconstruction of the ground truth.
#
#   experiments/affect-generation/inference-sweep.sh [WORK_DIR]   (default: out/affect-sweep)
#
# MODEL (default models/demo) is the generator; VARIANTS overrides the list below, each
# "name|generate options[|generator run]" (the run defaults to MODEL; the RVQ reconstruction
# row uses MODEL's tokenizer).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/affect-sweep}"
model="${MODEL:-$root/models/demo}"
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work"
[ -f "$work/corpus/synthetic.json" ] || "$bin" data synth --out "$work/corpus" --profile tiny --seed 1 > /dev/null
source "$root/experiments/common.sh"  # emotion_of

if [ -z "${VARIANTS:-}" ]; then
  VARIANTS="cfg 1.8 (default)|--cfg 1.8
cfg 1.0 (no guidance)|--cfg 1.0
cfg 3.0|--cfg 3.0
no seam cross-fade|--seam-blend 0
noise seed 7|--seed 7"
fi
mapfile -t ids < <(awk -F, '$2 == "test" { print $1 }' "$work/corpus/train_test_split.csv")
preds=()
while IFS='|' read -r name opts run; do
  run="${run:-$model}"
  dir="$work/pred/$name"
  preds+=(--pred "$dir")
  [ -f "$dir/done" ] && continue
  nfe=1
  [[ "$opts" =~ --nfe\ ([0-9]+) ]] && nfe="${BASH_REMATCH[1]}"
  # shellcheck disable=SC2086  # opts is a list of options
  generate_clips "$dir" "$name" "$nfe" "$run" "$work/corpus" own $opts
  touch "$dir/done"
done <<< "$VARIANTS"
# The tokenizer alone: each held-out ground-truth clip encoded and decoded by the model's RVQ-VAE,
# so what the generator cannot do is told apart from what its latent space cannot hold.
rec="$work/pred/RVQ reconstruction"
preds+=(--pred "$rec")
if [ ! -f "$rec/done" ]; then
  mkdir -p "$rec"
  echo '{"name": "RVQ reconstruction of the ground truth", "nfe": "-"}' > "$rec/meta.json"
  for id in "${ids[@]}"; do
    "$bin" rvq encode --ckpt "$model/rvq.pt" --motion "$work/corpus/smplxflame_30/$id.npz" --out "$rec/$id.tokens.npz" > /dev/null
    "$bin" rvq decode --ckpt "$model/rvq.pt" --tokens "$rec/$id.tokens.npz" --out "$rec/$id.npz" > /dev/null
    rm "$rec/$id.tokens.npz"
  done
  touch "$rec/done"
fi
"$bin" eval --data "$work/corpus" --split test --emotion-train-split train "${preds[@]}" --report "$work/eval.json"
