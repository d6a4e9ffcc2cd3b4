// Videos through ffmpeg: ffprobe sees an H.264 stream of the motion's length and an AAC stream of
// the speech's length; failures leave nothing behind.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "sh/body/model.h"
#include "sh/io/wav.h"
#include "sh/render/video.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using namespace sh::render;

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = p.find(':', start);
    const std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!dir.empty() && fs::exists(fs::path(dir) / program)) return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

std::string run_capture(const std::string& command) {
  std::string out;
  FILE* f = popen(command.c_str(), "r");
  if (!f) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  pclose(f);
  return out;
}

fs::path speech_wav(const fs::path& dir, double seconds) {
  sh::io::Audio a;
  a.sample_rate = 16000;
  a.samples.resize(static_cast<size_t>(seconds * 16000));
  for (size_t i = 0; i < a.samples.size(); ++i) a.samples[i] = 0.3f * std::sin(2 * 3.14159f * 220 * i / 16000.0f);
  const fs::path p = dir / "speech.wav";
  sh::io::write_wav(p, a);
  return p;
}

// The Must-show check: a rendered MP4 with audio has a video stream and an audio stream of the
// speech's duration.
TEST(Video, FfprobeShowsVideoAndAudioOfTheSpeechDuration) {
  if (!on_path("ffmpeg") || !on_path("ffprobe")) GTEST_SKIP() << "needs ffmpeg and ffprobe (Debian package ffmpeg)";
  const fs::path dir = sh::testing::temp_dir("video_ffprobe");
  const fs::path wav = speech_wav(dir, 1.6);
  const auto clip = sh::testing::render::standing_clip(30);  // 1.0 s
  const auto& model = sh::robot::g1_model();
  const auto robot = sh::testing::render::standing_robot(model, 50);  // 1.0 s
  const HumanFigure hf = make_human_figure(sh::body::standin_body());
  const RobotFigure rf = make_robot_figure(model);
  FrameOptions fo;
  fo.width = 192;
  fo.height = 108;
  Compositor comp(hf, rf, {Cell{"", &clip, &robot}}, fo);
  const fs::path mp4 = dir / "v.mp4";
  EncoderOptions enc;
  enc.audio = wav;
  int calls = 0;
  const VideoStats s = render_video(comp, mp4, enc, [&](int done, int total, double fps) {
    ++calls;
    EXPECT_EQ(total, 30);
    EXPECT_GT(fps, 0);
  });
  EXPECT_EQ(s.frames, 30);
  EXPECT_EQ(calls, 30);
  EXPECT_TRUE(s.audio);
  ASSERT_TRUE(fs::exists(mp4));
  // Nothing but the video (and the wav) is left in the folder: no temporaries, no logs.
  EXPECT_EQ(sh::testing::list_files(dir).size(), 2u);

  const std::string out = run_capture("ffprobe -v error -show_entries stream=codec_type,codec_name,duration,nb_frames "
                                      "-of json '" + mp4.string() + "'");
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j["streams"].size(), 2u) << out;
  int video = 0, audio = 0;
  for (const auto& st : j["streams"]) {
    const double dur = std::stod(st["duration"].get<std::string>());
    if (st["codec_type"] == "video") {
      ++video;
      EXPECT_EQ(st["codec_name"], "h264");
      EXPECT_NEAR(dur, 1.0, 0.05);
      EXPECT_EQ(st["nb_frames"], "30");
    } else if (st["codec_type"] == "audio") {
      ++audio;
      EXPECT_EQ(st["codec_name"], "aac");
      EXPECT_NEAR(dur, 1.6, 0.05) << "the speech's duration";
    }
  }
  EXPECT_EQ(video, 1);
  EXPECT_EQ(audio, 1);
}

TEST(Video, WriterRejectsBadInputNamingIt) {
  const fs::path dir = sh::testing::temp_dir("video_bad");
  EXPECT_SH_ERROR(VideoWriter(dir / "no_such_folder" / "v.mp4", 64, 48), "no_such_folder", "folder");
  EXPECT_SH_ERROR(VideoWriter(dir / "v.mp4", 65, 48), "v.mp4", "even");
  EncoderOptions enc;
  enc.audio = dir / "missing.wav";
  EXPECT_SH_ERROR(VideoWriter(dir / "v.mp4", 64, 48, enc), "missing.wav");
  enc.audio.clear();
  enc.ffmpeg = "sh-no-such-ffmpeg";
  EXPECT_SH_ERROR(VideoWriter(dir / "v.mp4", 64, 48, enc), "v.mp4", "cannot start");
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
}

TEST(Video, UnfinishedOrFailedVideoLeavesNothing) {
  if (!on_path("ffmpeg")) GTEST_SKIP() << "needs ffmpeg";
  const fs::path dir = sh::testing::temp_dir("video_unfinished");
  Image frame;
  frame.width = 64;
  frame.height = 48;
  frame.bgra.assign(64 * 48 * 4, 128);
  {
    VideoWriter w(dir / "v.mp4", 64, 48);
    w.add(frame);
    w.add(frame);
    // destroyed without finish(): an interrupted job
  }
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
  {
    VideoWriter w(dir / "v.mp4", 64, 48);
    Image wrong = frame;
    wrong.width = 32;
    EXPECT_SH_ERROR(w.add(wrong), "v.mp4", "32 x 48");
  }
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
  {
    VideoWriter w(dir / "v.mp4", 64, 48);
    w.add(frame);
    w.finish();
  }
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);
}

}  // namespace
