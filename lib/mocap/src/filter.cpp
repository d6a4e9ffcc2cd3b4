#include "sh/mocap/filter.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>

namespace sh::mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

void check_rate(double rate_hz, const char* what) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument(std::string(what) + ": rate_hz must be a positive number, got " +
                                std::to_string(rate_hz));
  }
}

void check_shape(const io::MarkerTrajectories& trajectories, const char* what) {
  if (trajectories.positions.cols() != 3 * static_cast<Eigen::Index>(trajectories.num_markers())) {
    throw std::invalid_argument(std::string(what) + ": positions has " +
                                std::to_string(trajectories.positions.cols()) + " columns for " +
                                std::to_string(trajectories.num_markers()) +
                                " markers (needs 3 per marker)");
  }
}

// The state that makes a section's output equal a constant input u forever (transposed direct
// form II: y = b0 x + z1, z1' = b1 x - a1 y + z2, z2' = b2 x - a2 y, with x = y = u). Holds
// because every section has unit gain at DC.
void steady_state(const Biquad& s, double u, double* z1, double* z2) {
  *z2 = (s.b2 - s.a2) * u;
  *z1 = (s.b1 - s.a1) * u + *z2;
}

void run_section(const Biquad& s, double* x, int n, bool backward) {
  double z1 = 0.0, z2 = 0.0;
  steady_state(s, backward ? x[n - 1] : x[0], &z1, &z2);
  for (int k = 0; k < n; ++k) {
    double& v = x[backward ? n - 1 - k : k];
    const double in = v;
    const double out = s.b0 * in + z1;
    z1 = s.b1 * in - s.a1 * out + z2;
    z2 = s.b2 * in - s.a2 * out;
    v = out;
  }
}

int pad_length(int n, double cutoff_hz, double rate_hz) {
  const int wanted = static_cast<int>(std::ceil(3.0 * rate_hz / cutoff_hz));
  return std::min(n - 1, std::max(1, wanted));
}

// Filters x[0..n) in place; `work` is scratch of any size. n >= 3.
void filtfilt_run(const std::vector<Biquad>& sections, double cutoff_hz, double rate_hz, double* x,
                  int n, std::vector<double>* work) {
  const int pad = pad_length(n, cutoff_hz, rate_hz);
  const int total = n + 2 * pad;
  work->resize(static_cast<size_t>(total));
  double* w = work->data();
  for (int i = 0; i < pad; ++i) w[i] = 2.0 * x[0] - x[pad - i];
  std::copy(x, x + n, w + pad);
  for (int i = 0; i < pad; ++i) w[pad + n + i] = 2.0 * x[n - 1] - x[n - 2 - i];
  for (const Biquad& s : sections) run_section(s, w, total, false);
  for (const Biquad& s : sections) run_section(s, w, total, true);
  std::copy(w + pad, w + pad + n, x);
}

}  // namespace

std::vector<Biquad> butterworth_lowpass(int design_order, double cutoff_hz, double rate_hz) {
  check_rate(rate_hz, "butterworth_lowpass");
  if (design_order < 1 || design_order > 8) {
    throw std::invalid_argument("butterworth_lowpass: design order must be 1..8, got " +
                                std::to_string(design_order));
  }
  if (!(cutoff_hz > 0.0) || !(cutoff_hz < 0.5 * rate_hz)) {
    throw std::invalid_argument("butterworth_lowpass: cutoff " + std::to_string(cutoff_hz) +
                                " Hz must be above 0 and below Nyquist (" +
                                std::to_string(0.5 * rate_hz) + " Hz)");
  }
  // Prewarping: w is the analog cut-off that the bilinear transform maps onto cutoff_hz, in
  // units of 2 / sample period.
  const double w = std::tan(kPi * cutoff_hz / rate_hz);
  const double w2 = w * w;
  std::vector<Biquad> sections;
  // The analog prototype's poles lie on the unit circle at angles (n + 1 - 2i) pi / (2n),
  // i = 1..n, from the negative real axis; each conjugate pair is s^2 + (s / Q) + 1 with
  // 1/Q = 2 cos(angle), and an odd order adds the real pole (angle 0). Substituting
  // s = (1 / w) (z - 1) / (z + 1) and collecting powers of z^-1 gives the coefficients below.
  for (int i = 1; i <= design_order / 2; ++i) {
    const double angle = kPi * (design_order + 1 - 2 * i) / (2.0 * design_order);
    const double inv_q = 2.0 * std::cos(angle);
    const double a0 = 1.0 + w * inv_q + w2;
    Biquad s;
    s.b0 = w2 / a0;
    s.b1 = 2.0 * w2 / a0;
    s.b2 = w2 / a0;
    s.a1 = 2.0 * (w2 - 1.0) / a0;
    s.a2 = (1.0 - w * inv_q + w2) / a0;
    sections.push_back(s);
  }
  if (design_order % 2 == 1) {  // the real pole: 1 / (s + 1)
    Biquad s;
    s.b0 = w / (1.0 + w);
    s.b1 = s.b0;
    s.a1 = (w - 1.0) / (1.0 + w);
    sections.push_back(s);
  }
  return sections;
}

