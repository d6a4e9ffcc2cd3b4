// socialhumanoid-train-fgd: train the FGD feature extractor (the skeleton-convolution motion
// autoencoder of the BEAT2 protocol) on a BEAT2-layout corpus, on the CPU.
//
//   socialhumanoid-train-fgd --data DIR --out RUN [--max-steps N] [--batch B] [--window W]
//                            [--stride S] [--lr LR] [--threads T] [--seed N] [--check-splits val test]
//                            [--report r.json]
//
// Running again on RUN resumes from its checkpoint (docs/evaluation.md). After training, the
// extractor is checked on the corpus (sh/fgd/check.h): FGD of the train split's ground truth
// against the check split's ground truth, its mean pose, shuffled frames and noisy rotations;
// a trustworthy extractor scores the first far lower than the other three.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/fgd/check.h"
#include "sh/fgd/extractor.h"

int main(int argc, char** argv) {
  CLI::App app{"Train the FGD feature extractor (motion autoencoder) on a corpus"};
  sh::fgd::TrainFgdOptions o;
  std::string data, out, report_path;
  std::vector<std::string> check_splits{"val", "test"};
  app.add_option("--data", data, "BEAT2-layout corpus")->required();
  app.add_option("--out", out, "run folder (resumed when it holds a checkpoint)")->required();
  app.add_option("--splits", o.splits, "splits to train on");
  app.add_option("--max-steps", o.max_steps, "train until this step");
  app.add_option("--batch", o.batch, "windows per step");
  app.add_option("--window", o.window, "frames per window (a multiple of 16)");
  app.add_option("--stride", o.stride, "frames between windows");
  app.add_option("--lr", o.lr, "Adam learning rate (peak, with --schedule cosine)");
  app.add_option("--schedule", o.schedule, "learning-rate schedule: constant or cosine (decays to lr-final x lr at max-steps)");
  app.add_option("--warmup-steps", o.warmup_steps, "linear learning-rate warm-up");
  app.add_option("--lr-final", o.lr_final, "cosine: final learning rate as a fraction of --lr");
  app.add_option("--geodesic-weight", o.geodesic_weight, "loss weight of the geodesic angle (reference 10)");
  app.add_option("--velocity-weight", o.velocity_weight, "loss weight of the L1 rotation velocity (reference 1)");
  app.add_option("--acceleration-weight", o.acceleration_weight, "loss weight of the L1 rotation acceleration (reference 1)");
  app.add_option("--data-init", o.data_init, "fold the corpus' 6D statistics into the first and last layer at the start (1/0)");
  app.add_option("--init-min-std", o.init_min_std, "floor of the per-channel std used by --data-init");
  app.add_option("--checkpoint-every", o.checkpoint_every, "steps between checkpoints");
  app.add_option("--threads", o.threads, "libtorch threads");
  app.add_option("--seed", o.seed, "seed (initialisation and data order)");
  app.add_option("--check-splits", check_splits, "held-out splits to check the trained extractor's ordering on ('none' skips)");
  app.add_option("--report", report_path, "JSON report");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-train-fgd", [&] {
    o.data = data;
    o.out = out;
    sh::Report report("train-fgd");
    report.inputs() = {{"data", data}, {"out", out}};
    const sh::fgd::TrainFgdResult r = sh::fgd::train_fgd(o);
    report.metrics() = r.report;
    report.add_timing("train", r.seconds);
    if (check_splits != std::vector<std::string>{"none"}) {
      sh::ScopedTimer t(report, "check");
      sh::fgd::OrderingCheckOptions co;
      co.reference_splits = o.splits;
      co.test_splits = check_splits;
      co.workers = o.workers;
      const sh::fgd::OrderingCheck c =
          sh::fgd::check_ordering(sh::fgd::FgdExtractor::load(o.out), o.data, co);
      report.metrics()["ordering_check"] = c.to_json();
      std::string held;
      for (const auto& h : check_splits) held += (held.empty() ? "" : "+") + h;
      std::printf("FGD x10^-1 against %s ground truth (%lld features): %s %.4f, mean pose %.4f, shuffled %.4f, "
                  "noise %.4f (margin %.1fx)\n",
                  o.splits.front().c_str(), static_cast<long long>(c.reference_features), held.c_str(),
                  10.0 * c.held_out, 10.0 * c.mean_pose, 10.0 * c.shuffled, 10.0 * c.noise, c.margin());
    }
    report.write(o.out / "report.json");
    if (!report_path.empty()) report.write(report_path);
    std::printf("trained steps %lld..%lld%s on %lld windows, %.1f windows/s; checkpoint %s\n",
                static_cast<long long>(r.start_step), static_cast<long long>(r.end_step),
                r.resumed ? " (resumed)" : "", static_cast<long long>(r.windows), r.windows_per_s,
                (o.out / "checkpoint.pt").string().c_str());
    return 0;
  });
}
