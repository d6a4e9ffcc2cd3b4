// Reading and writing BEAT2 npz clips: the real sample, exact round trips, numpy compatibility,
// the 333-d round trip, and every kind of bad file.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <limits>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "beat2_fixtures.h"
#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/io/npy.h"
#include "sh/io/wav.h"
#include "sh/motion/frame333.h"
#include "sh/motion/rotation.h"
#include "sh/testing/testing.h"

namespace sh::datasets {
namespace {
namespace fs = std::filesystem;
namespace fx = sh::testing::beat2;

// Runs `fn` and returns the sh::Error it throws (fails the test if it throws nothing else).
template <typename Fn>
Error expect_error(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected sh::Error";
  return Error("", "");
}

TEST(Beat2Npz, ReadsTheRealSample) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const motion::Clip c = read_beat2_npz(npz);
  EXPECT_EQ(c.id, "2_scott_0_1_1");
  EXPECT_EQ(c.frames(), 1906);
  EXPECT_EQ(c.poses.cols(), 165);
  EXPECT_EQ(c.trans.rows(), 1906);
  EXPECT_DOUBLE_EQ(c.fps, 30.0);
  EXPECT_NEAR(c.duration_s(), 63.5333, 1e-4);
  EXPECT_EQ(c.speaker, 2);
  EXPECT_EQ(c.speaker_name, "scott");
  EXPECT_STREQ(motion::emotion_name(c.emotion), "neutral");
  EXPECT_EQ(c.betas.size(), 300);
  EXPECT_NEAR(c.betas(0), 0.438, 1e-3);  // body-data-mocap.md 2.1
  EXPECT_NEAR(c.betas(1), 0.550, 1e-3);
  EXPECT_EQ(c.expressions.rows(), 1906);
  EXPECT_EQ(c.expressions.cols(), 100);
  EXPECT_EQ(c.gender, "neutral");
  EXPECT_EQ(c.model, "smplx2020");
  EXPECT_NEAR(c.trans(0, 1), 1.288, 1e-3);  // pelvis height, Y up
  EXPECT_EQ(fs::path(c.audio_path).filename(), "2_scott_0_1_1.wav");
}

TEST(Beat2Npz, WriteThenReadIsExact) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const motion::Clip a = read_beat2_npz(npz);
  const fs::path out = sh::testing::temp_dir("beat2_write") / "2_scott_0_1_1.npz";
  write_beat2_npz(out, a);
  const motion::Clip b = read_beat2_npz(out);
  EXPECT_EQ(b.frames(), a.frames());
  EXPECT_TRUE(b.poses == a.poses) << "poses (f4) must survive bit for bit";
  EXPECT_TRUE(b.trans == a.trans) << "trans (f8) must survive bit for bit";
  EXPECT_TRUE(b.betas == a.betas);
  EXPECT_TRUE(b.expressions == a.expressions);
  EXPECT_EQ(b.fps, a.fps);
  EXPECT_EQ(b.gender, a.gender);
  EXPECT_EQ(b.model, a.model);
  EXPECT_EQ(b.speaker, 2);

  // Same keys, dtypes, shapes and bytes per member as the original file.
  const io::NpzFile orig = io::read_npz(npz), mine = io::read_npz(out);
  ASSERT_EQ(orig.members.size(), mine.members.size());
  for (const auto& [key, arr] : orig.members) {
    ASSERT_TRUE(mine.has(key)) << key;
    const io::NpyArray& m = mine.at(key);
    EXPECT_EQ(m.dtype, arr.dtype) << key;
    EXPECT_EQ(m.shape, arr.shape) << key;
    if (arr.dtype != io::DType::kUnicode) {
      EXPECT_TRUE(m.data == arr.data) << key;
    }
  }
  EXPECT_EQ(mine.at("model").to_string(), "smplx2020");
}

