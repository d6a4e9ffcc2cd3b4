# Sourced by the experiment scripts: what more than one of them needs.

# BEAT2 sentence id -> emotion name (the ranges of datasets::emotion_sentences).
emotion_of() {
  local n="$1"
  if   ((n <= 64));  then echo neutral
  elif ((n <= 72));  then echo happiness
  elif ((n <= 80));  then echo anger
  elif ((n <= 86));  then echo sadness
  elif ((n <= 94));  then echo contempt
  elif ((n <= 102)); then echo surprise
  elif ((n <= 110)); then echo fear
  elif ((n <= 118)); then echo disgust
  else echo enthusiasm; fi
}

# generate_clips DIR NAME NFE MODEL CORPUS WANT [generate options...]: every clip of the array
# `ids` (BEAT2 names S_name_0_a_a) generated from CORPUS's speech by MODEL into DIR, with the
# clip's own emotion (WANT = own) or WANT, the clip's speaker and body shape; DIR/meta.json names
# the folder for `eval`. Needs `bin` (the socialhumanoid front door).
generate_clips() {
  local dir="$1" name="$2" nfe="$3" model="$4" corpus="$5" want="$6" id speaker sentence emotion
  shift 6
  mkdir -p "$dir"
  echo "{\"name\": \"$name\", \"nfe\": $nfe}" > "$dir/meta.json"
  for id in "${ids[@]}"; do
    IFS=_ read -r speaker _ _ sentence _ <<< "$id"
    emotion="$want"
    [ "$want" = own ] && emotion="$(emotion_of "$sentence")"
    "$bin" generate --model "$model" --audio "$corpus/wave16k/$id.wav" --emotion "$emotion" --speaker "$speaker" \
      --betas-from "$corpus/smplxflame_30/$id.npz" --out "$dir/$id.npz" --report "$dir/$id.json" "$@" > /dev/null
  done
}
