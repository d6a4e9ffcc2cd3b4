#!/usr/bin/env python3
"""An independent numpy/scipy model of librosa's default onset pipeline (librosa >= 0.10).

Written from the description in ../shared/reference/generator-and-benchmark.md section 3.2,
not from librosa's code, so that the C++ port in lib/audio can be checked against a second
implementation that shares none of its code: scipy's window, numpy's FFT, vectorised mel
weights, and a literal greedy peak picker.

    onset_reference.py IN.f32 SR OUT_PREFIX
reads raw little-endian float32 mono samples, writes OUT_PREFIX.env.f64 (the onset strength
envelope, float64) and OUT_PREFIX.onsets.txt (detected frame indices, one per line).
"""
import sys

import numpy as np
import scipy.signal


def slaney_hz_to_mel(f):
    f = np.asarray(f, dtype=np.float64)
    lin = f / (200.0 / 3.0)
    logstep = np.log(6.4) / 27.0
    with np.errstate(divide="ignore"):
        log = 15.0 + np.log(np.maximum(f, 1e-300) / 1000.0) / logstep
    return np.where(f >= 1000.0, log, lin)


def slaney_mel_to_hz(m):
    m = np.asarray(m, dtype=np.float64)
    logstep = np.log(6.4) / 27.0
    return np.where(m >= 15.0, 1000.0 * np.exp(logstep * (m - 15.0)), m * 200.0 / 3.0)


def mel_weights(sr, n_fft, n_mels, fmin, fmax):
    bins = np.arange(n_fft // 2 + 1) * sr / n_fft
    edges = slaney_mel_to_hz(np.linspace(slaney_hz_to_mel(fmin), slaney_hz_to_mel(fmax), n_mels + 2))
    lo, mid, hi = edges[:-2, None], edges[1:-1, None], edges[2:, None]
    rising = (bins[None, :] - lo) / (mid - lo)
    falling = (hi - bins[None, :]) / (hi - mid)
    tri = np.clip(np.minimum(rising, falling), 0.0, None)
    return tri * (2.0 / (hi - lo))


def onset_envelope(y, sr, n_fft=2048, hop=512, n_mels=128):
    n_frames = 1 + len(y) // hop
    padded = np.concatenate([np.zeros(n_fft // 2), y.astype(np.float64), np.zeros(n_fft // 2)])
    idx = np.arange(n_fft)[None, :] + hop * np.arange(n_frames)[:, None]
    frames = padded[idx] * scipy.signal.get_window("hann", n_fft, fftbins=True)[None, :]
    power = np.abs(np.fft.rfft(frames, axis=1)) ** 2  # frames x bins
    mel = power @ mel_weights(sr, n_fft, n_mels, 0.0, sr / 2.0).T  # frames x mels
    db = 10.0 * np.log10(np.maximum(mel, 1e-10))
    db = np.maximum(db, db.max() - 80.0)
    rise = np.clip(db[1:] - db[:-1], 0.0, None).mean(axis=1)
    env = np.concatenate([np.zeros(1 + n_fft // (2 * hop)), rise])[:n_frames]
    return env


def pick(x, pre_max, post_max, pre_avg, post_avg, delta, wait):
    found = []
    n = 0
    while n < len(x):
        window_max = x[max(0, n - pre_max):min(len(x), n + post_max)].max()
        window_mean = x[max(0, n - pre_avg):min(len(x), n + post_avg)].mean()
        if x[n] == window_max and x[n] >= window_mean + delta:
            found.append(n)
            n += wait + 1
        else:
            n += 1
    return found


def main():
    y = np.fromfile(sys.argv[1], dtype="<f4")
    sr = int(sys.argv[2])
    env = onset_envelope(y, sr)
    env.astype("<f8").tofile(sys.argv[3] + ".env.f64")
    onsets = []
    if env.any():
        x = env - env.min()
        x = x / x.max()
        hop = 512
        onsets = pick(x, int(0.03 * sr // hop), int(0.0 * sr // hop + 1), int(0.10 * sr // hop),
                      int(0.10 * sr // hop + 1), 0.07, int(0.03 * sr // hop))
    with open(sys.argv[3] + ".onsets.txt", "w") as f:
        f.writelines(f"{i}\n" for i in onsets)


if __name__ == "__main__":
    main()
