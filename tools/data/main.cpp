// socialhumanoid-data: look at and prepare datasets.
//
//   socialhumanoid-data check DIR [--report r.json] [--json]
//   socialhumanoid-data synth --out DIR [--minutes M] [--speakers S] [--seed N] [--profile tiny]
//                             [--clip-seconds C] [--threads N] [--report r.json]
//
// `check` reads every npz, wav and TextGrid of a BEAT2 folder (BEAT2 layout or flat), prints a
// table of the clips and every problem found, and writes the report with --report.
// Exit codes: 0 no problems; 1 problems found (the report IS written, it lists them) or the
// check could not run at all (missing folder, malformed csv: nothing is written); 2 usage error.
//
// `synth` generates the synthetic co-speech corpus (datasets/synthetic, docs/synthetic-corpus.md)
// in the BEAT2 layout, then runs the same check on it; exit 1 if the check finds a problem.
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/synthetic/corpus.h"

namespace {

constexpr const char* kTool = "socialhumanoid-data";

std::string cell(const nlohmann::json& v, const char* fmt = nullptr) {
  if (v.is_null()) return "-";
  if (v.is_string()) return v.get<std::string>();
  if (fmt && v.is_number()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v.get<double>());
    return buf;
  }
  return v.dump();
}

std::string counts(const nlohmann::json& obj) {
  std::string s;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (!s.empty()) s += ", ";
    s += it.key() + " " + it.value().dump();
  }
  return s.empty() ? "-" : s;
}

std::string list(const nlohmann::json& arr) {
  std::string s;
  for (const auto& v : arr) s += (s.empty() ? "" : ", ") + cell(v, "%g");
  return s.empty() ? "-" : s;
}

void print_table(const nlohmann::json& r) {
  const auto& sum = r["summary"];
  std::printf("%s (%s layout)\n\n", r["root"].get<std::string>().c_str(),
              sum["layout"].get<std::string>().c_str());
  std::printf("%-24s %-12s %-10s %-10s %7s %5s %9s %7s %3s %9s %9s  %s\n", "clip", "speaker", "emotion",
              "split", "frames", "fps", "motion_s", "rate", "ch", "audio_s", "mismatch", "status");
  for (const auto& c : r["clips"]) {
    const std::string speaker =
        c["speaker"].is_null() ? "-" : c["speaker"].dump() + " " + c["speaker_name"].get<std::string>();
    std::printf("%-24s %-12s %-10s %-10s %7s %5s %9s %7s %3s %9s %9s  %s\n",
                c["id"].get<std::string>().c_str(), speaker.c_str(), cell(c["emotion"]).c_str(),
                cell(c["split"]).c_str(), cell(c.value("frames", nlohmann::json())).c_str(),
                cell(c.value("fps", nlohmann::json()), "%g").c_str(),
                cell(c.value("motion_s", nlohmann::json()), "%.2f").c_str(),
                cell(c.value("sample_rate", nlohmann::json())).c_str(),
                cell(c.value("channels", nlohmann::json())).c_str(),
                cell(c.value("wav_s", nlohmann::json()), "%.2f").c_str(),
                cell(c.value("mismatch_s", nlohmann::json()), "%+.2f").c_str(),
                c["status"].get<std::string>().c_str());
  }
  std::printf("\n%s clips: %s motion (%s frames, %.1f s, fps %s), %s wavs (%.1f s, %s Hz), "
              "%s paired, %s audio only, %s motion only\n",
              sum["clips"].dump().c_str(), sum["motion_clips"].dump().c_str(),
              sum["motion_frames"].dump().c_str(), sum["motion_seconds"].get<double>(),
              list(sum["fps"]).c_str(), sum["wavs"].dump().c_str(), sum["wav_seconds"].get<double>(),
              list(sum["sample_rates"]).c_str(), sum["paired"].dump().c_str(),
              sum["audio_only"].dump().c_str(), sum["motion_only"].dump().c_str());
  std::printf("emotions: %s\nspeakers: %s\nsplits:   %s\n", counts(sum["emotions"]).c_str(),
              counts(sum["speakers"]).c_str(), counts(sum["splits"]).c_str());
  if (!r["notes"].empty()) {
    std::printf("\nnotes (%zu):\n", r["notes"].size());
    for (const auto& n : r["notes"]) std::printf("  %s\n", n.get<std::string>().c_str());
  }
  std::printf("\nproblems (%zu):%s\n", r["problems"].size(), r["problems"].empty() ? " none" : "");
  for (const auto& p : r["problems"]) {
    std::printf("  %s: %s\n", p["file"].get<std::string>().c_str(), p["problem"].get<std::string>().c_str());
  }
}

