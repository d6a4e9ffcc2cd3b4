#include "sh/eval/beat_consistency.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sh/audio/onset.h"
#include "sh/eval/diversity.h"

namespace sh::eval {

const std::array<double, 55> kBeat2MeanJointSpeed{
    0.0832699, 0.0842124, 0.0848257, 0.0849828, 0.0802744, 0.080321, 0.0874054, 0.0491742, 0.0522553,
    0.0883115, 0.0470639, 0.0517033, 0.096093,  0.0920161, 0.0924064, 0.103272, 0.10503,   0.103748,
    0.157095,  0.160256,  0.250891,  0.269602,  0.103242,  0.108542,  0.108701, 0.337192,  0.369544,
    0.369703,  0.343489,  0.367981,  0.361524,  0.325055,  0.335646,  0.332728, 0.334152,  0.354011,
    0.346855,  0.283575,  0.305817,  0.330256,  0.365297,  0.401571,  0.402262, 0.372007,  0.396856,
    0.389964,  0.351134,  0.364496,  0.360843,  0.361371,  0.382172,  0.374994, 0.305668,  0.330873,
    0.357687};

const std::array<int, 13> kBeatJoints{3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};

namespace {

void require(bool ok, const char* fn, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string(fn) + ": " + what);
}

void check_options(const BeatOptions& o, const char* fn) {
  require(o.fps > 0.0 && o.sample_rate > 0, fn, "fps and sample_rate must be positive");
  require(o.trim_frames >= 0 && o.trim_seconds >= 0.0 && o.order >= 1 && o.sigma > 0.0, fn,
          "trim must be >= 0, order >= 1, sigma > 0");
  require(o.mean_speed.size() == 55, fn, "mean_speed needs 55 values");
  for (double v : o.mean_speed) require(v > 0.0 && std::isfinite(v), fn, "mean_speed values must be positive");
  for (int j : o.joints) require(j >= 0 && j < 55, fn, "joint index " + std::to_string(j) + " outside 0..54");
}

void check_joints(const motion::RowMatrixXd& joints, const char* fn) {
  require(joints.cols() == 165, fn, "joints must be T x 165 (55 joints x xyz), got " + std::to_string(joints.cols()) +
                                        " columns");
  require(joints.allFinite(), fn, "joints hold NaN or inf");
}

// Normalised speed of one joint: central differences inside, one-sided at the ends (np.gradient).
std::vector<double> joint_speed(const motion::RowMatrixXd& p, int j, const BeatOptions& o) {
  const Eigen::Index n = p.rows();
  std::vector<double> s(static_cast<size_t>(n), 0.0);
  if (n < 2) return s;
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index a = t == 0 ? 0 : t - 1, b = t == n - 1 ? n - 1 : t + 1;
    const double dt = static_cast<double>(b - a) / o.fps;
    const Eigen::Vector3d v = (p.block<1, 3>(b, 3 * j) - p.block<1, 3>(a, 3 * j)).transpose() / dt;
    s[static_cast<size_t>(t)] = v.norm() / o.mean_speed[static_cast<size_t>(j)];
  }
  return s;
}

}  // namespace

std::vector<double> audio_beats(const std::vector<float>& samples, int64_t n_frames, const BeatOptions& o) {
  check_options(o, "audio_beats");
  require(n_frames >= 0, "audio_beats", "negative frame count");
  const int64_t full = static_cast<int64_t>(samples.size());
  // int(16000 / 30 * n): Python truncates the float product.
  const int64_t kept = std::min(full, static_cast<int64_t>(static_cast<double>(o.sample_rate) / o.fps *
                                                          static_cast<double>(n_frames)));
  const int64_t cut = static_cast<int64_t>(std::llround(o.trim_seconds * o.sample_rate));
  const int64_t end = std::min(kept, full - cut);  // y[cut : full - cut] of the truncated array
  if (end <= cut) return {};
  const std::vector<float> y(samples.begin() + cut, samples.begin() + end);
  return audio::detect_onsets(y, o.sample_rate).times;
}

