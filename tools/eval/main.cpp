// socialhumanoid-eval: the paper's Table II over folders.
//
//   socialhumanoid-eval --data DIR [--split test] --pred DIR [--pred DIR ...] [--body smplx.npz]
//                       [--emotion-model FILE | --emotion-train-split train] [--save-emotion-model F]
//                       [--fgd RUN] [--reference-bugs] [--format text|markdown|csv] [--report r.json]
//
// Ground truth of the split is the first row; each --pred folder (BEAT2 npz files named as the
// ground-truth clips; an optional meta.json {"name", "nfe"}) is one more. BC and Diversity follow
// the BEAT2 protocol (docs/evaluation.md); --reference-bugs reproduces the published code's two
// bugs for like-for-like comparison with printed numbers. Emotion match: a motion-only classifier
// (trained on the corpus' train split unless a saved one is given) names each clip's emotion.
// FGD: with --fgd, the Frechet distance between the ground truth's and each method's features
// from a trained extractor (`socialhumanoid train-fgd`), pooled over the split.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/benchmark.h"
#include "sh/eval/frechet.h"
#include "sh/fgd/extractor.h"
#include "sh/motion/stack.h"

int main(int argc, char** argv) {
  CLI::App app{"BEAT2 evaluation: BC, Diversity and emotion match of prediction folders against ground truth"};
  std::string data, split = "test", body_path, emotion_model, emotion_split = "train", save_model, format = "text",
              report_path, fgd_run;
  std::vector<std::string> preds;
  bool reference_bugs = false, no_emotion = false;
  app.add_option("--data", data, "BEAT2-layout corpus holding the ground truth")->required();
  app.add_option("--split", split, "split to evaluate (train_test_split.csv)");
  app.add_option("--pred", preds, "prediction folder (repeatable)");
  app.add_option("--body", body_path, "SMPL-X model npz for FK (default: the built-in stand-in)");
  app.add_option("--emotion-model", emotion_model, "saved emotion classifier (.yml/.json)");
  app.add_option("--emotion-train-split", emotion_split, "split to train the emotion classifier on");
  app.add_flag("--no-emotion", no_emotion, "skip the emotion classifier");
  app.add_option("--save-emotion-model", save_model, "write the trained classifier here");
  app.add_option("--fgd", fgd_run, "FGD extractor run folder or checkpoint (socialhumanoid train-fgd)");
  app.add_flag("--reference-bugs", reference_bugs, "reproduce the published BC code's two bugs");
  app.add_option("--format", format, "text, markdown or csv")->check(CLI::IsMember({"text", "markdown", "csv"}));
  app.add_option("--report", report_path, "JSON report (per clip and per method)");
  CLI11_PARSE(app, argc, argv);

  return sh::run_tool("socialhumanoid-eval", [&] {
    sh::Report report("eval");
    report.inputs() = {{"data", data}, {"split", split}, {"pred", preds}, {"body", body_path.empty() ? "standin" : body_path}};
    const sh::body::BodyModel body = body_path.empty() ? sh::body::standin_body() : sh::body::load_body(body_path);
    const sh::datasets::Beat2Folder folder = sh::datasets::scan_beat2(data);
    const auto truth = sh::eval::split_clips(folder, split);
    sh::eval::BenchmarkOptions options;
    options.split = split;
    options.beat.reference_threshold_index = options.beat.reference_l1div_fold = reference_bugs;
    report.config() = {{"reference_bugs", reference_bugs}, {"sigma", options.beat.sigma},
                       {"threshold", options.beat.threshold}, {"order", options.beat.order}};

    std::unique_ptr<sh::eval::EmotionClassifier> classifier;
    if (!no_emotion) {
      sh::ScopedTimer t(report, "emotion_classifier");
      if (!emotion_model.empty()) {
        classifier = std::make_unique<sh::eval::EmotionClassifier>(sh::eval::EmotionClassifier::load(emotion_model));
      } else {
        classifier = std::make_unique<sh::eval::EmotionClassifier>(
            sh::eval::train_emotion_classifier(folder, emotion_split, body));
      }
      if (!save_model.empty()) classifier->save(save_model);
    }

    // FGD: features of every scored clip, taken while the metrics read it, pooled per row.
    std::unique_ptr<sh::fgd::FgdExtractor> fx;
    if (!fgd_run.empty()) fx = std::make_unique<sh::fgd::FgdExtractor>(sh::fgd::FgdExtractor::load(fgd_run));
    std::vector<sh::motion::RowMatrixXd> features;
    double fgd_s = 0;
    sh::eval::ClipVisitor visit;  // none without --fgd
    if (fx) {
      visit = [&](const sh::datasets::ClipEntry&, const sh::motion::Clip& m) {
        const auto t0 = std::chrono::steady_clock::now();
        features.push_back(fx->features(m));
        fgd_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      };
    }
    const auto pooled = [&] {
      sh::motion::RowMatrixXd all = sh::motion::stack_rows(features, features.front().cols());
      features.clear();
      return all;
    };
    std::vector<sh::eval::MethodRow> rows;
    sh::motion::RowMatrixXd gt_features;
    {
      sh::ScopedTimer t(report, "ground_truth");
      rows.push_back(sh::eval::evaluate_ground_truth(truth, body, options, classifier.get(), visit));
      if (fx) gt_features = pooled();
    }
    for (const std::string& p : preds) {
      sh::ScopedTimer t(report, "pred:" + p);
      rows.push_back(sh::eval::evaluate_predictions(p, truth, body, options, classifier.get(), visit));
      if (fx) rows.back().fgd = sh::eval::frechet_distance(gt_features, pooled());
    }
    if (fx) {
      report.add_timing("fgd_features", fgd_s);
      report.inputs()["fgd"] = fgd_run;
      report.metrics()["fgd_extractor_step"] = fx->step();
    }
    const std::string table = sh::eval::format_table(rows, format);
    std::fputs(table.c_str(), stdout);
    nlohmann::json methods = nlohmann::json::array();
    for (const auto& r : rows) {
      methods.push_back({{"name", r.name}, {"nfe", r.nfe}, {"fgd", r.fgd < 0 ? nlohmann::json() : nlohmann::json(r.fgd)}, {"clips", r.clips}, {"bc", r.bc},
                         {"bc_mismatched_speech", r.bc_mismatched < 0 ? nlohmann::json() : nlohmann::json(r.bc_mismatched)},
                         {"l1div", r.l1div},
                         {"emotion_match", r.emotion_match < 0 ? nlohmann::json() : nlohmann::json(r.emotion_match)},
                         {"wrist_speed_m_s", r.wrist_speed},
                         {"aist_s", r.aist_s < 0 ? nlohmann::json() : nlohmann::json(r.aist_s)},
                         {"aist_context", r.aist_context},
                         {"per_clip", r.per_clip}});
    }
    report.metrics()["methods"] = methods;
    report.metrics()["table"] = table;
    if (!report_path.empty()) report.write(report_path);
    return 0;
  });
}