TEST(Beat2Npz, WriteFillsBetasAndExpressionsAndRoundsToFloat32) {
  motion::Clip c = fx::make_clip("3_solomon_0_70_70", 12);
  c.betas.resize(0);
  c.expressions.resize(0, 0);
  c.poses(0, 0) = 0.1;  // not a float: comes back as float(0.1)
  const fs::path out = sh::testing::temp_dir("beat2_fill") / "3_solomon_0_70_70.npz";
  write_beat2_npz(out, c);
  const motion::Clip b = read_beat2_npz(out);
  EXPECT_EQ(b.betas.size(), 300);
  EXPECT_EQ(b.betas.norm(), 0.0);
  EXPECT_EQ(b.expressions.rows(), 12);
  EXPECT_EQ(b.expressions.cols(), 100);
  EXPECT_EQ(b.poses(0, 0), static_cast<double>(0.1f));
  EXPECT_TRUE(b.trans == c.trans);
  EXPECT_STREQ(motion::emotion_name(b.emotion), "happiness");
  EXPECT_EQ(b.audio_path, "");  // no wav beside it
}

TEST(Beat2Npz, WriteRejectsWhatBeat2CannotHold) {
  const fs::path dir = sh::testing::temp_dir("beat2_write_bad");
  motion::Clip c = fx::make_clip("x", 5);
  c.fps = 29.97;
  EXPECT_NE(std::string(expect_error([&] { write_beat2_npz(dir / "a.npz", c); }).what()).find("29.97"),
            std::string::npos);
  c = fx::make_clip("x", 5);
  c.trans.conservativeResize(4, 3);
  EXPECT_NE(expect_error([&] { write_beat2_npz(dir / "b.npz", c); }).problem().find("trans"), std::string::npos);
  EXPECT_TRUE(sh::testing::list_files(dir).empty()) << "nothing written on error";
}

TEST(Beat2Npz, NumpyReadsTheWrittenFile) {
  if (!fs::exists("/usr/bin/python3") || std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0) {
    GTEST_SKIP() << "needs /usr/bin/python3 with numpy";
  }
  const fs::path out = sh::testing::temp_dir("beat2_numpy") / "2_scott_0_1_1.npz";
  motion::Clip c = fx::make_clip("2_scott_0_1_1", 20);
  write_beat2_npz(out, c);
  const std::string cmd =
      "/usr/bin/python3 -c \"import numpy as np, sys; d = np.load(sys.argv[1]); "
      "print(' '.join('%s:%s:%s' % (k, d[k].dtype.str, d[k].shape) for k in sorted(d.files))); "
      "print(repr(float(d['poses'][3, 7])), repr(float(d['trans'][5, 2])), str(d['model']), int(d['mocap_frame_rate']))\" '" +
      out.string() + "'";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string text;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) text += buf;
  ASSERT_EQ(pclose(p), 0) << text;
  EXPECT_NE(text.find("betas:<f4:(300,) expressions:<f8:(20, 100) gender:<U7:() "
                      "mocap_frame_rate:<i4:() model:<U9:() poses:<f4:(20, 165) trans:<f8:(20, 3)"),
            std::string::npos)
      << text;
  // Python's repr is the shortest round-trip form; compare as numbers, not text.
  double py_pose = 0, py_trans = 0;
  const size_t nl = text.find('\n');
  ASSERT_EQ(std::sscanf(text.c_str() + nl + 1, "%lf %lf", &py_pose, &py_trans), 2) << text;
  EXPECT_EQ(py_pose, static_cast<double>(static_cast<float>(c.poses(3, 7))));
  EXPECT_EQ(py_trans, c.trans(5, 2));
  EXPECT_NE(text.find("smplx2020 30"), std::string::npos) << text;
}