int run_check(const std::string& dir, const std::string& report_path, bool json_out) {
  sh::Report report("data");
  report.config()["command"] = "check";
  report.config()["max_mismatch_s"] = sh::datasets::kMaxMismatchS;
  report.inputs()["dir"] = dir;

  sh::datasets::CheckResult result;
  {
    sh::ScopedTimer timer(report, "check");
    // A bar only when there are enough files for the check to take a while.
    std::unique_ptr<sh::Progress> bar;
    result = sh::datasets::check_beat2_folder(dir, [&](int done, int total) {
      if (total < 10) return;
      if (!bar) bar = std::make_unique<sh::Progress>("check", total);
      bar->update(done);
    });
    if (bar) bar->finish();
  }
  const nlohmann::json& r = result.report;

  if (!report_path.empty()) {
    report.outputs()["report"] = report_path;
    report.metrics() = r["summary"];
    report.doc()["root"] = r["root"];
    report.doc()["clips"] = r["clips"];
    report.doc()["problems"] = r["problems"];
    report.doc()["notes"] = r["notes"];
    report.write(report_path);
  }

  if (json_out) {
    std::printf("%s\n", r.dump(2).c_str());
    // stdout stays pure JSON; the problems still reach a reader of the terminal.
    for (const auto& p : r["problems"]) {
      std::fprintf(stderr, "%s: %s\n", p["file"].get<std::string>().c_str(),
                   p["problem"].get<std::string>().c_str());
    }
  } else {
    print_table(r);
  }
  if (result.problems > 0) {
    std::fprintf(stderr, "%s: %d problem%s found in %s\n", kTool, result.problems,
                 result.problems == 1 ? "" : "s", dir.c_str());
    return 1;
  }
  return 0;
}

struct SynthArgs {
  std::string out, report;
  double minutes = 0;
  int speakers = 0;
  uint64_t seed = 1;
  std::string profile = "standard";
  double clip_s = 0;
  int threads = 2;
};

