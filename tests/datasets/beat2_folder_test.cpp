// Scanning and checking BEAT2 folders: a BEAT2-layout folder built here, the real flat sample,
// and folders with every kind of problem (all reported, none stopping the check).
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "beat2_fixtures.h"
#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/testing/testing.h"

namespace sh::datasets {
namespace {
namespace fs = std::filesystem;
namespace fx = sh::testing::beat2;
using nlohmann::json;

// smplxflame_30/, wave16k/, textgrid/, train_test_split.csv as BEAT2 ships them, with one clip
// of each kind: paired (test), paired (train), audio only (val), motion only (not in the csv),
// and a csv id with no files.
fs::path make_beat2_layout(const std::string& name) {
  const fs::path root = sh::testing::temp_dir(name);
  write_beat2_npz(root / "smplxflame_30" / "2_scott_0_1_1.npz", fx::make_clip("a", 60, 1));
  write_beat2_npz(root / "smplxflame_30" / "2_scott_0_65_65.npz", fx::make_clip("b", 90, 2));
  write_beat2_npz(root / "smplxflame_30" / "2_scott_1_5_5.npz", fx::make_clip("c", 30, 3));
  fx::write_bytes(root / "smplxflame_30" / ".2_scott_0_2_2.npz", "hidden temporaries are not data");
  fx::write_pcm16_wav(root / "wave16k" / "2_scott_0_1_1.wav", 2.3);
  fx::write_pcm16_wav(root / "wave16k" / "2_scott_0_65_65.wav", 3.0);
  fx::write_pcm16_wav(root / "wave16k" / "2_scott_0_73_73.wav", 1.0);
  fx::write_textgrid(root / "textgrid" / "2_scott_0_1_1.TextGrid", 2.3);
  fx::write_bytes(root / "weights" / "vocab.pkl", "not scanned");
  fx::write_bytes(root / "train_test_split.csv",
                  "id,type\n2_scott_0_1_1,test\r\n2_scott_0_65_65,train\n2_scott_0_73_73,val\n"
                  "2_scott_0_99_99,train\n\n");
  return root;
}

const json& clip_by_id(const json& report, const std::string& id) {
  for (const auto& c : report["clips"]) {
    if (c["id"] == id) return c;
  }
  static const json none;
  ADD_FAILURE() << "no clip " << id;
  return none;
}

bool has_problem(const json& report, const std::string& file_part, const std::string& text) {
  for (const auto& p : report["problems"]) {
    if (p["file"].get<std::string>().find(file_part) != std::string::npos &&
        p["problem"].get<std::string>().find(text) != std::string::npos) {
      return true;
    }
  }
  return false;
}

TEST(Beat2Scan, Beat2LayoutPairsByStemAndReadsTheSplit) {
  const fs::path root = make_beat2_layout("scan_layout");
  const Beat2Folder f = scan_beat2(root);
  EXPECT_TRUE(f.layout_beat2);
  EXPECT_EQ(f.split_csv, root / "train_test_split.csv");
  ASSERT_EQ(f.clips.size(), 4u);
  EXPECT_EQ(f.clips[0].id, "2_scott_0_1_1");
  EXPECT_EQ(f.clips[1].id, "2_scott_0_65_65");
  EXPECT_EQ(f.clips[2].id, "2_scott_0_73_73");
  EXPECT_EQ(f.clips[3].id, "2_scott_1_5_5");
  EXPECT_EQ(f.clips[0].split, "test");
  EXPECT_EQ(f.clips[1].split, "train");
  EXPECT_EQ(f.clips[2].split, "val");
  EXPECT_EQ(f.clips[3].split, "");
  EXPECT_EQ(f.clips[0].motion, root / "smplxflame_30" / "2_scott_0_1_1.npz");
  EXPECT_EQ(f.clips[0].audio, root / "wave16k" / "2_scott_0_1_1.wav");
  EXPECT_EQ(f.clips[0].textgrid, root / "textgrid" / "2_scott_0_1_1.TextGrid");
  EXPECT_TRUE(f.clips[1].textgrid.empty());
  EXPECT_TRUE(f.clips[2].motion.empty());
  EXPECT_TRUE(f.clips[3].audio.empty());
  EXPECT_EQ(f.clips[1].name.emotion, 1);  // happiness
  EXPECT_EQ(f.clips[3].name.recording_type, 1);
  ASSERT_EQ(f.listed_without_files.size(), 1u);
  EXPECT_EQ(f.listed_without_files[0], "2_scott_0_99_99");
}

TEST(Beat2Scan, FlatRealSample) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const Beat2Folder f = scan_beat2(npz.parent_path());
  EXPECT_FALSE(f.layout_beat2);
  EXPECT_TRUE(f.split_csv.empty());
  ASSERT_EQ(f.clips.size(), 3u);
  EXPECT_EQ(f.clips[0].id, "2_scott_0_1_1");
  EXPECT_FALSE(f.clips[0].motion.empty());
  EXPECT_FALSE(f.clips[0].audio.empty());
  EXPECT_EQ(f.clips[1].id, "2_scott_0_2_2");
  EXPECT_TRUE(f.clips[1].motion.empty());
  EXPECT_EQ(f.clips[2].id, "2_scott_0_3_3");
  for (const auto& c : f.clips) {
    EXPECT_EQ(c.name.speaker, 2);
    EXPECT_EQ(c.name.emotion, 0);
  }
}

TEST(Beat2Scan, ClipsInSpeakerAndSentenceOrder) {
  const fs::path dir = sh::testing::temp_dir("scan_order");
  for (const char* stem : {"2_scott_0_10_10", "10_kieks_0_1_1", "2_scott_0_9_9", "2_scott_0_103_103",
                           "2_scott_0_1_1", "notes"}) {
    fx::write_pcm16_wav(dir / (std::string(stem) + ".wav"), 0.1);
  }
  const Beat2Folder f = scan_beat2(dir);
  std::vector<std::string> ids;
  for (const auto& c : f.clips) ids.push_back(c.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"2_scott_0_1_1", "2_scott_0_9_9", "2_scott_0_10_10",
                                           "2_scott_0_103_103", "10_kieks_0_1_1", "notes"}));
}