// The Must-show: 165-d axis-angle -> 333-d -> back gives the same rotations and translation.
TEST(Beat2Npz, Frame333RoundTripOnTheRealClip) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const motion::Clip c = read_beat2_npz(npz);
  const motion::RowMatrixXd frames = motion::encode_frames(c.poses, c.trans);
  ASSERT_EQ(frames.rows(), 1906);
  ASSERT_EQ(frames.cols(), 333);
  const motion::DecodedFrames back = motion::decode_frames(frames, {c.trans(0, 0), c.trans(0, 2)});
  ASSERT_EQ(back.poses.rows(), 1906);
  ASSERT_EQ(back.poses.cols(), 165);
  double max_rot = 0, max_trans = 0;
  for (int t = 0; t < c.frames(); ++t) {
    for (int j = 0; j < 55; ++j) {
      const Eigen::Vector3d a = c.poses.row(t).segment<3>(3 * j).transpose();
      const Eigen::Vector3d b = back.poses.row(t).segment<3>(3 * j).transpose();
      const double d = (motion::axis_angle_to_matrix(a) - motion::axis_angle_to_matrix(b)).cwiseAbs().maxCoeff();
      max_rot = std::max(max_rot, d);
    }
    max_trans = std::max(max_trans, (c.trans.row(t) - back.trans.row(t)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_rot, 1e-5);
  EXPECT_LT(max_trans, 1e-6);
  RecordProperty("max_rotation_matrix_error", std::to_string(max_rot));
  RecordProperty("max_translation_error_m", std::to_string(max_trans));
  std::printf("333-d round trip over 1906 frames: max |dR| = %.3g, max |dtrans| = %.3g m\n", max_rot, max_trans);
}

TEST(Beat2Npz, AcceptsAmassFrameRateKey) {
  const fs::path p = sh::testing::temp_dir("beat2_amass") / "walk.npz";
  io::NpzMembers m = fx::beat2_members(fx::make_clip("walk", 8));
  m.erase("mocap_frame_rate");
  m["mocap_framerate"] = io::make_scalar(120, io::DType::kF8);
  m.erase("expressions");
  io::write_npz(p, m, true);
  const motion::Clip c = read_beat2_npz(p);
  EXPECT_EQ(c.fps, 120.0);
  EXPECT_EQ(c.expressions.size(), 0);
  EXPECT_EQ(c.speaker, -1);  // the name is not BEAT2's
  EXPECT_EQ(c.emotion, motion::kUnknownEmotion);
}

// ---- bad input: each a clear sh::Error naming the file and the problem ----

TEST(Beat2NpzBad, EmptyFile) {
  const fs::path p = sh::testing::temp_dir("bad_empty") / "2_scott_0_1_1.npz";
  fx::write_empty_npz(p);
  const Error e = expect_error([&] { read_beat2_npz(p); });
  EXPECT_NE(e.path().find(p.string()), std::string::npos) << e.what();
  EXPECT_FALSE(e.problem().empty());
}

TEST(Beat2NpzBad, TruncatedFile) {
  const fs::path p = sh::testing::temp_dir("bad_trunc") / "2_scott_0_1_1.npz";
  fx::write_truncated_npz(p);
  const Error e = expect_error([&] { read_beat2_npz(p); });
  EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  EXPECT_FALSE(e.problem().empty());
}

TEST(Beat2NpzBad, PosesOfTheWrongShape) {
  const fs::path p = sh::testing::temp_dir("bad_shape") / "x.npz";
  fx::write_wrong_shape_npz(p);
  const Error e = expect_error([&] { read_beat2_npz(p); });
  EXPECT_EQ(std::string(e.what()), p.string() + ": array 'poses' has shape (10, 163), expected (T, 165)");
}

TEST(Beat2NpzBad, NanInPoses) {
  const fs::path p = sh::testing::temp_dir("bad_nan") / "x.npz";
  fx::write_nan_npz(p, 3);
  const Error e = expect_error([&] { read_beat2_npz(p); });
  EXPECT_EQ(std::string(e.what()), p.string() + ": 'poses' has NaN at frame 3");
}

TEST(Beat2NpzBad, InfinityInTrans) {
  const fs::path p = sh::testing::temp_dir("bad_inf") / "x.npz";
  motion::Clip c = fx::make_clip("x", 10);
  c.trans(6, 1) = std::numeric_limits<double>::infinity();
  io::write_npz(p, fx::beat2_members(c), false);
  EXPECT_EQ(std::string(expect_error([&] { read_beat2_npz(p); }).what()),
            p.string() + ": 'trans' has an infinite value at frame 6");
}

TEST(Beat2NpzBad, PathDoesNotExist) {
  const fs::path p = sh::testing::temp_dir("bad_missing") / "nothing_here.npz";
  const Error e = expect_error([&] { read_beat2_npz(p); });
  EXPECT_NE(std::string(e.what()).find("nothing_here.npz"), std::string::npos) << e.what();
}

TEST(Beat2NpzBad, MissingKeysAndOtherShapes) {
  const fs::path dir = sh::testing::temp_dir("bad_keys");
  const motion::Clip c = fx::make_clip("x", 10);
  struct Case {
    const char* file;
    std::function<void(io::NpzMembers&)> edit;
    const char* says;
  };
  const Case cases[] = {
      {"no_trans.npz", [](io::NpzMembers& m) { m.erase("trans"); }, "missing array 'trans'"},
      {"no_poses.npz", [](io::NpzMembers& m) { m.erase("poses"); }, "missing array 'poses'"},
      {"no_betas.npz", [](io::NpzMembers& m) { m.erase("betas"); }, "missing array 'betas'"},
      {"no_rate.npz", [](io::NpzMembers& m) { m.erase("mocap_frame_rate"); }, "missing array 'mocap_frame_rate'"},
      {"zero_rate.npz", [](io::NpzMembers& m) { m["mocap_frame_rate"] = io::make_scalar(0, io::DType::kI4); },
       "'mocap_frame_rate' is 0"},
      {"short_trans.npz",
       [](io::NpzMembers& m) { m["trans"] = io::make_array(motion::RowMatrixXd::Zero(9, 3), io::DType::kF8); },
       "array 'trans' has shape (9, 3), expected (T, 3) with T = 10"},
      {"betas_2d.npz",
       [](io::NpzMembers& m) { m["betas"] = io::make_array(motion::RowMatrixXd::Zero(2, 150)); },
       "array 'betas' has shape (2, 150), expected (N,)"},
      {"expr_rows.npz",
       [](io::NpzMembers& m) { m["expressions"] = io::make_array(motion::RowMatrixXd::Zero(4, 100), io::DType::kF8); },
       "array 'expressions' has shape (4, 100)"},
      {"no_frames.npz",
       [](io::NpzMembers& m) {
         m["poses"] = io::make_array(motion::RowMatrixXd::Zero(0, 165));
         m["trans"] = io::make_array(motion::RowMatrixXd::Zero(0, 3), io::DType::kF8);
         m.erase("expressions");
       },
       "0 frames"},
      {"text_poses.npz", [](io::NpzMembers& m) { m["poses"] = io::make_string("oops"); }, "'poses'"},
  };
  for (const Case& k : cases) {
    io::NpzMembers m = fx::beat2_members(c);
    k.edit(m);
    const fs::path p = dir / k.file;
    io::write_npz(p, m, false);
    const Error e = expect_error([&] { read_beat2_npz(p); });
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << k.file << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(k.says), std::string::npos) << k.file << ": " << e.what();
  }
}

TEST(Beat2NpzBad, WavThatIsReallyAnMp3) {
  const fs::path p = sh::testing::temp_dir("bad_mp3") / "2_scott_0_103_103.wav";
  if (!fx::write_mp3_as_wav(p)) GTEST_SKIP() << "needs /usr/bin/ffmpeg with libmp3lame";
  const Error e = expect_error([&] { io::probe_wav(p); });
  EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  EXPECT_FALSE(e.problem().empty());
  const Error e2 = expect_error([&] { io::read_wav(p); });
  EXPECT_NE(std::string(e2.what()).find(p.string()), std::string::npos) << e2.what();
}

}  // namespace
}  // namespace sh::datasets
