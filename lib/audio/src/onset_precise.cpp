// Precise onsets: librosa's detections re-timed to the sample by a power change point, vetted
// and merged (onset_precise.h).
#include "sh/audio/onset_precise.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "checks.h"

namespace sh::audio {
namespace {

struct Candidate {
  int64_t sample = 0;
  double rise_db = 0.0;
  int frame = 0;
  bool scanned = false;
};

void check_options(const PreciseOnsetOptions& o, const char* fn) {
  detail::require_positive(o.search_hops, fn, "search_hops");
  detail::require_positive(o.rise_window, fn, "rise_window");
  detail::require_positive(o.background_window, fn, "background_window");
  detail::require_positive(o.detect.strength.mel.n_fft, fn, "n_fft");
  detail::require_positive(o.detect.strength.mel.hop, fn, "hop");
  detail::require(o.power_floor > 0.0 && std::isfinite(o.power_floor), fn, "power_floor must be positive");
  detail::require(std::isfinite(o.min_rise_db), fn, "min_rise_db must be finite");
  detail::require(!std::isnan(o.scan_rise_db), fn, "scan_rise_db must not be NaN");
  detail::require(o.min_separation_s >= 0.0 && std::isfinite(o.min_separation_s), fn,
                  "min_separation_s must be >= 0");
}

// Mean power of y over [a, b) from a prefix sum local to a span, floored.
struct LocalPower {
  int64_t base = 0;
  std::vector<double> prefix;
  double floor = 0.0;
  LocalPower(const std::vector<float>& y, int64_t a, int64_t b, double power_floor) : base(a), floor(power_floor) {
    prefix.assign(static_cast<size_t>(b - a) + 1, 0.0);
    for (int64_t i = a; i < b; ++i) {
      const double v = y[static_cast<size_t>(i)];
      prefix[static_cast<size_t>(i - a + 1)] = prefix[static_cast<size_t>(i - a)] + v * v;
    }
  }
  double mean(int64_t a, int64_t b) const {
    const double sum = prefix[static_cast<size_t>(b - base)] - prefix[static_cast<size_t>(a - base)];
    return std::max(floor, std::max(0.0, sum) / static_cast<double>(b - a));
  }
};

// The onset in [lo, hi) for one detection, or rise -inf when no split qualifies. Two passes:
// 1. Locate: the split k0 with the largest short-window rise
//      rise(k) = 10 log10( P[k, k + rise_window) / P[k - background_window, k) ).
//    Its background is the 32 ms just before k, so the tail of an earlier, louder sound further
//    back does not mask a soft one; but for any sound that decays within rise_window the statistic
//    is flat over the quiet samples just before the onset, so k0 may be early by up to
//    rise_window samples.
// 2. Time: a single change point in variance over the fixed span [k0 - background_window,
//    k0 + 2 rise_window): the split k in [k0 - rise_window, k0 + rise_window) maximising the
//    Gaussian log-likelihood ratio
//      G(k) = N log P[span] - n1 log P[start, k) - n2 log P[k, end),   P[k, end) > P[start, k).
//    Both segments end at fixed points, so putting quiet samples into the loud segment costs
//    likelihood: the split falls on the first loud sample.
// The rise reported (for vetting) is rise(k) at the final k. The sums are local to the span, so a
// 10-minute clip loses no precision on a quiet floor.
Candidate best_split(const std::vector<float>& y, int64_t lo, int64_t hi, const PreciseOnsetOptions& o) {
  const int64_t n = static_cast<int64_t>(y.size());
  const int64_t la = o.rise_window, lb = o.background_window;
  Candidate best;
  best.rise_db = -HUGE_VAL;
  lo = std::max(lo, la);  // the background must hold at least rise_window samples
  hi = std::min(hi, n - 1);
  if (lo >= hi) return best;
  const int64_t start = std::max<int64_t>(0, std::min(lo, hi - 2 * la) - lb - la);
  const int64_t end = std::min(n, hi + 3 * la);
  const LocalPower power(y, start, end, o.power_floor);
  auto rise_at = [&](int64_t k) {
    return 10.0 * std::log10(power.mean(k, std::min(k + la, n)) / power.mean(std::max(start, k - lb), k));
  };
  int64_t k0 = -1;
  double best_rise = -HUGE_VAL;
  for (int64_t k = lo; k < hi; ++k) {
    const double r = rise_at(k);
    if (r > best_rise) {  // strict: the earliest of equal rises
      best_rise = r;
      k0 = k;
    }
  }
  if (k0 < 0) return best;
  const int64_t a = std::max(start, k0 - lb), b = std::min(end, k0 + 2 * la);
  const int64_t k_lo = std::max({lo, k0 - la, a + 1}), k_hi = std::min({hi, k0 + la, b - 1});
  const double total = static_cast<double>(b - a) * std::log(power.mean(a, b));
  double best_g = -HUGE_VAL;
  best.sample = k0;
  for (int64_t k = k_lo; k < k_hi; ++k) {
    const double p1 = power.mean(a, k), p2 = power.mean(k, b);
    if (!(p2 > p1)) continue;
    const double g = total - static_cast<double>(k - a) * std::log(p1) - static_cast<double>(b - k) * std::log(p2);
    if (g > best_g) {  // strict: the earliest of equal splits
      best_g = g;
      best.sample = k;
    }
  }
  best.rise_db = rise_at(best.sample);
  return best;
}

// Onsets librosa's peak picking passes over: its threshold is relative to the clip's loudest
// onset (normalised envelope, delta 0.07), so a soft sound among loud ones can go unreported.
// Scans the short-window rise on a grid of rise_window / 2 and returns, for every local maximum
// (over +-min_separation) at or above scan_rise_db, the envelope frame whose search interval
// holds it, so it is refined like a librosa detection.
std::vector<int> energy_scan_frames(const std::vector<float>& y, const PreciseOnsetOptions& o, int sample_rate,
                                    int64_t hop) {
  std::vector<int> frames;
  const int64_t n = static_cast<int64_t>(y.size());
  const int64_t la = o.rise_window, lb = o.background_window, step = std::max<int64_t>(1, la / 2);
  if (n < la + lb) return frames;
  const LocalPower power(y, 0, n, o.power_floor);
  std::vector<int64_t> at;
  std::vector<double> rise;
  for (int64_t k = lb; k + la <= n; k += step) {
    at.push_back(k);
    rise.push_back(10.0 * std::log10(power.mean(k, k + la) / power.mean(k - lb, k)));
  }
  const auto reach = static_cast<int64_t>(std::ceil(o.min_separation_s * sample_rate / step));
  for (size_t i = 0; i < rise.size(); ++i) {
    if (!(rise[i] >= o.scan_rise_db)) continue;
    bool is_max = true;
    const size_t a = i > static_cast<size_t>(reach) ? i - reach : 0, b = std::min(rise.size(), i + reach + 1);
    for (size_t m = a; m < b && is_max; ++m) is_max = !(rise[m] > rise[i] || (rise[m] == rise[i] && m < i));
    if (is_max) frames.push_back(static_cast<int>(at[i] / hop + 1));
  }
  return frames;
}

}  // namespace

PreciseOnsets refine_onsets(const std::vector<float>& samples, Onsets librosa, const PreciseOnsetOptions& o) {
  const char* fn = "refine_onsets";
  check_options(o, fn);
  detail::require_positive(librosa.sample_rate, fn, "sample_rate");
  detail::require(librosa.hop == o.detect.strength.mel.hop, fn,
                  "detections made with hop " + std::to_string(librosa.hop) + ", options say " +
                      std::to_string(o.detect.strength.mel.hop));
  const int64_t hop = librosa.hop, n_fft = o.detect.strength.mel.n_fft;

  std::vector<Candidate> found;
  found.reserve(librosa.frames.size());
  auto add = [&](int j, bool scanned) {
    const int64_t window_end = (j - n_fft / (2 * hop)) * hop + n_fft / 2;
    Candidate c = best_split(samples, window_end - o.search_hops * hop, window_end, o);
    if (!(c.rise_db >= o.min_rise_db)) return;
    c.frame = j;
    c.scanned = scanned;
    found.push_back(c);
  };
  for (int j : librosa.frames) add(j, false);
  if (o.scan_rise_db < HUGE_VAL) {
    for (int j : energy_scan_frames(samples, o, librosa.sample_rate, hop)) add(j, true);
  }
  // Detections are increasing in frame but their refined samples need not be.
  std::stable_sort(found.begin(), found.end(),
                   [](const Candidate& a, const Candidate& b) { return a.sample < b.sample; });

  const double min_sep = o.min_separation_s * librosa.sample_rate;
  // Against the last kept onset, so the kept ones are always min_sep apart.
  std::vector<Candidate> kept;
  for (const Candidate& c : found) {
    if (!kept.empty() && static_cast<double>(c.sample - kept.back().sample) < min_sep) {
      if (c.rise_db > kept.back().rise_db) kept.back() = c;
    } else {
      kept.push_back(c);
    }
  }

  PreciseOnsets out;
  out.sample_rate = librosa.sample_rate;
  for (const Candidate& c : kept) {
    out.samples.push_back(c.sample);
    out.times.push_back(static_cast<double>(c.sample) / librosa.sample_rate);
    out.rise_db.push_back(static_cast<float>(c.rise_db));
    out.frames.push_back(c.frame);
    out.scanned.push_back(c.scanned ? 1 : 0);
  }
  out.librosa = std::move(librosa);
  return out;
}

PreciseOnsets detect_onsets_precise(const std::vector<float>& samples, int sample_rate,
                                    const PreciseOnsetOptions& o) {
  check_options(o, "detect_onsets_precise");
  return refine_onsets(samples, detect_onsets(samples, sample_rate, o.detect), o);
}

}  // namespace sh::audio