double response_magnitude(const std::vector<Biquad>& sections, double frequency_hz,
                          double rate_hz) {
  check_rate(rate_hz, "response_magnitude");
  const std::complex<double> z1 = std::polar(1.0, -2.0 * kPi * frequency_hz / rate_hz);  // z^-1
  const std::complex<double> z2 = z1 * z1;
  double gain = 1.0;
  for (const Biquad& s : sections) {
    gain *= std::abs((s.b0 + s.b1 * z1 + s.b2 * z2) / (1.0 + s.a1 * z1 + s.a2 * z2));
  }
  return gain;
}

double lowpass_cutoff_hz(const LowpassOptions& options, double rate_hz) {
  check_rate(rate_hz, "low-pass");
  if (options.order < 2 || options.order > 16 || options.order % 2 != 0) {
    throw std::invalid_argument(
        "low-pass: order must be even in 2..16 (two passes of a filter of "
        "half that order), got " +
        std::to_string(options.order));
  }
  if (!std::isfinite(options.cutoff_hz) || options.cutoff_hz < 0.0) {
    throw std::invalid_argument("low-pass: cutoff_hz must be >= 0 (0 = automatic), got " +
                                std::to_string(options.cutoff_hz));
  }
  const double nyquist = 0.5 * rate_hz;
  const double cutoff = options.cutoff_hz > 0.0 ? options.cutoff_hz : std::min(10.0, 0.4 * rate_hz);
  if (cutoff >= nyquist) {
    throw std::invalid_argument("low-pass: cutoff " + std::to_string(cutoff) +
                                " Hz is not below the Nyquist rate " + std::to_string(nyquist) +
                                " Hz of a " + std::to_string(rate_hz) + " Hz capture");
  }
  return cutoff;
}

Eigen::VectorXd zero_phase_lowpass(const Eigen::VectorXd& samples, int order, double cutoff_hz,
                                   double rate_hz) {
  LowpassOptions options;
  options.order = order;
  options.cutoff_hz = cutoff_hz;
  if (!(cutoff_hz > 0.0)) {
    throw std::invalid_argument("zero_phase_lowpass: cutoff_hz must be positive, got " +
                                std::to_string(cutoff_hz));
  }
  lowpass_cutoff_hz(options, rate_hz);
  for (Eigen::Index i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(samples(i))) {
      throw std::invalid_argument("zero_phase_lowpass: sample " + std::to_string(i) +
                                  " is not finite (filter runs of valid samples only)");
    }
  }
  Eigen::VectorXd out = samples;
  if (out.size() < 3) return out;
  const std::vector<Biquad> sections = butterworth_lowpass(order / 2, cutoff_hz, rate_hz);
  std::vector<double> work;
  filtfilt_run(sections, cutoff_hz, rate_hz, out.data(), static_cast<int>(out.size()), &work);
  return out;
}

