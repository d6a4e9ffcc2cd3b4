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
