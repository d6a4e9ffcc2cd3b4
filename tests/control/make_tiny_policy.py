#!/usr/bin/env python3
"""Small ONNX networks for the policy-runner tests (tests/control/policy_test.cpp).

usage: make_tiny_policy.py OUT_DIR DEFAULT_IL SCALE_IL
  DEFAULT_IL, SCALE_IL: 29 comma-separated numbers (default pose and action scale, IsaacLab order)

Writes into OUT_DIR:
  mlp.onnx      1574 -> 32 (tanh) -> 29, random weights (seed 7); its weights as
                mlp_w1.npy (32,1574) mlp_b1.npy (32,) mlp_w2.npy (29,32) mlp_b2.npy (29,) float32
  select.onnx   out[i] = obs[4 + i]: the first future frame's reference angle of IsaacLab joint i
  track.onnx    out[i] = (obs[4 + i] - default[i]) / scale[i]: the action that commands exactly
                the reference (a joint-space follower without balance)
Exit code 3 when torch or onnx is not importable (the test then skips).
"""
import os
import sys

try:
    import numpy as np
    import torch
    import onnx  # noqa: F401  (torch.onnx.export needs it)
except ImportError as e:
    print(f"missing python module: {e}", file=sys.stderr)
    sys.exit(3)

OBS, ACT = 1574, 29


def export(model, path):
    model.eval()
    torch.onnx.export(model, torch.zeros(1, OBS), path, input_names=["obs"], output_names=["actions"],
                      opset_version=11)


def main():
    out, default_il, scale_il = sys.argv[1], sys.argv[2], sys.argv[3]
    default = np.array([float(v) for v in default_il.split(",")], dtype=np.float32)
    scale = np.array([float(v) for v in scale_il.split(",")], dtype=np.float32)
    assert default.shape == (ACT,) and scale.shape == (ACT,)
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(7)
    mlp = torch.nn.Sequential(torch.nn.Linear(OBS, 32), torch.nn.Tanh(), torch.nn.Linear(32, ACT))
    export(mlp, os.path.join(out, "mlp.onnx"))
    np.save(os.path.join(out, "mlp_w1.npy"), mlp[0].weight.detach().numpy())
    np.save(os.path.join(out, "mlp_b1.npy"), mlp[0].bias.detach().numpy())
    np.save(os.path.join(out, "mlp_w2.npy"), mlp[2].weight.detach().numpy())
    np.save(os.path.join(out, "mlp_b2.npy"), mlp[2].bias.detach().numpy())
    with torch.no_grad():
        sel = torch.nn.Linear(OBS, ACT)
        sel.weight.zero_()
        sel.bias.zero_()
        for i in range(ACT):
            sel.weight[i, 4 + i] = 1.0
        export(sel, os.path.join(out, "select.onnx"))
        track = torch.nn.Linear(OBS, ACT)
        track.weight.zero_()
        for i in range(ACT):
            track.weight[i, 4 + i] = 1.0 / float(scale[i])
        track.bias.copy_(torch.from_numpy(-default / scale))
        export(track, os.path.join(out, "track.onnx"))
    print("wrote", out)


if __name__ == "__main__":
    main()