TEST(Beat2Scan, MissingFolderAndFileAreErrors) {
  const fs::path dir = sh::testing::temp_dir("scan_missing");
  try {
    scan_beat2(dir / "nope");
    FAIL() << "expected sh::Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "nope").string() + ": folder does not exist");
  }
  fx::write_bytes(dir / "file.npz", "x");
  try {
    scan_beat2(dir / "file.npz");
    FAIL() << "expected sh::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.problem(), "not a folder");
  }
}

TEST(Beat2Scan, MalformedCsvNamesTheLine) {
  const struct {
    const char* text;
    const char* says;
  } cases[] = {
      {"name,split\na,train\n", "line 1: header is 'name,split', expected 'id,type'"},
      {"id,type\n2_scott_0_1_1,train\n2_scott_0_2_2\n", "line 3: expected 'id,type'"},
      {"id,type\n2_scott_0_1_1,holdout\n", "line 2: type 'holdout'"},
      {"id,type\n2_scott_0_1_1,train\n2_scott_0_1_1,test\n", "line 3: id '2_scott_0_1_1' is listed twice"},
      {"", "empty split file"},
  };
  int i = 0;
  for (const auto& k : cases) {
    const fs::path dir = sh::testing::temp_dir("scan_csv_" + std::to_string(i++));
    fx::write_pcm16_wav(dir / "2_scott_0_1_1.wav", 0.5);
    fx::write_bytes(dir / "train_test_split.csv", k.text);
    try {
      scan_beat2(dir);
      ADD_FAILURE() << "expected sh::Error for " << k.says;
    } catch (const Error& e) {
      EXPECT_EQ(e.path(), (dir / "train_test_split.csv").string());
      EXPECT_NE(e.problem().find(k.says), std::string::npos) << e.what();
    }
  }
}