int run_synth(const SynthArgs& a) {
  sh::Report report("data");
  const sh::synthetic::ProfileDefaults pd = sh::synthetic::profile_defaults(a.profile);
  sh::synthetic::CorpusOptions o;
  o.out = a.out;
  o.minutes = a.minutes > 0 ? a.minutes : pd.minutes;
  o.speakers = a.speakers > 0 ? a.speakers : pd.speakers;
  o.seed = a.seed;
  o.profile = a.profile;
  o.clip_s = a.clip_s;
  o.threads = a.threads;
  report.config()["command"] = "synth";
  report.inputs()["profile"] = a.profile;

  sh::synthetic::CorpusResult result;
  {
    sh::ScopedTimer timer(report, "synth");
    std::unique_ptr<sh::Progress> bar;
    result = sh::synthetic::generate_corpus(o, [&](int done, int total) {
      if (!bar) bar = std::make_unique<sh::Progress>("synth", total);
      bar->update(done);
    });
    if (bar) bar->finish();
  }
  sh::datasets::CheckResult check;
  {
    sh::ScopedTimer timer(report, "check");
    check = sh::datasets::check_beat2_folder(a.out);
  }
  report.config().update(result.report["config"]);
  report.outputs()["dir"] = a.out;
  report.outputs()["clips"] = result.clips;
  report.metrics() = result.report["summary"];
  report.metrics()["check_problems"] = check.problems;
  report.doc()["speakers"] = result.report["speakers"];
  report.doc()["problems"] = check.report["problems"];
  if (!a.report.empty()) {
    report.outputs()["report"] = a.report;
    report.write(a.report);
  }
  const auto& m = result.report["summary"];
  std::printf("%s: %d clips, %.2f min of speech and motion, %d speakers, seed %llu (%.1f s)\n",
              a.out.c_str(), result.clips, m["minutes"].get<double>(), o.speakers,
              static_cast<unsigned long long>(o.seed), m["generation_s"].get<double>());
  std::printf("emotions: %s\n", counts(m["emotions"]).c_str());
  std::printf("stroke-onset median %.1f ms, hand speed anger+happiness / sadness %.2f, "
              "min torso clearance %.3f m\n",
              m["stroke_onset_median_ms_over_clips"].get<double>(), m["hand_speed_active_over_sadness"].get<double>(),
              m["min_torso_clearance_m"].get<double>());
  std::printf("data check: %d problem%s\n", check.problems, check.problems == 1 ? "" : "s");
  for (const auto& p : check.report["problems"]) {
    std::fprintf(stderr, "%s: %s\n", p["file"].get<std::string>().c_str(), p["problem"].get<std::string>().c_str());
  }
  return check.problems > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Look at and prepare datasets (BEAT2 folders).", kTool};
  app.require_subcommand(1);

  std::string dir, report_path;
  bool json_out = false;
  CLI::App* check = app.add_subcommand(
      "check", "Read every npz, wav and TextGrid of a BEAT2 folder (smplxflame_30/, wave16k/, "
               "textgrid/, train_test_split.csv; or all files side by side) and list every problem.");
  check->add_option("DIR", dir, "The dataset folder")->required();
  check->add_option("--report", report_path, "Write the JSON report here (also when problems are found)");
  check->add_flag("--json", json_out, "Print the check result as JSON instead of a table");
  check->footer(
      "Exit codes: 0 no problems; 1 problems found (the report is still written and lists them) "
      "or the folder could not be checked (nothing written); 2 usage error.");

  SynthArgs synth_args;
  CLI::App* synth = app.add_subcommand(
      "synth", "Generate the synthetic co-speech corpus (espeak-ng speech, stand-in body motion driven by "
               "it) in the BEAT2 layout, then check it.");
  synth->add_option("--out", synth_args.out, "Output folder (new, empty, or made by synth before)")->required();
  synth->add_option("--minutes", synth_args.minutes, "Total length (default: the profile's: standard 10, tiny 15)");
  synth->add_option("--speakers", synth_args.speakers, "Number of speakers, 1-30 (default: standard 4, tiny 2)");
  synth->add_option("--seed", synth_args.seed, "Seed: the same seed gives byte-identical files");
  synth->add_option("--profile", synth_args.profile, "standard (~60 s clips) or tiny (~7.5 s clips, 15 minutes)")
      ->check(CLI::IsMember({"standard", "tiny"}));
  synth->add_option("--clip-seconds", synth_args.clip_s, "Target clip length (default: the profile's)");
  synth->add_option("--threads", synth_args.threads, "Worker threads (the output does not depend on it)")
      ->check(CLI::Range(1, 64));
  synth->add_option("--report", synth_args.report, "Write the JSON report here");
  synth->footer("Exit codes: 0 corpus written and checked; 1 generation failed or the check found problems; "
                "2 usage error.");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help or the usage error
    return code == 0 ? 0 : 2;
  }
  return sh::run_tool(kTool, [&] {
    if (check->parsed()) return run_check(dir, report_path, json_out);
    if (synth->parsed()) return run_synth(synth_args);
    return 2;
  });
}
