// The spectral front end: window, centred framing with zero padding, Slaney mel filters, dB.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "audio_test_util.h"
#include "sh/audio/spectrum.h"

namespace sa = sh::audio;
using sh::audio::testing::kPi;

TEST(AudioSpectrum, HannIsPeriodic) {
  const int n = 2048;
  const std::vector<double> w = sa::hann_window(n);
  ASSERT_EQ(w.size(), size_t(n));
  EXPECT_EQ(w[0], 0.0);
  EXPECT_NEAR(w[n / 2], 1.0, 1e-15);
  EXPECT_NEAR(w[n / 4], 0.5, 1e-15);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += w[i];
    if (i > 0) {
      EXPECT_NEAR(w[i], w[n - i], 1e-14) << i;  // periodic: symmetric about n/2, not (n-1)/2
    }
  }
  EXPECT_NEAR(sum, n / 2.0, 1e-9);  // the periodic window sums to exactly n/2
  EXPECT_THROW(sa::hann_window(0), std::invalid_argument);
}

TEST(AudioSpectrum, SlaneyMelScale) {
  EXPECT_DOUBLE_EQ(sa::hz_to_mel(0.0), 0.0);
  EXPECT_NEAR(sa::hz_to_mel(200.0), 3.0, 1e-12);
  EXPECT_NEAR(sa::hz_to_mel(1000.0), 15.0, 1e-12);
  EXPECT_NEAR(sa::hz_to_mel(6400.0), 42.0, 1e-12);  // one factor 6.4 above 1 kHz = 27 mel
  EXPECT_NEAR(sa::hz_to_mel(999.999999), 15.0, 1e-6);  // continuous at the break
  for (double f : {0.0, 50.0, 440.0, 999.0, 1000.0, 1234.5, 4000.0, 8000.0, 11025.0}) {
    EXPECT_NEAR(sa::mel_to_hz(sa::hz_to_mel(f)), f, 1e-9 * (1.0 + f)) << f;
  }
  const std::vector<double> edges = sa::mel_frequencies(130, 0.0, 8000.0);
  ASSERT_EQ(edges.size(), 130u);
  EXPECT_EQ(edges.front(), 0.0);
  EXPECT_NEAR(edges.back(), 8000.0, 1e-9);
  const double step = sa::hz_to_mel(8000.0) / 129.0;
  for (size_t i = 1; i < edges.size(); ++i) {
    EXPECT_NEAR(sa::hz_to_mel(edges[i]) - sa::hz_to_mel(edges[i - 1]), step, 1e-9) << i;
  }
}

namespace {

// The triangle weight written out from the definition, independently of the library's loop:
// band i peaks (before normalisation, height 1) at edge i+1 and reaches 0 at edges i and i+2.
double expected_weight(const std::vector<double>& edge, int band, double f) {
  const double lo = edge[band], peak = edge[band + 1], hi = edge[band + 2];
  double tri = 0.0;
  if (f > lo && f <= peak) tri = (f - lo) / (peak - lo);
  else if (f > peak && f < hi) tri = (hi - f) / (hi - peak);
  return tri * 2.0 / (hi - lo);
}

}  // namespace

TEST(AudioSpectrum, MelFilterbankMatchesTheFormula) {
  const sa::MelFilterbank fb = sa::mel_filterbank(16000, 2048);
  ASSERT_EQ(fb.weights.rows(), 128);
  ASSERT_EQ(fb.weights.cols(), 1025);
  const std::vector<double> edge = sa::mel_frequencies(130, 0.0, 8000.0);
  const double df = 16000.0 / 2048.0;
  for (int band : {0, 1, 5, 17, 40, 64, 100, 127}) {
    for (int k = 0; k < 1025; ++k) {
      EXPECT_NEAR(fb.weights(band, k), expected_weight(edge, band, k * df), 1e-12) << band << " " << k;
    }
  }
  // Spot value by hand: mel(8000) = 15 + 27 ln 8 / ln 6.4 = 45.24564; edge 1 = 45.24564/129 mel
  // = 23.38276 Hz (linear region), edge 2 = twice that; bin 1 (7.8125 Hz) is on band 0's rise.
  const double e1 = sa::mel_to_hz(sa::hz_to_mel(8000.0) / 129.0);
  EXPECT_NEAR(e1, 23.38276, 1e-5);
  EXPECT_NEAR(fb.weights(0, 1), (df / e1) * 2.0 / (2.0 * e1), 1e-12);  // bin 1 on the rising side
}

