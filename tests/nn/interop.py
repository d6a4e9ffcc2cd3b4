# PyTorch side of the checkpoint interop test (run by Debian's python3 with python3-torch):
# torch.load a checkpoint written by the toolkit, check its layout, and torch.save a plain dict
# back with every upper-body tensor doubled and the step bumped.
import json
import sys

import torch

src, dst = sys.argv[1], sys.argv[2]
ckpt = torch.load(src)
assert isinstance(ckpt, dict), type(ckpt)
meta = json.loads(ckpt["__meta__"])
assert meta["format"] == "socialhumanoid-rvq", meta["format"]
width = meta["config"]["model"]["width"]
w = ckpt["upper.encoder.net.0.weight"]
assert tuple(w.shape) == (width, 78, 3), w.shape
assert w.dtype == torch.float32
assert tuple(ckpt["hands.encoder.net.0.weight"].shape) == (width, 180, 3)
assert ckpt["stats.mean"].dtype == torch.float64
out = {}
for k, v in ckpt.items():
    if k != "__meta__" and k.startswith("upper.") and v.is_floating_point():
        v = v * 2
    out[k] = v
meta["step"] = meta["step"] + 1
out["__meta__"] = json.dumps(meta)
torch.save(dict(out), dst)