TEST(Beat2Check, Beat2LayoutFolder) {
  const fs::path root = make_beat2_layout("check_layout");
  const CheckResult r = check_beat2_folder(root);
  const json& s = r.report["summary"];
  EXPECT_EQ(s["layout"], "beat2");
  EXPECT_EQ(s["clips"], 4);
  EXPECT_EQ(s["motion_clips"], 3);
  EXPECT_EQ(s["motion_frames"], 180);
  EXPECT_NEAR(s["motion_seconds"].get<double>(), 6.0, 1e-9);
  EXPECT_EQ(s["fps"], json::array({30.0}));
  EXPECT_EQ(s["wavs"], 3);
  EXPECT_NEAR(s["wav_seconds"].get<double>(), 6.3, 1e-9);
  EXPECT_EQ(s["sample_rates"], json::array({16000}));
  EXPECT_EQ(s["emotions"], json({{"neutral", 2}, {"happiness", 1}, {"anger", 1}}));
  EXPECT_EQ(s["splits"], json({{"test", 1}, {"train", 1}, {"val", 1}, {"none", 1}}));
  EXPECT_EQ(s["speakers"], json({{"2_scott", 4}}));
  EXPECT_EQ(s["audio_only"], 1);
  EXPECT_EQ(s["motion_only"], 1);
  EXPECT_EQ(s["textgrids"], 1);

  // Problems: the motion without audio and the csv id with no files. Nothing else.
  EXPECT_EQ(r.problems, 2) << r.report["problems"].dump(2);
  EXPECT_TRUE(has_problem(r.report, "2_scott_1_5_5.npz", "motion without audio"));
  EXPECT_TRUE(has_problem(r.report, "train_test_split.csv", "'2_scott_0_99_99' is listed but has no"));
  const json& a = clip_by_id(r.report, "2_scott_0_1_1");
  EXPECT_EQ(a["split"], "test");
  EXPECT_EQ(a["frames"], 60);
  EXPECT_NEAR(a["mismatch_s"].get<double>(), 0.3, 1e-9);
  EXPECT_NEAR(a["textgrid_s"].get<double>(), 2.3, 1e-6);
  EXPECT_EQ(a["status"], "paired");
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_73_73")["status"], "audio only");
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_65_65")["emotion"], "happiness");
  // Audio only and "not in the csv" are notes, not problems.
  EXPECT_EQ(r.report["notes"].size(), 2u) << r.report["notes"].dump(2);
}

TEST(Beat2Check, RealFlatSampleHasNoProblems) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const CheckResult r = check_beat2_folder(npz.parent_path());
  EXPECT_EQ(r.problems, 0) << r.report["problems"].dump(2);
  const json& s = r.report["summary"];
  EXPECT_EQ(s["layout"], "flat");
  EXPECT_EQ(s["motion_clips"], 1);
  EXPECT_EQ(s["motion_frames"], 1906);
  EXPECT_EQ(s["fps"], json::array({30.0}));
  EXPECT_NEAR(s["motion_seconds"].get<double>(), 63.533, 1e-3);
  EXPECT_EQ(s["wavs"], 3);
  EXPECT_EQ(s["sample_rates"], json::array({16000}));
  EXPECT_NEAR(s["wav_seconds"].get<double>(), 64.097 + 62.0 + 68.0, 0.01);
  EXPECT_EQ(s["audio_only"], 2);
  EXPECT_EQ(s["paired"], 1);
  const json& c = clip_by_id(r.report, "2_scott_0_1_1");
  EXPECT_EQ(c["speaker"], 2);
  EXPECT_EQ(c["speaker_name"], "scott");
  EXPECT_EQ(c["emotion"], "neutral");
  EXPECT_EQ(c["sample_rate"], 16000);
  EXPECT_EQ(c["channels"], 1);
  EXPECT_EQ(c["encoding"], "float32");
  EXPECT_NEAR(c["wav_s"].get<double>(), 64.097, 1e-3);
  EXPECT_NEAR(c["mismatch_s"].get<double>(), 0.564, 1e-3);  // audio runs 0.56 s longer
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_2_2")["status"], "audio only");
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_2_2")["encoding"], "pcm16");
  EXPECT_EQ(r.report["notes"].size(), 2u);
}

TEST(Beat2Check, ReportsEveryBadFileAndStillSummarisesTheGoodOne) {
  const fs::path dir = sh::testing::temp_dir("check_all_bad");
  fx::write_empty_npz(dir / "2_scott_0_1_1.npz");
  fx::write_truncated_npz(dir / "2_scott_0_2_2.npz");
  fx::write_nan_npz(dir / "2_scott_0_3_3.npz");
  fx::write_wrong_shape_npz(dir / "2_scott_0_4_4.npz");
  for (int i = 1; i <= 4; ++i) fx::write_pcm16_wav(dir / ("2_scott_0_" + std::to_string(i) + "_" + std::to_string(i) + ".wav"), 0.4);
  write_beat2_npz(dir / "2_scott_0_5_5.npz", fx::make_clip("ok", 15));
  fx::write_pcm16_wav(dir / "2_scott_0_5_5.wav", 0.5);
  const bool mp3 = fx::write_mp3_as_wav(dir / "2_scott_0_103_103.wav");

  const CheckResult r = check_beat2_folder(dir);
  EXPECT_EQ(r.problems, mp3 ? 5 : 4) << r.report["problems"].dump(2);
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_1_1.npz", ""));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_2_2.npz", ""));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_3_3.npz", "'poses' has NaN at frame 3"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_4_4.npz", "array 'poses' has shape (10, 163)"));
  if (mp3) {
    EXPECT_TRUE(has_problem(r.report, "2_scott_0_103_103.wav", ""));
  }
  EXPECT_EQ(r.report["summary"]["motion_clips"], 1);
  EXPECT_EQ(r.report["summary"]["motion_frames"], 15);
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_5_5")["problems"].size(), 0u);
  EXPECT_EQ(clip_by_id(r.report, "2_scott_0_3_3")["problems"].size(), 1u);
}

