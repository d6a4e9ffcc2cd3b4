// soxr resampling: lengths, frequency and amplitude of a sine, alignment with the ideal signal.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <stdexcept>

#include "io_test_util.h"
#include "sh/io/wav.h"

namespace sh::io {
namespace {

Audio tone(int rate, double seconds, double freq, double amplitude) {
  Audio a;
  a.sample_rate = rate;
  const int n = static_cast<int>(std::lround(seconds * rate));
  for (int i = 0; i < n; ++i) a.samples.push_back(static_cast<float>(amplitude * std::sin(2 * M_PI * freq * i / rate)));
  return a;
}

// Amplitude of the component at `freq` over samples [begin, end) (a single DFT bin).
double amplitude_at(const std::vector<float>& s, int rate, double freq, int begin, int end) {
  std::complex<double> sum = 0.0;
  for (int i = begin; i < end; ++i) sum += double(s[i]) * std::polar(1.0, -2 * M_PI * freq * i / rate);
  return 2.0 * std::abs(sum) / (end - begin);
}

int zero_crossings(const std::vector<float>& s, int begin, int end) {
  int n = 0;
  for (int i = begin + 1; i < end; ++i) n += (s[i - 1] < 0) != (s[i] < 0);
  return n;
}

TEST(IoResample, Downsample22050To16000KeepsFrequencyAndAmplitude) {
  const Audio in = tone(22050, 1.0, 440.0, 0.5);
  const Audio out = resample(in, 16000);
  EXPECT_EQ(out.sample_rate, 16000);
  ASSERT_EQ(out.samples.size(), 16000u);  // ceil(22050 * 16000 / 22050)
  // 0.75 s in the middle holds exactly 330 periods, so the 440 Hz bin has no leakage.
  const int begin = 2000, end = 14000;
  EXPECT_NEAR(amplitude_at(out.samples, 16000, 440.0, begin, end), 0.5, 1e-4);
  EXPECT_LT(amplitude_at(out.samples, 16000, 400.0, begin, end), 0.01);
  EXPECT_LT(amplitude_at(out.samples, 16000, 480.0, begin, end), 0.01);
  EXPECT_NEAR(zero_crossings(out.samples, begin, end), 660, 1);
  // soxr compensates its filter delay: the output lines up with the ideal 16 kHz sine.
  double worst = 0.0;
  for (int i = begin; i < end; ++i) {
    worst = std::max(worst, std::abs(out.samples[i] - 0.5 * std::sin(2 * M_PI * 440.0 * i / 16000)));
  }
  EXPECT_LT(worst, 1e-5);  // measured 4.9e-7 (22050 -> 16000)
}

TEST(IoResample, UpsampleKeepsTheSignal) {
  const Audio in = tone(8000, 0.5, 1000.0, 0.7);
  const Audio out = resample(in, 16000);
  ASSERT_EQ(out.samples.size(), 8000u);
  double worst = 0.0;
  for (int i = 1000; i < 7000; ++i) {
    worst = std::max(worst, std::abs(out.samples[i] - 0.7 * std::sin(2 * M_PI * 1000.0 * i / 16000)));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(IoResample, FrequenciesAboveTheNewNyquistAreRemoved) {
  // 10 kHz survives at 22050 Hz but lies above 8 kHz, the Nyquist frequency of 16 kHz.
  const Audio out = resample(tone(22050, 1.0, 10000.0, 0.5), 16000);
  double energy = 0.0;
  for (int i = 2000; i < 14000; ++i) energy += double(out.samples[i]) * out.samples[i];
  EXPECT_LT(std::sqrt(energy / 12000), 1e-3);
}

TEST(IoResample, Lengths) {
  Audio in;
  in.sample_rate = 22050;
  in.samples.assign(1001, 0.25f);
  EXPECT_EQ(resample(in, 16000).samples.size(), 727u);  // ceil(1001 * 16000 / 22050) = ceil(726.35)
  in.sample_rate = 48000;
  in.samples.assign(48000 * 3, 0.0f);
  EXPECT_EQ(resample(in, 16000).samples.size(), 48000u);
  in.samples.clear();
  const Audio empty = resample(in, 16000);
  EXPECT_TRUE(empty.samples.empty());
  EXPECT_EQ(empty.sample_rate, 16000);
}

TEST(IoResample, SameRateIsIdentityAndBadRatesThrow) {
  const Audio in = tone(16000, 0.1, 300, 0.3);
  const Audio same = resample(in, 16000);
  EXPECT_EQ(same.samples, in.samples);
  EXPECT_THROW(resample(in, 0), std::invalid_argument);
  Audio bad = in;
  bad.sample_rate = -1;
  EXPECT_THROW(resample(bad, 16000), std::invalid_argument);
}

TEST(IoResample, ReadWav16kResamplesFiles) {
  const auto dir = sh::testing::temp_dir("resample_file");
  const Audio in = tone(44100, 0.5, 440.0, 0.5);
  write_wav(dir / "a.wav", in, WavEncoding::kFloat32);
  const Audio out = read_wav_16k(dir / "a.wav");
  EXPECT_EQ(out.sample_rate, 16000);
  EXPECT_EQ(out.samples.size(), 8000u);
  EXPECT_NEAR(amplitude_at(out.samples, 16000, 440.0, 1000, 7000), 0.5, 1e-3);  // 165 whole periods
}

}  // namespace
}  // namespace sh::io
