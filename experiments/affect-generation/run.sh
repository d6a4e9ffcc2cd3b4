#!/usr/bin/env bash
# Issue 19's recipe: the tokenizer and the generator that models/demo ships, trained on the tiny
# synthetic corpus, then every measurement of the issue's "Must show" on the held-out test clips.
#
#   experiments/affect-generation/run.sh [WORK_DIR]     (default: out/affect-generation)
#
# Steps:
#   1. the corpus: `data synth --profile tiny --seed 1` (120 clips, 15 minutes);
#   2. the tokenizer: tools/train-rvq/configs/small.yaml (4000 steps), with s_vq = SVQ;
#   3. the generator: tools/train-gen/configs/small.yaml with STEPS steps (the learning rate drops
#      at 3/4 of them), exported (weights only: what models/demo ships);
#   4. each test clip generated with its own emotion and speaker, and again with each of the 8
#      emotions; `eval` scores them against the ground truth (BC against the clip's own speech and
#      against the next clip's, diversity, wrist speed, the motion-only emotion classifier trained
#      on the train split); `generate`'s continuity report gives every seam against the in-window
#      p99 of the joint speeds;
#   5. the real BEAT2 speech of ../shared/data/beat2-sample (real-speech.sh);
#   6. the first test clip's speech in the 8 emotions as a labelled 4x2 video (render --grid);
#   7. the checks, printed one per line.
# A finished step is kept, so the script resumes where it stopped (an interrupted training
# resumes from its last checkpoint). SVQ (default 2), STEPS (default 6000) and THREADS (default
# 2) set the recipe, GEN_OPTS adds train-gen options (e.g. "--set model.audio_input=wav") and
# GENERATE_OPTS generate options (also for the real speech);
# INSTALL=1 copies the exported generator and its training logs into models/demo.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/affect-generation}"
svq="${SVQ:-2}"
steps="${STEPS:-6000}"
threads="${THREADS:-2}"
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work"
source "$here/../common.sh"  # emotion_of, generate_clips
emotions=(neutral happiness anger sadness contempt surprise fear disgust)

echo "== 1. corpus"
[ -f "$work/corpus/synthetic.json" ] || "$bin" data synth --out "$work/corpus" --profile tiny --seed 1 > /dev/null

echo "== 2. tokenizer (s_vq $svq)"
if [ ! -f "$work/rvq.done" ]; then
  /usr/bin/time -f "train-rvq: %e s wall" -a -o "$work/times.txt" \
    "$bin" train-rvq --data "$work/corpus" --config "$root/tools/train-rvq/configs/small.yaml" \
    --set "model.latent_scale=$svq" --out "$work/rvq" --quiet
  touch "$work/rvq.done"
fi

echo "== 3. generator ($steps steps, $threads threads)"
if [ ! -f "$work/gen.done" ]; then
  /usr/bin/time -f "train-gen: %e s wall" -a -o "$work/times.txt" \
    "$bin" train-gen --data "$work/corpus" --rvq "$work/rvq" --config "$root/tools/train-gen/configs/small.yaml" \
    --set "train.max_steps=$steps" --set "train.milestones=[$((steps * 3 / 4))]" --threads "$threads" \
    --out "$work/gen" --quiet --export "$work/gen-export" ${GEN_OPTS:-}
  touch "$work/gen.done"
fi
cat "$work/times.txt"
model="$work/gen-export"

echo "== 4. the test clips, own emotion and each of the 8"
mapfile -t ids < <(awk -F, '$2 == "test" { print $1 }' "$work/corpus/train_test_split.csv")
generate_all() {  # folder name, emotion ("own": each clip's own)
  local dir="$work/pred/$1"
  [ -f "$dir/done" ] && return 0
  # shellcheck disable=SC2086  # GENERATE_OPTS is a list of options
  generate_clips "$dir" "$1" 1 "$model" "$work/corpus" "$2" ${GENERATE_OPTS:-}
  touch "$dir/done"
}
generate_all own own
preds=(--pred "$work/pred/own")
for e in "${emotions[@]}"; do
  generate_all "all $e" "$e"
  preds+=(--pred "$work/pred/all $e")
done
[ -f "$work/eval.json" ] || "$bin" eval --data "$work/corpus" --split test --emotion-train-split train "${preds[@]}" \
  --report "$work/eval.json" > "$work/eval.txt"
cat "$work/eval.txt"

echo "== 5. real speech"
[ -f "$work/real/eval.json" ] || MODEL="$model" "$here/real-speech.sh" "$work/real" > "$work/real.txt"
cat "$work/real.txt"

echo "== 6. one sentence in the 8 emotions, side by side"
first="${ids[0]}"
grid=()
for e in "${emotions[@]}"; do grid+=(--motion "$work/pred/all $e/$first.npz" --label "$e"); done
[ -f "$work/grid-8-emotions.mp4" ] || "$bin" render "${grid[@]}" --grid 4x2 --style skeleton --width 1280 --height 720 \
  --audio "$work/corpus/wave16k/$first.wav" --out "$work/grid-8-emotions.mp4" > /dev/null
"$bin" render "${grid[@]}" --grid 4x2 --style skeleton --width 1280 --height 720 --time 3 \
  --out "$work/grid-8-emotions-3s.png" > /dev/null
echo "$work/grid-8-emotions.mp4 ($first's speech), a frame at 3 s: $work/grid-8-emotions-3s.png"

echo "== 7. the checks"
jq -r -f "$here/checks.jq" --slurpfile real "$work/real/eval.json" \
  --argjson seams "$(jq -s '[.[].metrics.continuity | select(. != null)]' "$work/pred/own"/*.json)" "$work/eval.json"

if [ "${INSTALL:-0}" = 1 ]; then
  cp "$model/checkpoint.pt" "$model/rvq.pt" "$root/models/demo/"
  cp "$work/gen/scalars.csv" "$root/models/demo/training-scalars.csv"
  cp "$work/rvq/scalars.csv" "$root/models/demo/tokenizer-scalars.csv"
  (cd "$root/models/demo" && sha256sum checkpoint.pt rvq.pt)
  echo "installed into models/demo: write its README.md (the checksums above, the times, the checks)"
fi
