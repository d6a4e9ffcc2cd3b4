#!/usr/bin/env bash
# Issue 19: the generator on real human speech, the three BEAT2 wavs of ../shared/data/beat2-sample
# (speaker 2, sentences 1-3: neutral). Each wav is generated with its own emotion and with anger and
# sadness, and `socialhumanoid eval` scores the motion: wrist speed (neither frozen nor jittery
# against the corpus' per-emotion range) and BC against its own speech beside BC against the next
# clip's speech (synchrony). Only 2_scott_0_1_1 has captured motion; it stands in as the ground
# truth of all three clips, so the table's ground-truth row is not a measurement (its BC pairs one
# motion with three speeches) - the rows of the generated motion are.
#
#   experiments/affect-generation/real-speech.sh [WORK_DIR]   (default: out/affect-real-speech)
#
# MODEL (default models/demo) is the generator; SHARED the shared data folder (default ../shared);
# GENERATE_OPTS adds generate options.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/affect-real-speech}"
model="${MODEL:-$root/models/demo}"
sample="${SHARED:-$root/../shared}/data/beat2-sample"
export OMP_WAIT_POLICY=PASSIVE
ids=(2_scott_0_1_1 2_scott_0_2_2 2_scott_0_3_3)
mkdir -p "$work/data/smplxflame_30" "$work/data/wave16k"
echo "id,type" > "$work/data/train_test_split.csv"
for id in "${ids[@]}"; do
  cp "$sample/2_scott_0_1_1.npz" "$work/data/smplxflame_30/$id.npz"
  cp "$sample/$id.wav" "$work/data/wave16k/$id.wav"
  echo "$id,test" >> "$work/data/train_test_split.csv"
done
preds=()
for emotion in neutral anger sadness; do
  dir="$work/pred/$emotion"
  mkdir -p "$dir"
  echo "{\"name\": \"generated, $emotion\", \"nfe\": 1}" > "$dir/meta.json"
  for id in "${ids[@]}"; do
    "$bin" generate --model "$model" --audio "$sample/$id.wav" --emotion "$emotion" --speaker 2 \
      --out "$dir/$id.npz" --report "$dir/$id.json" ${GENERATE_OPTS:-} > /dev/null
  done
  preds+=(--pred "$dir")
done
"$bin" eval --data "$work/data" --split test --no-emotion "${preds[@]}" --report "$work/eval.json"