TEST(AudioSpectrum, MelFilterbankSlaneyAreasAndCover) {
  const sa::MelFilterbank fb = sa::mel_filterbank(16000, 2048);
  const std::vector<double> edge = sa::mel_frequencies(130, 0.0, 8000.0);
  const double df = 16000.0 / 2048.0;
  for (int i = 0; i < 128; ++i) {
    // Each triangle has unit area in Hz; sampled every df, the sum approximates it. The narrowest
    // bands (46.8 Hz wide, 6 bins) err by at most ~df/width^2 * df ~ a few percent.
    const double area = fb.weights.row(i).sum() * df;
    EXPECT_NEAR(area, 1.0, 0.03) << "band " << i;
    // Nonzero weights only strictly inside (edge i, edge i+2), and [first, last) holds them all.
    for (int k = 0; k < 1025; ++k) {
      const double f = k * df;
      if (fb.weights(i, k) != 0.0) {
        EXPECT_GT(f, edge[i]);
        EXPECT_LT(f, edge[i + 2]);
        EXPECT_GE(k, fb.first[i]);
        EXPECT_LT(k, fb.last[i]);
      }
    }
    EXPECT_LT(fb.first[i], fb.last[i]) << "band " << i << " is empty";
  }
  // Adjacent triangles of height 1 sum to exactly 1 between the first and last peaks.
  for (int k = 0; k < 1025; ++k) {
    const double f = k * df;
    if (f < edge[1] || f > edge[128]) continue;
    double s = 0.0;
    for (int i = 0; i < 128; ++i) s += fb.weights(i, k) * (edge[i + 2] - edge[i]) / 2.0;
    EXPECT_NEAR(s, 1.0, 1e-9) << "bin " << k;
  }
  // Wider bands at higher frequency, so lower peak weights.
  EXPECT_GT(fb.weights.row(10).maxCoeff(), fb.weights.row(120).maxCoeff() * 5);
  EXPECT_THROW(sa::mel_filterbank(16000, 2048, 128, 9000.0, 8000.0), std::invalid_argument);
}

TEST(AudioSpectrum, BinCentredSinePeaksAtItsBin) {
  // A sine on bin 100 (781.25 Hz) under a periodic Hann window has exactly three nonzero bins:
  // |X[100]| = A n/4 and |X[99]| = |X[101]| = A n/8.
  const int n = 2048, sr = 16000;
  const double A = 0.5;
  std::vector<float> y(sr);
  for (int i = 0; i < sr; ++i) y[i] = static_cast<float>(A * std::sin(2.0 * kPi * 100.0 * i / n));
  const Eigen::MatrixXd P = sa::power_spectrogram(y, n, 512);
  ASSERT_EQ(P.rows(), 1025);
  ASSERT_EQ(P.cols(), 1 + sr / 512);
  const int t = 15;  // a frame well inside the signal
  Eigen::Index peak = 0;
  P.col(t).maxCoeff(&peak);
  EXPECT_EQ(peak, 100);
  const double tol = 1e-6 * std::pow(A * n / 4, 2);  // float samples
  EXPECT_NEAR(P(100, t), std::pow(A * n / 4, 2), tol);
  EXPECT_NEAR(P(99, t), std::pow(A * n / 8, 2), tol);
  EXPECT_NEAR(P(101, t), std::pow(A * n / 8, 2), tol);
  for (int k = 0; k < 1025; ++k) {
    if (k < 99 || k > 101) {
      EXPECT_LT(P(k, t), tol) << k;
    }
  }
}

TEST(AudioSpectrum, OffBinSinePeaksAtTheNearestBin) {
  const int sr = 16000;
  for (double f : {440.0, 1234.5, 3010.0, 7001.0}) {
    std::vector<float> y(sr / 2);
    for (size_t i = 0; i < y.size(); ++i) y[i] = static_cast<float>(0.3 * std::sin(2.0 * kPi * f * i / sr));
    const Eigen::MatrixXd P = sa::power_spectrogram(y);
    Eigen::Index peak = 0;
    P.col(7).maxCoeff(&peak);
    EXPECT_EQ(peak, std::lround(f * 2048 / sr)) << f << " Hz";
  }
}

TEST(AudioSpectrum, FramesAreCentredAndZeroPadded) {
  // An impulse at sample 2560 = 5 hops: frame 5 sees it at the window centre (weight 1, flat
  // power 1), frame 4 at a quarter window off (weight 0.5, power 0.25), frame 3 not at all.
  std::vector<float> y(8192, 0.0f);
  y[2560] = 1.0f;
  Eigen::MatrixXd P = sa::power_spectrogram(y);
  ASSERT_EQ(P.cols(), 17);
  for (int k = 0; k < 1025; k += 37) {
    EXPECT_NEAR(P(k, 5), 1.0, 1e-12);
    EXPECT_NEAR(P(k, 4), 0.25, 1e-12);
    EXPECT_NEAR(P(k, 6), 0.25, 1e-12);
    EXPECT_NEAR(P(k, 3), 0.0, 1e-20);
  }
  // Near the start: zero padding (librosa >= 0.10), not reflection. An impulse at sample 100 is
  // seen by frame 0 at window index 1124 only; a reflected copy at -100 would make the power
  // ripple across bins.
  std::fill(y.begin(), y.end(), 0.0f);
  y[100] = 1.0f;
  P = sa::power_spectrogram(y);
  const double w = sa::hann_window(2048)[1124];
  for (int k = 0; k < 1025; ++k) EXPECT_NEAR(P(k, 0), w * w, 1e-12) << k;
  // Frame counts: 1 + N / hop.
  EXPECT_EQ(sa::power_spectrogram(std::vector<float>(511)).cols(), 1);
  EXPECT_EQ(sa::power_spectrogram(std::vector<float>(512)).cols(), 2);
  EXPECT_EQ(sa::power_spectrogram(std::vector<float>()).cols(), 1);
  EXPECT_EQ(sa::stft_frame_count(1025600, 512), 2004);
}

