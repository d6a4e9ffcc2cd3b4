#!/usr/bin/env python3
"""Small ONNX encoder / decoder pairs with SONIC's input layout, for tests/control/policy_test.cpp.

usage: make_tiny_policy.py OUT_DIR DEFAULT_IL SCALE_IL
  DEFAULT_IL, SCALE_IL: 29 comma-separated numbers (default pose and action scale, IsaacLab order)

SONIC's pair (lib/control/include/sh/control/policy.h): encoder 1 x 1762 -> 64-d token, decoder
1 x 994 (token first) -> 29 actions in IsaacLab order. Every pair is a folder in the Hugging Face
nvidia/GEAR-SONIC layout (model_encoder.onnx, model_decoder.onnx). Writes into OUT_DIR:
  mlp/      SONIC's MLP form (Linear + SiLU hidden layers, a plain Linear last), small hidden
            sizes, random weights (seed 7): encoder 1762-48-32-64, decoder 994-64-32-32-29.
            Their weights as encoder_<i>_weight.npy (out, in) / encoder_<i>_bias.npy (out,) and
            decoder_<i>_...; and for fixed inputs (uniform in [-1, 1], seed 11) what torch gives:
            probe_encoder_in.npy (1762,), probe_token.npy (64,), probe_decoder_in.npy (994,),
            probe_actions.npy (29,), float32.
  select/   token[i] = enc[4 + i] (the first future frame's reference angle of IsaacLab joint i,
            i < 29; the rest 0), actions[i] = dec[i] (the token's first 29 values): the runner
            returns the reference angles, so the test can see the IsaacLab <-> hardware wiring.
  track/    as select, with token[i] = (enc[4 + i] - default[i]) / scale[i]: the action that
            commands exactly the reference (a joint-space follower without balance).
  bad/      encoder_1574.onnx (1574 -> 64: the former single-network width), encoder_32.onnx
            (1762 -> 32), decoder_28.onnx (994 -> 28), for the load checks.
  done      written last (the test's cache looks for it).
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

ENC_IN, TOKEN, DEC_IN, ACT = 1762, 64, 994, 29
JP = 4  # offset of motion_joint_positions_10frame_step5 in the encoder input


def mlp(sizes):
    """SONIC's MLP form: Linear, then SiLU after every layer but the last."""
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(torch.nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(torch.nn.SiLU())
    return torch.nn.Sequential(*layers)


def export(model, width, path, input_name, output_name):
    model.eval()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    torch.onnx.export(model, torch.zeros(1, width), path, input_names=[input_name], output_names=[output_name],
                      opset_version=11)


def export_pair(folder, encoder, decoder):
    export(encoder, ENC_IN, os.path.join(folder, "model_encoder.onnx"), "obs", "encoded_tokens")
    export(decoder, DEC_IN, os.path.join(folder, "model_decoder.onnx"), "obs", "actions")


def save_weights(folder, prefix, model):
    linears = [m for m in model if isinstance(m, torch.nn.Linear)]
    for i, lin in enumerate(linears):
        np.save(os.path.join(folder, f"{prefix}_{i}_weight.npy"), lin.weight.detach().numpy().astype(np.float32))
        np.save(os.path.join(folder, f"{prefix}_{i}_bias.npy"), lin.bias.detach().numpy().astype(np.float32))


def linear(n_in, n_out):
    lin = torch.nn.Linear(n_in, n_out)
    lin.weight.zero_()
    lin.bias.zero_()
    return lin


def main():
    out, default_il, scale_il = sys.argv[1], sys.argv[2], sys.argv[3]
    default = np.array([float(v) for v in default_il.split(",")], dtype=np.float32)
    scale = np.array([float(v) for v in scale_il.split(",")], dtype=np.float32)
    assert default.shape == (ACT,) and scale.shape == (ACT,)
    os.makedirs(out, exist_ok=True)

    # mlp/: random SiLU MLPs and what torch computes for a fixed input.
    torch.manual_seed(7)
    enc = mlp([ENC_IN, 48, 32, TOKEN])
    dec = mlp([DEC_IN, 64, 32, 32, ACT])
    folder = os.path.join(out, "mlp")
    export_pair(folder, enc, dec)
    save_weights(folder, "encoder", enc)
    save_weights(folder, "decoder", dec)
    rng = np.random.default_rng(11)
    enc_in = rng.uniform(-1, 1, ENC_IN).astype(np.float32)
    dec_in = rng.uniform(-1, 1, DEC_IN).astype(np.float32)
    with torch.no_grad():
        token = enc(torch.from_numpy(enc_in)[None])[0].numpy()
        actions = dec(torch.from_numpy(dec_in)[None])[0].numpy()
    for name, v in [("probe_encoder_in", enc_in), ("probe_token", token), ("probe_decoder_in", dec_in),
                    ("probe_actions", actions)]:
        np.save(os.path.join(folder, name + ".npy"), v.astype(np.float32))

    with torch.no_grad():
        # select/ and track/: linear selectors through the token.
        pass_token = linear(DEC_IN, ACT)
        for i in range(ACT):
            pass_token.weight[i, i] = 1.0
        sel = linear(ENC_IN, TOKEN)
        for i in range(ACT):
            sel.weight[i, JP + i] = 1.0
        export_pair(os.path.join(out, "select"), sel, pass_token)
        track = linear(ENC_IN, TOKEN)
        for i in range(ACT):
            track.weight[i, JP + i] = 1.0 / float(scale[i])
            track.bias[i] = float(-default[i] / scale[i])
        export_pair(os.path.join(out, "track"), track, pass_token)

        # bad/: wrong widths.
        bad = os.path.join(out, "bad")
        export(linear(1574, TOKEN), 1574, os.path.join(bad, "encoder_1574.onnx"), "obs", "encoded_tokens")
        export(linear(ENC_IN, 32), ENC_IN, os.path.join(bad, "encoder_32.onnx"), "obs", "encoded_tokens")
        export(linear(DEC_IN, 28), DEC_IN, os.path.join(bad, "decoder_28.onnx"), "obs", "actions")

    with open(os.path.join(out, "done"), "w") as f:
        f.write("ok\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
