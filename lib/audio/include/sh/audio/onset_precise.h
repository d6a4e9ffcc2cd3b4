// Precise onsets, for the toolkit's own use (the synthetic corpus, generator-side alignment,
// tests): librosa's detections (onset.h) with one detection per sound, each timed to the sample.
//
// Why a second mode: librosa's onset times are late by 0..2 hops (0..64 ms at 16 kHz / hop 512,
// about 25 ms on average), and with its default windows at 16 kHz (pre_max 0) one sound is often
// reported at two adjacent frames. The BC metric is defined by those times, so detect_onsets stays
// exactly librosa; this mode is for code that needs to know when a sound really starts.
//
// Method. It starts from detect_onsets' frames, so it finds what librosa finds (the same
// envelope, the same peak picking), adds what librosa's relative threshold passes over, and
// re-times, merges and vets them:
// 0. Candidates. librosa's frames, plus an energy scan: librosa normalises the envelope by the
//    clip's largest value and asks for delta 0.07 above a local mean, so a soft sound among loud
//    ones (20 dB apart) can go unreported. The scan takes the short-window rise (step 2's windows)
//    on a grid of rise_window / 2 samples; each local maximum over +-min_separation_s that reaches
//    scan_rise_db becomes a candidate frame (the envelope frame whose interval holds it).
//    scan_rise_db = +inf turns the scan off.
// 1. Search interval. Envelope frame j measures the rise of the STFT window that ends at sample
//    e_j = (j - n_fft / (2 hop)) hop + n_fft / 2 (= j hop for the defaults); a sharp onset that
//    librosa reports at j lies in [e_j - 2 hop, e_j). The onset is searched in
//    [e_j - search_hops hop, e_j).
// 2. Timing. A single change point in variance over the fixed span [lo - background_window,
//    hi + rise_window) around the search interval [lo, hi): the split k maximising the Gaussian
//    log-likelihood ratio N log P[span] - n1 log P[before k] - n2 log P[from k], among splits where
//    the power rises (P the mean of y^2, floored at power_floor; digital silence is -120 dB, not
//    -inf). Both segments end at fixed points, so putting quiet samples into the loud segment
//    costs likelihood: the split falls on the first loud sample, for a step, a decaying click or a
//    tone with a few ms of attack alike. (Two windows of fixed length riding with k are flat there
//    for any sound that decays within the window.) The rise in dB at that k,
//      rise(k) = 10 log10( P[k, k + rise_window) / P[k - background_window, k) ),
//    is kept for step 3. The clip's first rise_window samples are never an onset: there is
//    nothing before them to rise from.
// 3. Vetting. A detection whose rise is below min_rise_db is dropped: on a steady noise floor
//    the largest rise over a search interval is about 2 dB, while a click, a tone burst or a
//    syllable start rises far more. This removes librosa's response to the clip's start (its zero
//    padding against the noise floor) and spectral changes that carry no energy rise.
// 4. Merging. In time order, an onset closer than min_separation_s to the last kept one is the
//    same sound, and the one with the larger rise is kept (duplicates of one sound are timed to
//    the same sample in step 2, so which one is kept rarely matters).
// Cost: a few thousand multiply-adds per candidate plus one pass over the samples, on top of
// detect_onsets.
#pragma once

#include <cstdint>
#include <vector>

#include "sh/audio/onset.h"

namespace sh::audio {

struct PreciseOnsetOptions {
  OnsetDetectOptions detect;       // the librosa detection it starts from (librosa defaults)
  int search_hops = 3;             // step 1: hops searched before the end of frame j's window
  int rise_window = 64;            // step 2: samples after the split (4 ms at 16 kHz)
  int background_window = 512;     // step 2: samples before the split (32 ms at 16 kHz)
  double power_floor = 1e-12;      // step 2: mean-power floor (-120 dBFS)
  double min_rise_db = 6.0;        // step 3
  double scan_rise_db = 12.0;      // step 0: energy-scan threshold (+inf: librosa's frames only)
  double min_separation_s = 0.064; // step 4: 2 hops at 16 kHz / hop 512
};

struct PreciseOnsets {
  int sample_rate = 0;
  std::vector<int64_t> samples;  // onset samples, increasing, at least min_separation_s apart
  std::vector<double> times;     // samples / sample_rate, seconds
  std::vector<float> rise_db;    // rise(k) at each onset
  std::vector<int> frames;       // the envelope frame each onset was refined from
  std::vector<uint8_t> scanned;  // 1 if that frame came from the energy scan, 0 if from librosa
  Onsets librosa;                // detect_onsets' own result (envelope and raw detections)
};

// Bad options or samples throw std::invalid_argument (like detect_onsets).
PreciseOnsets detect_onsets_precise(const std::vector<float>& samples, int sample_rate,
                                    const PreciseOnsetOptions& options = {});

// Steps 1-4 on detections already made (librosa.frames of detect_onsets on the same samples).
PreciseOnsets refine_onsets(const std::vector<float>& samples, Onsets librosa,
                            const PreciseOnsetOptions& options = {});

}  // namespace sh::audio