TEST(AudioSpectrum, MelSpectrogramIsFilterbankTimesPower) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 0.1);
  std::vector<float> y(20000);
  for (auto& v : y) v = static_cast<float>(g(rng));
  for (size_t i = 0; i < y.size(); ++i) y[i] += static_cast<float>(0.5 * std::sin(2.0 * kPi * 1500.0 * i / 16000.0));
  const Eigen::MatrixXf M = sa::mel_spectrogram(y, 16000);
  const Eigen::MatrixXd W = sa::mel_filterbank(16000, 2048).weights, P = sa::power_spectrogram(y);
  // The product by plain loops (Eigen's AVX-512 GEMM trips false GCC 12 warnings).
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(W.rows(), P.cols());
  for (Eigen::Index t = 0; t < P.cols(); ++t) {
    for (Eigen::Index i = 0; i < W.rows(); ++i) {
      for (Eigen::Index k = 0; k < W.cols(); ++k) expected(i, t) += W(i, k) * P(k, t);
    }
  }
  ASSERT_EQ(M.rows(), 128);
  ASSERT_EQ(M.cols(), expected.cols());
  for (Eigen::Index t = 0; t < M.cols(); ++t) {
    for (Eigen::Index i = 0; i < 128; ++i) {
      EXPECT_NEAR(M(i, t), expected(i, t), 1e-6 * expected(i, t) + 1e-30) << i << " " << t;
    }
  }
  // The 1.5 kHz tone dominates the band whose peak is nearest 1.5 kHz.
  const std::vector<double> edge = sa::mel_frequencies(130, 0.0, 8000.0);
  Eigen::Index band = 0;
  M.col(20).maxCoeff(&band);
  EXPECT_LE(edge[band], 1500.0);
  EXPECT_GE(edge[band + 2], 1500.0);
}

TEST(AudioSpectrum, PowerToDb) {
  Eigen::MatrixXf S(2, 3);
  S << 1.0f, 1e-3f, 0.0f, 100.0f, 1e-12f, 1e-5f;
  Eigen::MatrixXf D = S;
  sa::power_to_db(&D, 1e-10, -1.0);  // no clamp
  EXPECT_NEAR(D(0, 0), 0.0f, 1e-6);
  EXPECT_NEAR(D(0, 1), -30.0f, 1e-4);
  EXPECT_NEAR(D(0, 2), -100.0f, 1e-4);  // amin
  EXPECT_NEAR(D(1, 0), 20.0f, 1e-5);
  EXPECT_NEAR(D(1, 1), -100.0f, 1e-4);
  EXPECT_NEAR(D(1, 2), -50.0f, 1e-4);
  D = S;
  sa::power_to_db(&D);  // top_db 80 below the maximum (20 dB) -> floor -60 dB
  EXPECT_NEAR(D(0, 1), -30.0f, 1e-4);
  EXPECT_NEAR(D(0, 2), -60.0f, 1e-4);
  EXPECT_NEAR(D(1, 2), -50.0f, 1e-4);
  EXPECT_NEAR(D(1, 1), -60.0f, 1e-4);
  EXPECT_THROW(sa::power_to_db(&D, 0.0), std::invalid_argument);
}

TEST(AudioSpectrum, RejectsBadArguments) {
  std::vector<float> y(100, 0.0f);
  EXPECT_THROW(sa::power_spectrogram(y, 2048, 0), std::invalid_argument);
  EXPECT_THROW(sa::mel_spectrogram(y, 0), std::invalid_argument);
  y[7] = std::numeric_limits<float>::quiet_NaN();
  try {
    sa::mel_spectrogram(y, 16000);
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 7"), std::string::npos) << e.what();
  }
}

TEST(AudioSpectrum, ThreadsShareFftPlans) {
  // Plans are created under a mutex and shared; each call has its own buffers. Concurrent calls
  // (including first use of a new FFT size) must give the single-threaded result bit for bit.
  std::vector<float> y(40000);
  for (size_t i = 0; i < y.size(); ++i) y[i] = static_cast<float>(std::sin(0.01 * i) * std::cos(0.0007 * i * i));
  for (int n_fft : {1000, 1536}) {
    std::vector<Eigen::MatrixXd> results(4);
    std::vector<std::thread> threads;
    for (size_t i = 0; i < results.size(); ++i) {
      threads.emplace_back([&, i] { results[i] = sa::power_spectrogram(y, n_fft, 256); });
    }
    for (auto& t : threads) t.join();
    const Eigen::MatrixXd single = sa::power_spectrogram(y, n_fft, 256);
    for (const auto& r : results) EXPECT_TRUE(r == single) << n_fft;
  }
}