TEST(Beat2Check, WrongRatesChannelsLengthsAndNames) {
  const fs::path dir = sh::testing::temp_dir("check_wrong");
  write_beat2_npz(dir / "2_scott_0_1_1.npz", fx::make_clip("a", 30));  // 1.0 s
  fx::write_pcm16_wav(dir / "2_scott_0_1_1.wav", 2.5);                 // 1.5 s longer
  write_beat2_npz(dir / "2_scott_0_2_2.npz", fx::make_clip("b", 30));
  fx::write_pcm16_wav(dir / "2_scott_0_2_2.wav", 1.0, 44100);
  write_beat2_npz(dir / "2_scott_0_3_3.npz", fx::make_clip("c", 30));
  fx::write_pcm16_wav(dir / "2_scott_0_3_3.wav", 1.0, 16000, 2);
  motion::Clip fast = fx::make_clip("d", 60);
  fast.fps = 60;
  write_beat2_npz(dir / "2_scott_0_4_4.npz", fast);
  fx::write_pcm16_wav(dir / "2_scott_0_4_4.wav", 1.0);
  write_beat2_npz(dir / "take_one.npz", fx::make_clip("e", 30));
  fx::write_pcm16_wav(dir / "take_one.wav", 1.0);
  fx::write_pcm16_wav(dir / "2_scott_0_6_6.wav", 1.0);
  fx::write_textgrid(dir / "2_scott_0_6_6.TextGrid", 4.0);
  fx::write_pcm16_wav(dir / "2_scott_0_7_7.wav", 1.0);
  fx::write_bytes(dir / "2_scott_0_7_7.TextGrid", "words words words\n");

  const CheckResult r = check_beat2_folder(dir);
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_1_1.npz", "differ by 1.50 s, more than 1 s"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_2_2.wav", "sample rate 44100 Hz, expected 16000"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_3_3.wav", "2 channels, expected mono"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_4_4.npz", "motion is at 60 fps, expected 30"));
  EXPECT_TRUE(has_problem(r.report, "take_one.npz", "is not S_name_T_a_b"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_6_6.TextGrid", "TextGrid ends at 4.00 s but the audio lasts 1.00 s"));
  EXPECT_TRUE(has_problem(r.report, "2_scott_0_7_7.TextGrid", "not a Praat TextGrid"));
  EXPECT_EQ(r.problems, 7) << r.report["problems"].dump(2);
  EXPECT_EQ(r.report["summary"]["sample_rates"], json::array({16000, 44100}));
  EXPECT_EQ(r.report["summary"]["fps"], json::array({30.0, 60.0}));
  EXPECT_EQ(clip_by_id(r.report, "take_one")["speaker"], nullptr);
  EXPECT_EQ(clip_by_id(r.report, "take_one")["emotion"], "unknown");
}

TEST(Beat2Check, EmptyFolderIsAProblem) {
  const fs::path dir = sh::testing::temp_dir("check_empty");
  const CheckResult r = check_beat2_folder(dir);
  EXPECT_EQ(r.problems, 1);
  EXPECT_TRUE(has_problem(r.report, dir.string(), "no npz, wav or TextGrid files found"));
}

TEST(Beat2Check, ProgressIsCalledPerClip) {
  const fs::path root = make_beat2_layout("check_progress");
  int calls = 0, last_total = 0;
  check_beat2_folder(root, [&](int done, int total) {
    EXPECT_EQ(done, ++calls);
    last_total = total;
  });
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(last_total, 4);
}

}  // namespace
}  // namespace sh::datasets