LowpassReport lowpass_markers(io::MarkerTrajectories* trajectories, const LowpassOptions& options) {
  if (trajectories == nullptr) throw std::invalid_argument("lowpass_markers: no trajectories");
  check_shape(*trajectories, "lowpass_markers");
  LowpassReport report;
  report.cutoff_hz = lowpass_cutoff_hz(options, trajectories->rate_hz);
  report.order = options.order;
  const std::vector<Biquad> sections =
      butterworth_lowpass(options.order / 2, report.cutoff_hz, trajectories->rate_hz);
  motion::RowMatrixXd& p = trajectories->positions;
  const int frames = static_cast<int>(p.rows());
  std::vector<double> column, work;
  for (Eigen::Index c = 0; c < p.cols(); ++c) {
    const bool counts = c % 3 == 0;  // report each marker's runs once, not per coordinate
    int t = 0;
    while (t < frames) {
      if (std::isnan(p(t, c))) {
        ++t;
        continue;
      }
      const int start = t;
      while (t < frames && !std::isnan(p(t, c))) ++t;
      const int n = t - start;
      if (n < 3) {
        if (counts) report.samples_unfiltered += n;
        continue;
      }
      column.resize(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i) column[static_cast<size_t>(i)] = p(start + i, c);
      filtfilt_run(sections, report.cutoff_hz, trajectories->rate_hz, column.data(), n, &work);
      for (int i = 0; i < n; ++i) p(start + i, c) = column[static_cast<size_t>(i)];
      if (counts) ++report.runs_filtered;
    }
  }
  return report;
}

io::MarkerTrajectories resample_markers(const io::MarkerTrajectories& trajectories,
                                        double rate_hz) {
  check_rate(rate_hz, "resample_markers (target)");
  check_rate(trajectories.rate_hz, "resample_markers (input)");
  check_shape(trajectories, "resample_markers");
  // The metadata alone: copying the whole struct would copy the positions only to replace them.
  io::MarkerTrajectories out = io::frames_of(trajectories, 0, 0);
  out.rate_hz = rate_hz;
  const int frames = trajectories.num_frames();
  const double step = trajectories.rate_hz / rate_hz;  // input frames per output frame
  int out_frames = 0;
  if (frames > 0) {
    // The small slack keeps the last frame when (frames - 1) / step is an integer up to rounding.
    out_frames = static_cast<int>(std::floor((frames - 1) / step + 1e-9)) + 1;
  }
  if (rate_hz != trajectories.rate_hz) out.first_frame = 1;
  const motion::RowMatrixXd& p = trajectories.positions;
  out.positions =
      motion::RowMatrixXd::Constant(out_frames, p.cols(), std::numeric_limits<double>::quiet_NaN());
  const int markers = trajectories.num_markers();
  auto valid = [&](int t, int m) { return t >= 0 && t < frames && !std::isnan(p(t, 3 * m)); };
  for (int k = 0; k < out_frames; ++k) {
    const double s = k * step;
    int i = static_cast<int>(std::floor(s + 1e-9));
    double u = s - i;
    if (u < 1e-9) u = 0.0;
    if (i >= frames - 1) {  // the last input frame itself
      i = frames - 1;
      u = 0.0;
    }
    for (int m = 0; m < markers; ++m) {
      if (u == 0.0) {
        if (valid(i, m)) out.positions.block<1, 3>(k, 3 * m) = p.block<1, 3>(i, 3 * m);
        continue;
      }
      if (!valid(i, m) || !valid(i + 1, m)) continue;
      if (valid(i - 1, m) && valid(i + 2, m)) {
        // Catmull-Rom: the cubic through p1, p2 with tangents (p2 - p0) / 2 and (p3 - p1) / 2.
        const double u2 = u * u, u3 = u2 * u;
        const double w0 = -0.5 * u3 + u2 - 0.5 * u;
        const double w1 = 1.5 * u3 - 2.5 * u2 + 1.0;
        const double w2 = -1.5 * u3 + 2.0 * u2 + 0.5 * u;
        const double w3 = 0.5 * u3 - 0.5 * u2;
        out.positions.block<1, 3>(k, 3 * m) =
            w0 * p.block<1, 3>(i - 1, 3 * m) + w1 * p.block<1, 3>(i, 3 * m) +
            w2 * p.block<1, 3>(i + 1, 3 * m) + w3 * p.block<1, 3>(i + 2, 3 * m);
      } else {
        out.positions.block<1, 3>(k, 3 * m) =
            (1.0 - u) * p.block<1, 3>(i, 3 * m) + u * p.block<1, 3>(i + 1, 3 * m);
      }
    }
  }
  return out;
}

}  // namespace sh::mocap
