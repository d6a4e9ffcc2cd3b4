// WAV reading and writing through libsndfile, checked against bytes the tests decode or make
// themselves, and the real BEAT2 recordings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "io_test_util.h"
#include "sh/io/wav.h"

namespace sh::io {
namespace {

using test::put_raw;

std::vector<float> sine(int n, double freq, double rate, double amplitude) {
  std::vector<float> s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) s[i] = static_cast<float>(amplitude * std::sin(2 * M_PI * freq * i / rate));
  return s;
}

struct RealWav {
  const char* name;
  const char* encoding;
  int bytes_per_sample;
};

TEST(IoWav, ReadsTheRealBeat2Recordings) {
  for (const RealWav& w : {RealWav{"beat2-sample/2_scott_0_1_1.wav", "float32", 4},
                           RealWav{"beat2-sample/2_scott_0_2_2.wav", "pcm16", 2},
                           RealWav{"beat2-sample/2_scott_0_3_3.wav", "pcm16", 2}}) {
    SCOPED_TRACE(w.name);
    SH_REQUIRE_SHARED(path, w.name);
    const std::string raw = test::read_bytes(path);
    const std::string data = test::wav_data_chunk(raw);
    ASSERT_FALSE(data.empty());
    const long long frames = static_cast<long long>(data.size()) / w.bytes_per_sample;

    const WavInfo info = probe_wav(path);
    EXPECT_EQ(info.sample_rate, 16000);
    EXPECT_EQ(info.channels, 1);
    EXPECT_EQ(info.encoding, w.encoding);
    EXPECT_EQ(info.frames, frames);

    const Audio audio = read_wav(path);
    EXPECT_EQ(audio.sample_rate, 16000);
    ASSERT_EQ(static_cast<long long>(audio.samples.size()), frames);
    EXPECT_NEAR(audio.duration_s(), info.duration_s(), 1e-12);
    // Every sample against our own decoding of the data chunk.
    double energy = 0.0;
    for (long long i = 0; i < frames; ++i) {
      float expected = 0.0f;
      if (w.bytes_per_sample == 2) {
        int16_t v;
        std::memcpy(&v, data.data() + 2 * i, 2);
        expected = static_cast<float>(v) / 32768.0f;
      } else {
        std::memcpy(&expected, data.data() + 4 * i, 4);
      }
      ASSERT_EQ(audio.samples[i], expected) << "sample " << i;
      energy += double(expected) * expected;
    }
    EXPECT_GT(std::sqrt(energy / frames), 1e-3);  // speech, not silence
  }
}

TEST(IoWav, RoundTripEveryEncoding) {
  const auto dir = sh::testing::temp_dir("wav_round_trip");
  Audio audio;
  audio.sample_rate = 16000;
  audio.samples = sine(4000, 220.0, 16000.0, 0.8);
  audio.samples.insert(audio.samples.end(), {1.0f, -1.0f, 0.0f, 1e-4f, -0.999f});
  struct Case {
    WavEncoding encoding;
    const char* name;
    double tolerance;
  };
  for (const Case& c : {Case{WavEncoding::kPcm16, "pcm16", 1.5 / 32768}, Case{WavEncoding::kPcm32, "pcm32", 1e-7},
                        Case{WavEncoding::kFloat32, "float32", 0.0}}) {
    SCOPED_TRACE(c.name);
    const auto path = dir / (std::string(c.name) + ".wav");
    write_wav(path, audio, c.encoding);
    const WavInfo info = probe_wav(path);
    EXPECT_EQ(info.encoding, c.name);
    EXPECT_EQ(info.sample_rate, 16000);
    EXPECT_EQ(info.channels, 1);
    EXPECT_EQ(info.frames, static_cast<long long>(audio.samples.size()));
    const Audio back = read_wav(path);
    ASSERT_EQ(back.samples.size(), audio.samples.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < audio.samples.size(); ++i) {
      worst = std::max(worst, std::abs(double(back.samples[i]) - audio.samples[i]));
    }
    EXPECT_LE(worst, c.tolerance);
  }
  EXPECT_EQ(sh::testing::list_files(dir).size(), 3u);  // no temp files left
}

TEST(IoWav, PcmClipsAndFloatDoesNot) {
  const auto dir = sh::testing::temp_dir("wav_clip");
  Audio audio;
  audio.sample_rate = 8000;
  audio.samples = {1.5f, -2.0f, 0.5f, std::nanf("")};
  write_wav(dir / "p.wav", audio, WavEncoding::kPcm16);
  const Audio p = read_wav(dir / "p.wav");
  ASSERT_EQ(p.samples.size(), 4u);
  EXPECT_NEAR(p.samples[0], 1.0f, 1e-4);
  EXPECT_NEAR(p.samples[1], -1.0f, 1e-4);
  EXPECT_NEAR(p.samples[2], 0.5f, 1e-4);
  EXPECT_EQ(p.samples[3], 0.0f);
  write_wav(dir / "f.wav", audio, WavEncoding::kFloat32);
  const Audio f = read_wav(dir / "f.wav");
  EXPECT_EQ(f.samples[0], 1.5f);
  EXPECT_EQ(f.samples[1], -2.0f);
  EXPECT_EQ(p.sample_rate, 8000);
}

TEST(IoWav, EmptyAudioRoundTrips) {
  const auto dir = sh::testing::temp_dir("wav_empty_audio");
  Audio audio;
  audio.sample_rate = 16000;
  write_wav(dir / "e.wav", audio);
  EXPECT_EQ(probe_wav(dir / "e.wav").frames, 0);
  EXPECT_TRUE(read_wav(dir / "e.wav").samples.empty());
}

TEST(IoWav, StereoIsMixedToMono) {
  const auto dir = sh::testing::temp_dir("wav_stereo");
  std::string pcm;
  std::vector<float> expected;
  for (int i = 0; i < 1000; ++i) {
    const int16_t left = static_cast<int16_t>((i * 97) % 30000 - 15000);
    const int16_t right = static_cast<int16_t>(-(i * 13) % 20000);
    put_raw(pcm, left);
    put_raw(pcm, right);
    expected.push_back((left / 32768.0f + right / 32768.0f) / 2);
  }
  test::write_bytes(dir / "s.wav", test::make_wav(44100, 2, 16, 1, pcm));
  const WavInfo info = probe_wav(dir / "s.wav");
  EXPECT_EQ(info.channels, 2);
  EXPECT_EQ(info.sample_rate, 44100);
  EXPECT_EQ(info.frames, 1000);
  const Audio a = read_wav(dir / "s.wav");
  EXPECT_EQ(a.sample_rate, 44100);
  ASSERT_EQ(a.samples.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_NEAR(a.samples[i], expected[i], 1e-6) << i;
}

TEST(IoWav, ReadsEverySampleFormat) {
  const auto dir = sh::testing::temp_dir("wav_formats");
  const std::vector<double> values{0.0, 0.5, -0.5, 0.25, -1.0, 0.999};
  // 24-bit PCM.
  {
    std::string pcm;
    for (double v : values) {
      const int32_t q = static_cast<int32_t>(std::lround(v * 8388608.0 > 8388607 ? 8388607 : v * 8388608.0));
      pcm.push_back(static_cast<char>(q & 0xFF));
      pcm.push_back(static_cast<char>((q >> 8) & 0xFF));
      pcm.push_back(static_cast<char>((q >> 16) & 0xFF));
    }
    test::write_bytes(dir / "i24.wav", test::make_wav(16000, 1, 24, 1, pcm));
    EXPECT_EQ(probe_wav(dir / "i24.wav").encoding, "pcm24");
    const Audio a = read_wav(dir / "i24.wav");
    ASSERT_EQ(a.samples.size(), values.size());
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_NEAR(a.samples[i], values[i], 2e-7);
  }
  // 32-bit PCM.
  {
    std::string pcm;
    for (double v : values) put_raw(pcm, static_cast<int32_t>(std::max(-2147483648.0, std::min(2147483647.0, v * 2147483648.0))));
    test::write_bytes(dir / "i32.wav", test::make_wav(16000, 1, 32, 1, pcm));
    EXPECT_EQ(probe_wav(dir / "i32.wav").encoding, "pcm32");
    const Audio a = read_wav(dir / "i32.wav");
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_NEAR(a.samples[i], values[i], 1e-7);
  }
  // 64-bit float.
  {
    std::string pcm;
    for (double v : values) put_raw(pcm, v);
    test::write_bytes(dir / "f64.wav", test::make_wav(16000, 1, 64, 3, pcm));
    EXPECT_EQ(probe_wav(dir / "f64.wav").encoding, "float64");
    const Audio a = read_wav(dir / "f64.wav");
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(a.samples[i], static_cast<float>(values[i]));
  }
  // WAVE_FORMAT_EXTENSIBLE, 3 channels of float32: the mean of (v, 2v, -v) is 2v/3.
  {
    std::string pcm;
    for (double v : values) {
      put_raw(pcm, static_cast<float>(v));
      put_raw(pcm, static_cast<float>(2 * v));
      put_raw(pcm, static_cast<float>(-v));
    }
    test::write_bytes(dir / "ext.wav", test::make_wav(48000, 3, 32, 3, pcm, /*extensible=*/true));
    const WavInfo info = probe_wav(dir / "ext.wav");
    EXPECT_EQ(info.channels, 3);
    EXPECT_EQ(info.encoding, "float32");
    const Audio a = read_wav(dir / "ext.wav");
    EXPECT_EQ(a.sample_rate, 48000);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_NEAR(a.samples[i], 2 * values[i] / 3, 1e-6);
  }
}

// Makes `name` with ffmpeg from a generated tone; false if ffmpeg is missing or fails.
bool ffmpeg_make(const std::filesystem::path& out, const std::vector<std::string>& format_args) {
  if (!test::have_program("/usr/bin/ffmpeg")) return false;
  std::vector<std::string> args{"-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                                "-f", "lavfi", "-i", "sine=frequency=440:duration=0.5:sample_rate=16000"};
  args.insert(args.end(), format_args.begin(), format_args.end());
  args.push_back(out.string());
  return sh::testing::run_tool("/usr/bin/ffmpeg", args).exit_code == 0 && std::filesystem::exists(out);
}

TEST(IoWav, Mp3NamedWavIsRejected) {
  const auto dir = sh::testing::temp_dir("wav_mp3");
  const auto path = dir / "speech.wav";
  if (!ffmpeg_make(path, {"-c:a", "libmp3lame", "-f", "mp3"})) GTEST_SKIP() << "needs ffmpeg with an MP3 encoder";
  EXPECT_SH_ERROR(read_wav(path), path.string() + ": not a WAV file (it is MP3)");
  EXPECT_SH_ERROR(probe_wav(path), path.string() + ": not a WAV file (it is MP3)");
}

// The other way round: a real WAV container whose samples are MPEG audio (format tag 0x55).
// libsndfile decodes it, so it is a WAV like any other, with its encoding named.
TEST(IoWav, Mp3InsideAWavContainerIsDecoded) {
  const auto dir = sh::testing::temp_dir("wav_mp3_inside");
  const auto path = dir / "inside.wav";
  if (!ffmpeg_make(path, {"-c:a", "libmp3lame", "-f", "wav"})) GTEST_SKIP() << "needs ffmpeg with an MP3 encoder";
  EXPECT_EQ(test::read_bytes(path).substr(0, 4), "RIFF");
  const WavInfo info = probe_wav(path);
  EXPECT_EQ(info.encoding, "mp3");
  const Audio a = read_wav(path);
  EXPECT_EQ(a.sample_rate, 16000);
  // 0.5 s of tone plus the codec's padding.
  EXPECT_GT(a.duration_s(), 0.45);
  EXPECT_LT(a.duration_s(), 0.65);
}

TEST(IoWav, FlacAndOggNamedWavAreRejected) {
  const auto dir = sh::testing::temp_dir("wav_flac");
  const auto flac = dir / "a.wav";
  if (!ffmpeg_make(flac, {"-c:a", "flac", "-f", "flac"})) GTEST_SKIP() << "needs ffmpeg with FLAC";
  EXPECT_SH_ERROR(read_wav(flac), flac.string() + ": not a WAV file (it is FLAC)");
  const auto ogg = dir / "b.wav";
  if (!ffmpeg_make(ogg, {"-c:a", "libvorbis", "-f", "ogg"})) GTEST_SKIP() << "needs ffmpeg with Vorbis";
  EXPECT_SH_ERROR(read_wav(ogg), ogg.string() + ": not a WAV file (it is Ogg");
}

TEST(IoWav, MissingEmptyAndGarbageFilesAreErrors) {
  const auto dir = sh::testing::temp_dir("wav_bad");
  EXPECT_SH_ERROR(read_wav(dir / "none.wav"), (dir / "none.wav").string() + ": ");
  EXPECT_SH_ERROR(probe_wav(dir / "none.wav"), (dir / "none.wav").string() + ": ");
  test::write_bytes(dir / "empty.wav", "");
  EXPECT_SH_ERROR(read_wav(dir / "empty.wav"), (dir / "empty.wav").string() + ": ", "empty");
  test::write_bytes(dir / "text.wav", "just some text that is not audio at all, long enough to sniff\n");
  EXPECT_SH_ERROR(read_wav(dir / "text.wav"), (dir / "text.wav").string() + ": not a WAV file");
}

TEST(IoWav, TruncatedHeaderIsAnError) {
  const auto dir = sh::testing::temp_dir("wav_truncated_header");
  Audio audio;
  audio.samples = sine(1000, 300, 16000, 0.5);
  write_wav(dir / "ok.wav", audio);
  const std::string ok = test::read_bytes(dir / "ok.wav");
  for (std::size_t n : {4u, 12u, 20u, 30u}) {
    SCOPED_TRACE(std::to_string(n) + " bytes");
    test::write_bytes(dir / "cut.wav", ok.substr(0, n));
    EXPECT_SH_ERROR(read_wav(dir / "cut.wav"), (dir / "cut.wav").string() + ": ");
  }
}

// A data chunk cut short (an interrupted copy) reads as the samples that are there: libsndfile
// clamps the header's length to the file. What must hold is that nothing crashes and the
// samples that are present are right.
TEST(IoWav, TruncatedDataReadsWhatIsThere) {
  const auto dir = sh::testing::temp_dir("wav_truncated_data");
  Audio audio;
  audio.samples = sine(10000, 300, 16000, 0.5);
  write_wav(dir / "ok.wav", audio, WavEncoding::kFloat32);
  const std::string ok = test::read_bytes(dir / "ok.wav");
  test::write_bytes(dir / "half.wav", ok.substr(0, ok.size() / 2));
  const Audio half = read_wav(dir / "half.wav");
  EXPECT_GT(half.samples.size(), 4900u);
  EXPECT_LT(half.samples.size(), 5000u);
  for (std::size_t i = 0; i < half.samples.size(); ++i) ASSERT_EQ(half.samples[i], audio.samples[i]);
}

TEST(IoWav, WriteErrorsLeaveNothingBehind) {
  const auto dir = sh::testing::temp_dir("wav_write_errors");
  Audio audio;
  audio.sample_rate = 0;
  audio.samples = {0.1f};
  EXPECT_SH_ERROR(write_wav(dir / "x.wav", audio), (dir / "x.wav").string(), "sample rate");
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
}

}  // namespace
}  // namespace sh::io
