#!/usr/bin/env bash
# Issue 6's seam measurement: ten minutes of synthetic speech through models/demo, for four
# emotions and two seam cross-fades, with the continuity report of `generate` (the peak joint
# speed of the step onto each window's first new frame against the other steps' speeds). Then
# the same statistic on the corpus's own ground-truth motion at the same frame positions, where
# no seam exists: how often does seamless motion pass "the worst join below the p99"?
#
#   experiments/seams/run.sh [WORK_DIR]     (default: out/seams)
#
# Needs /usr/bin/python3 with numpy (Debian's python3-numpy) for the ground-truth part.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="$root/build/bin/socialhumanoid"
work="${1:-$root/out/seams}"
mkdir -p "$work"
id=1_alex_0_1_1
[ -f "$work/corpus/synthetic.json" ] ||
  "$bin" data synth --out "$work/corpus" --profile tiny --minutes 10 --clip-seconds 600 --speakers 1 --seed 4 > /dev/null

printf '%-10s %5s %10s %10s %12s %12s %12s\n' emotion blend "worst join" "mean join" "joins > p99" "other p99" "other mean"
for blend in 0 2 5; do
  for emotion in neutral anger happiness sadness; do
    r="$work/$emotion-$blend.json"
    "$bin" generate --model "$root/models/demo" --audio "$work/corpus/wave16k/$id.wav" --emotion "$emotion" \
      --speaker 1 --seam-blend "$blend" --report "$r" --out "$work/$emotion-$blend.npz" > /dev/null
    /usr/bin/python3 - "$r" "$emotion" "$blend" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))["metrics"]["continuity"]
print("%-10s %5s %10.3f %10.3f %8d/%-3d %12.3f %12.3f" % (sys.argv[2], sys.argv[3], c["worst_join_speed_m_s"],
      c["mean_join_speed_m_s"], c["joins_above_p99"], c["joins"], c["p99_other_steps_m_s"], c["mean_other_steps_m_s"]))
PY
  done
done

# Ground truth: the meter's joint speeds (stand-in body, zero shape and translation, as
# sh/generate/continuity.h) at the joins' frames (f >= hop, (f - 16) % 112 == 0), and at every
# other of the 112 phases the joins could have had.
/usr/bin/python3 - "$work/corpus/smplxflame_30/$id.npz" "$work/gt-zeroed.npz" <<'PY'
import numpy as np, sys
d = dict(np.load(sys.argv[1], allow_pickle=True))
d["trans"] = np.zeros_like(d["trans"]); d["betas"] = np.zeros_like(d["betas"])
np.savez(sys.argv[2], **d)
PY
"$bin" motion fk --motion "$work/gt-zeroed.npz" --out "$work/gt-joints.npz" > /dev/null
/usr/bin/python3 - "$work/gt-joints.npz" <<'PY'
import numpy as np, sys
j = np.load(sys.argv[1])["joints"]
speed = np.linalg.norm(np.diff(j, axis=0), axis=2).max(1) * 30.0  # speed[i]: the step onto frame i + 1
frame = np.arange(1, len(j))
def stats(phase):
    join = (frame >= 112) & ((frame - phase) % 112 == 0)
    p99 = np.percentile(speed[~join], 99)
    return speed[join].max(), speed[join].mean(), int((speed[join] > p99).sum()), int(join.sum()), p99, speed[~join].mean()
w, m, above, n, p99, mean = stats(16)
print("%-10s %5s %10.3f %10.3f %8d/%-3d %12.3f %12.3f" % ("truth", "-", w, m, above, n, p99, mean))
fails = sum(stats(p)[0] > stats(p)[4] for p in range(112))
print("ground truth: the worst of the 'joins' is above the other steps' p99 for %d of the 112 phases" % fails)
PY
