// Fitted captures as BEAT2 takes: ids that carry the emotion, speech cut at the offset, the
// split csv, timecodes.
#include <gtest/gtest.h>

#include <sndfile.h>

#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"
#include "sh/mocap/layout.h"
#include "sh/mocap/take.h"
#include "sh/motion/emotions.h"
#include "sh/testing/testing.h"

namespace sh::mocap {
namespace {

TEST(Take, IdsCarryTheEmotionInBeat2Ranges) {
  TakeLabels l;
  l.speaker_name = "anna";
  l.emotion = motion::emotion_from_name("happiness");
  EXPECT_EQ(take_id(l), "1_anna_0_65_65");
  l.take = 9;  // happiness has 8 sentences (65-72): take 9 wraps to 66
  EXPECT_EQ(take_id(l), "1_anna_0_66_66");
  l.take = 0;
  l.emotion = motion::kEnthusiasm;
  const std::string id = take_id(l);
  EXPECT_EQ(id, "1_anna_0_119_119");
  // The names parse back to the same emotion, as data check and the clip loaders read them.
  for (int e = 0; e < motion::kNumEmotionLabels; ++e) {
    l.emotion = e;
    const auto name = datasets::parse_beat2_name(take_id(l));
    ASSERT_TRUE(name) << take_id(l);
    EXPECT_EQ(name->emotion, e) << take_id(l);
  }
  l.speaker_name = "anna_b";
  EXPECT_THROW(take_id(l), std::invalid_argument);
  l.speaker_name = "anna";
  l.emotion = 9;
  EXPECT_THROW(take_id(l), std::invalid_argument);
}

TEST(Take, MotiveStartTimesAndWavTimeReferences) {
  EXPECT_DOUBLE_EQ(*motive_start_time_of_day("2023-05-12 03.45.12.345 PM"), 15 * 3600 + 45 * 60 + 12.345);
  EXPECT_DOUBLE_EQ(*motive_start_time_of_day("2023-05-12 12.00.01.000 AM"), 1.0);
  EXPECT_DOUBLE_EQ(*motive_start_time_of_day("2023-05-12 09:30:00.5"), 9 * 3600 + 30 * 60 + 0.5);
  EXPECT_FALSE(motive_start_time_of_day("yesterday"));
  EXPECT_FALSE(motive_start_time_of_day("2023-05-12 25.00.00 PM"));

  const auto dir = testing::temp_dir("take_bext");
  io::Audio a;
  a.samples.assign(1600, 0.0f);
  io::write_wav(dir / "plain.wav", a);
  EXPECT_FALSE(wav_start_time_of_day(dir / "plain.wav"));
  // A Broadcast-WAV whose first sample is at 10:00:02 (time reference in samples since midnight).
  SF_INFO info{};
  info.samplerate = 16000;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* f = sf_open((dir / "bwf.wav").c_str(), SFM_WRITE, &info);
  ASSERT_NE(f, nullptr);
  SF_BROADCAST_INFO bext{};
  const unsigned long long ref = 16000ULL * (10 * 3600 + 2);
  bext.time_reference_low = static_cast<uint32_t>(ref & 0xFFFFFFFFu);
  bext.time_reference_high = static_cast<uint32_t>(ref >> 32);
  ASSERT_EQ(sf_command(f, SFC_SET_BROADCAST_INFO, &bext, sizeof bext), SF_TRUE);
  sf_write_float(f, a.samples.data(), static_cast<sf_count_t>(a.samples.size()));
  sf_close(f);
  EXPECT_DOUBLE_EQ(*wav_start_time_of_day(dir / "bwf.wav"), 10 * 3600 + 2.0);
  EXPECT_SH_ERROR(wav_start_time_of_day(dir / "none.wav"), "none.wav");
}

TEST(Take, SpeechIsCutAtTheOffsetAndTheSplitListed) {
  const auto dir = testing::temp_dir("take_write");
  // Speech: a ramp at 16 kHz, 2 s, so each sample says where it came from.
  io::Audio speech;
  for (int i = 0; i < 32000; ++i) speech.samples.push_back(static_cast<float>(i) / 32000.0f);
  io::write_wav(dir / "speech.wav", speech, io::WavEncoding::kFloat32);
  motion::Clip clip;
  clip.id = "1_anna_0_65_65";
  clip.fps = 30.0;
  clip.poses = motion::RowMatrixXd::Zero(30, motion::kPoseDims);  // 1 s
  clip.trans = motion::RowMatrixXd::Zero(30, 3);
  const auto out = dir / "takes";
  write_take(out, clip, dir / "speech.wav", 1.5);
  const io::Audio cut = io::read_wav(out / "wave16k" / "1_anna_0_65_65.wav");
  ASSERT_EQ(cut.samples.size(), 16000u);
  EXPECT_NEAR(cut.samples[0], 24000.0 / 32000.0, 1e-4);   // speech time 1.5 s
  EXPECT_NEAR(cut.samples[7999], 31999.0 / 32000.0, 1e-4);
  EXPECT_EQ(cut.samples[8000], 0.0f);                      // past the recording: silence
  EXPECT_TRUE(std::filesystem::exists(out / "smplxflame_30" / "1_anna_0_65_65.npz"));
  clip.id = "1_anna_0_119_119";
  write_take(out, clip, dir / "speech.wav", -0.5, "test");  // the capture started before the speech
  EXPECT_EQ(read_file(out / "train_test_split.csv"), "id,type\n1_anna_0_65_65,train\n1_anna_0_119_119,test\n");
  const io::Audio early = io::read_wav(out / "wave16k" / "1_anna_0_119_119.wav");
  EXPECT_EQ(early.samples[7999], 0.0f);
  EXPECT_NEAR(early.samples[8000], 0.0, 1e-4);
  EXPECT_NEAR(early.samples[8001], 1.0 / 32000.0, 1e-4);
  // Listed again, a take keeps one row (its new split).
  add_to_split_csv(out, "1_anna_0_65_65", "val");
  EXPECT_EQ(read_file(out / "train_test_split.csv"), "id,type\n1_anna_0_119_119,test\n1_anna_0_65_65,val\n");
  // A bad speech file leaves nothing written.
  write_file_atomic(dir / "bad.wav", "not a wav");
  clip.id = "1_anna_0_66_66";
  EXPECT_SH_ERROR(write_take(out, clip, dir / "bad.wav", 0.0), "bad.wav");
  EXPECT_FALSE(std::filesystem::exists(out / "smplxflame_30" / "1_anna_0_66_66.npz"));
}

TEST(Layout, VertexMarkersRideTheirHeaviestJointOnTheSkin) {
  const body::BodyModel& body = body::standin_body();
  ASSERT_TRUE(body.has_mesh());
  MarkerLayout l;
  l.name = "vertex-layout";
  l.skin_distance = 0.01;
  const int v = body.num_vertices() / 3;
  l.markers.push_back(MarkerSpec{"V", -1, -1, Eigen::Vector3d::Zero(), v});
  const ResolvedLayout r = resolve_layout(l, body);
  ASSERT_EQ(r.size(), 1);
  double best = -1;
  int heaviest = -1;
  for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(body.weights, v); it; ++it) {
    if (it.value() > best) best = it.value(), heaviest = static_cast<int>(it.col());
  }
  EXPECT_EQ(r.joint[0], heaviest);
  // At the rest pose the marker sits 1 cm off the vertex, away from its joint.
  const motion::RowMatrixXd at_rest = marker_positions(body, {}, r, motion::RowMatrixXd::Zero(1, motion::kPoseDims),
                                                       motion::RowMatrixXd::Zero(1, 3));
  const Eigen::Vector3d p = at_rest.row(0).transpose();
  const Eigen::Vector3d vertex = body.v_template.row(v).transpose();
  EXPECT_NEAR((p - vertex).norm(), 0.01, 1e-9);
  const Eigen::Vector3d joint = body.rest_joints.row(heaviest).transpose();
  EXPECT_GT((p - joint).norm(), (vertex - joint).norm());
}

}  // namespace
}  // namespace sh::mocap
