#!/usr/bin/env bash
# Issue 6's measurement on the tiny synthetic corpus: tokenizer, generator, then one-step
# generation on the held-out (test) speech with each clip's own emotion and speaker, and again
# with every clip asked for anger, happiness and sadness; `socialhumanoid eval` scores them all
# against the ground truth (BC, diversity, emotion match, wrist speed).
#
#   experiments/tiny-generation/run.sh [WORK_DIR]     (default: out/tiny-generation)
#
# Steps already done (a corpus, a finished run) are kept, so the script resumes where it stopped.
# MODEL=RUN (e.g. models/demo) skips both trainings and scores that generator instead;
# PRECISION=bf16 or int8 generates in that precision (generate --precision).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/tiny-generation}"
split="${SPLIT:-test}"
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work"

[ -f "$work/corpus/synthetic.json" ] || "$bin" data synth --out "$work/corpus" --profile tiny --seed 1
model="${MODEL:-$work/gen}"
if [ -z "${MODEL:-}" ]; then
  /usr/bin/time -f "train-rvq: %e s wall, %U s user" \
    "$bin" train-rvq --data "$work/corpus" --config "$root/tools/train-rvq/configs/small.yaml" --out "$work/rvq" --quiet
  /usr/bin/time -f "train-gen: %e s wall, %U s user" \
    "$bin" train-gen --data "$work/corpus" --rvq "$work/rvq" --config "$root/tools/train-gen/configs/small.yaml" \
    --out "$work/gen" --quiet --export "$work/gen-export"
  # "$work/gen-export" (weights only) is what models/demo ships.
fi

# id,type lines of the split; the emotion and speaker come from the BEAT2 name (S_name_0_a_a).
mapfile -t ids < <(awk -F, -v s="$split" '$2 == s { print $1 }' "$work/corpus/train_test_split.csv")
source "$root/experiments/common.sh"  # emotion_of, generate_clips
generate_all() {  # folder name, emotion ("own" = each clip's own)
  generate_clips "$work/pred/$1" "$1" 1 "$model" "$work/corpus" "$2" --precision "${PRECISION:-fp32}"
}
generate_all "iMF 1-step (own emotion)" own
for e in anger happiness sadness; do generate_all "iMF 1-step, all $e" "$e"; done
"$bin" eval --data "$work/corpus" --split "$split" --emotion-train-split train \
  --pred "$work/pred/iMF 1-step (own emotion)" --pred "$work/pred/iMF 1-step, all anger" \
  --pred "$work/pred/iMF 1-step, all happiness" --pred "$work/pred/iMF 1-step, all sadness" \
  --report "$work/eval.json"
