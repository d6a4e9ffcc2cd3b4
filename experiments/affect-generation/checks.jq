# Issue 19's "Must show" from run.sh's eval.json (methods: the ground truth, "own", then "all
# <emotion>" for the 8 emotions), the real-speech eval ($real) and the continuity reports of the
# own-emotion clips ($seams). One line per check: PASS or FAIL, the numbers, the bar.
def pct: . * 1000 | round / 10;
def r3: . * 1000 | round / 1000;
def mark(ok): if ok then "PASS" else "FAIL" end;
# Frame-weighted mean wrist speed per asked emotion of a method's clips.
def wrist_by_emotion:
  [.per_clip[] | select(.emotion_asked != null)] | group_by(.emotion_asked)
  | map({key: .[0].emotion_asked,
         value: ((map(.wrist_speed_m_s * .frames) | add) / (map(.frames) | add))}) | from_entries;
def ratio: [.[]] | (max / min);

.metrics.methods as $m
| ($m[0]) as $gt
| ($m[] | select(.name == "own")) as $own
| ($gt | wrist_by_emotion) as $gw
| ($own | wrist_by_emotion) as $ow
| [
    "\(mark($own.emotion_match >= 0.85)) emotion match \($own.emotion_match | pct) % (ground truth \($gt.emotion_match | pct) %; bar 85 %)",
    "\(mark((($own.wrist_speed_m_s / $gt.wrist_speed_m_s) - 1 | fabs) <= 0.15)) wrist speed \($own.wrist_speed_m_s | r3) m/s against the ground truth's \($gt.wrist_speed_m_s | r3) (\((($own.wrist_speed_m_s / $gt.wrist_speed_m_s) - 1) | pct) %; bar 15 %)",
    ($gw | keys[] as $e
      | "\(mark((($ow[$e] / $gw[$e]) - 1 | fabs) <= 0.15))   \($e): \($ow[$e] | r3) against \($gw[$e] | r3) m/s (\((($ow[$e] / $gw[$e]) - 1) | pct) %)"),
    "\(mark(($ow | ratio) >= 0.75 * ($gw | ratio))) fastest / slowest emotion \($ow | ratio | r3)x against the ground truth's \($gw | ratio | r3)x (bar 75 %: \(0.75 * ($gw | ratio) | r3)x)",
    "\(mark((($own.bc - $gt.bc) | fabs) <= 0.03)) BC \($own.bc | r3) against the ground truth's \($gt.bc | r3) (bar 0.03)",
    "\(mark($own.bc - $own.bc_mismatched_speech >= 0.05)) BC \($own.bc | r3) against other speech \($own.bc_mismatched_speech | r3): +\(($own.bc - $own.bc_mismatched_speech) | r3) (bar 0.05; ground truth +\(($gt.bc - $gt.bc_mismatched_speech) | r3))",
    "\(mark(($seams | map(.joins_above_p99) | add) == 0)) seams: \($seams | map(.joins_above_p99) | add) of \($seams | map(.joins) | add) joins above the in-window p99 (worst join over its clip's p99: \($seams | map(.worst_join_speed_m_s / .p99_other_steps_m_s) | max | r3))",
    ([$m[] | select(.name | startswith("all ")) | (.name | ltrimstr("all ")) as $e
       | {e: $e, hits: [.per_clip[] | {id, ok: (.emotion_named == $e)}]}] as $all
     | ($all | map(.hits) | add | group_by(.id) | map(map(select(.ok)) | length)) as $per_clip
     | "\(mark(($per_clip | map(select(. >= 6)) | length) == ($per_clip | length))) each test clip's speech in the 8 emotions: named as asked in \($per_clip | map(tostring) | join(", ")) of 8 (bar 6 for every clip); per emotion: \($all | map("\(.e) \(.hits | map(select(.ok)) | length)/\(.hits | length)") | join(", "))"),
    ($real[0].metrics.methods[1:][] as $r
     | "\(mark($r.bc - $r.bc_mismatched_speech >= 0.03 and $r.wrist_speed_m_s >= ([$gw[]] | min) and $r.wrist_speed_m_s <= ([$gw[]] | max))) real speech, \($r.name): wrist \($r.wrist_speed_m_s | r3) m/s (corpus range \([$gw[]] | min | r3)-\([$gw[]] | max | r3)), BC \($r.bc | r3) against other speech \($r.bc_mismatched_speech | r3): +\(($r.bc - $r.bc_mismatched_speech) | r3) (bar 0.03)")
  ]
| .[]
