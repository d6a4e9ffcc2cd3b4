// Cross-check against a second, independent implementation of the same pipeline in numpy/scipy
// (tests/audio/onset_reference.py: scipy's Hann window, numpy's FFT, vectorised mel weights, a
// literal peak picker). Skips when /usr/bin/python3 with numpy and scipy is not available.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "audio_test_util.h"
#include "sh/audio/onset.h"
#include "sh/io/wav.h"
#include "sh/testing/testing.h"

namespace fs = std::filesystem;
namespace sa = sh::audio;
namespace st = sh::audio::testing;

namespace {

std::string python() { return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3"; }

bool have_numpy_scipy() {
  static const bool ok =
      std::system((python() + " -c 'import numpy, scipy.signal' >/dev/null 2>&1").c_str()) == 0;
  return ok;
}

struct Reference {
  std::vector<double> envelope;
  std::vector<int> onsets;
};

Reference run_reference(const std::vector<float>& y, const std::string& name) {
  const fs::path dir = sh::testing::temp_dir("audio_reference_" + name);
  const fs::path in = dir / "in.f32", out = dir / "out";
  {
    std::ofstream f(in, std::ios::binary);
    f.write(reinterpret_cast<const char*>(y.data()), static_cast<std::streamsize>(y.size() * sizeof(float)));
  }
  const fs::path script = fs::path(__FILE__).parent_path() / "onset_reference.py";
  const std::string cmd = python() + " '" + script.string() + "' '" + in.string() + "' 16000 '" + out.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  Reference r;
  std::ifstream env(out.string() + ".env.f64", std::ios::binary);
  double v;
  while (env.read(reinterpret_cast<char*>(&v), sizeof v)) r.envelope.push_back(v);
  std::ifstream on(out.string() + ".onsets.txt");
  int j;
  while (on >> j) r.onsets.push_back(j);
  return r;
}

void compare(const std::vector<float>& y, const std::string& name) {
  const sa::Onsets o = sa::detect_onsets(y, 16000);
  const Reference ref = run_reference(y, name);
  ASSERT_EQ(ref.envelope.size(), o.envelope.size()) << name;
  double peak = 0.0, worst = 0.0;
  for (double v : ref.envelope) peak = std::max(peak, v);
  for (size_t i = 0; i < o.envelope.size(); ++i) worst = std::max(worst, std::fabs(o.envelope[i] - ref.envelope[i]));
  std::cout << name << ": envelope max |C++ - numpy| = " << worst << " (peak " << peak << "), onsets "
            << o.frames.size() << " vs " << ref.onsets.size() << "\n";
  EXPECT_LT(worst, 1e-4 * peak) << name;
  EXPECT_EQ(o.frames, ref.onsets) << name;
}

}  // namespace

TEST(AudioReference, SyntheticMatchesNumpy) {
  if (!have_numpy_scipy()) GTEST_SKIP() << "needs python3 with numpy and scipy";
  compare(st::make_stimulus(st::Event::kBurst, 12.0, 0.3, 0.05, 0.8, 1e-3, 31).samples, "bursts");
  compare(st::make_stimulus(st::Event::kTone, 12.0, 0.5, 0.05, 0.8, 1e-4, 32).samples, "tones");
}

TEST(AudioReference, Beat2SpeechMatchesNumpy) {
  if (!have_numpy_scipy()) GTEST_SKIP() << "needs python3 with numpy and scipy";
  SH_REQUIRE_SHARED(path, "beat2-sample/2_scott_0_2_2.wav");
  compare(sh::io::read_wav(path).samples, "2_scott_0_2_2");
}