std::vector<double> motion_beats(const motion::RowMatrixXd& joints, int joint, const BeatOptions& o) {
  check_options(o, "motion_beats");
  check_joints(joints, "motion_beats");
  require(joint >= 0 && joint < 55, "motion_beats", "joint index " + std::to_string(joint) + " outside 0..54");
  const std::vector<double> speed = joint_speed(joints, joint, o);
  const int64_t n = static_cast<int64_t>(speed.size());
  const int64_t lo = o.trim_frames, hi = n - o.trim_frames;
  std::vector<double> beats;
  if (hi - lo < 1) return beats;
  const int64_t m = hi - lo;
  auto at = [&](int64_t i) { return speed[static_cast<size_t>(lo + std::clamp<int64_t>(i, 0, m - 1))]; };
  for (int64_t k = 0; k < m; ++k) {
    bool minimum = true;
    for (int d = 1; d <= o.order && minimum; ++d) minimum = at(k) < at(k + d) && at(k) < at(k - d);
    if (!minimum) continue;
    const double s = o.reference_threshold_index ? speed[static_cast<size_t>(k)] : at(k);
    if (s > o.threshold) beats.push_back(static_cast<double>(k) / o.fps);
  }
  return beats;
}

double beat_alignment(const std::vector<double>& audio, const std::vector<double>& motion, double sigma) {
  require(sigma > 0.0, "beat_alignment", "sigma must be positive");
  if (audio.empty() || motion.empty()) return 0.0;
  std::vector<double> m = motion;
  std::sort(m.begin(), m.end());
  double sum = 0.0;
  for (double a : audio) {
    const auto it = std::lower_bound(m.begin(), m.end(), a);
    double d = HUGE_VAL;
    if (it != m.end()) d = std::min(d, std::fabs(*it - a));
    if (it != m.begin()) d = std::min(d, std::fabs(*(it - 1) - a));
    sum += std::exp(-d * d / (2.0 * sigma * sigma));
  }
  return sum / static_cast<double>(audio.size());
}

ClipBeatScore clip_beat_consistency(const motion::RowMatrixXd& joints, const std::vector<double>& audio,
                                    const BeatOptions& o) {
  check_options(o, "clip_beat_consistency");
  check_joints(joints, "clip_beat_consistency");
  require(!o.joints.empty(), "clip_beat_consistency", "no joints to score");
  const motion::RowMatrixXd folded = o.reference_l1div_fold ? l1_fold(joints) : motion::RowMatrixXd();
  const motion::RowMatrixXd& p = o.reference_l1div_fold ? folded : joints;
  ClipBeatScore out;
  out.audio_beats = static_cast<int>(audio.size());
  out.weight = std::max<int64_t>(0, joints.rows() - 2 * o.trim_frames);
  double sum = 0.0;
  for (int j : o.joints) {
    const std::vector<double> beats = motion_beats(p, j, o);
    out.motion_beats.push_back(static_cast<int>(beats.size()));
    sum += beat_alignment(audio, beats, o.sigma);
  }
  out.score = sum / static_cast<double>(o.joints.size());
  return out;
}

ClipBeatScore clip_beat_consistency(const motion::RowMatrixXd& joints, const std::vector<float>& samples,
                                    const BeatOptions& o) {
  return clip_beat_consistency(joints, audio_beats(samples, joints.rows(), o), o);
}

double dataset_beat_consistency(const std::vector<ClipBeatScore>& clips) {
  double num = 0.0, den = 0.0;
  for (const ClipBeatScore& c : clips) {
    num += c.score * static_cast<double>(c.weight);
    den += static_cast<double>(c.weight);
  }
  return den > 0.0 ? num / den : 0.0;
}

}  // namespace sh::eval
