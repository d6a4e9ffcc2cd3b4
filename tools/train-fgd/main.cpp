// socialhumanoid-train-fgd: train the FGD feature extractor (the skeleton-convolution motion
// autoencoder of the BEAT2 protocol) on a BEAT2-layout corpus, on the CPU.
//
//   socialhumanoid-train-fgd --data DIR --out RUN [--max-steps N] [--batch B] [--window W]
//                            [--stride S] [--lr LR] [--threads T] [--seed N] [--report r.json]
//
// Running again on RUN resumes from its checkpoint (docs/evaluation.md).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/fgd/extractor.h"

int main(int argc, char** argv) {
  CLI::App app{"Train the FGD feature extractor (motion autoencoder) on a corpus"};
  sh::fgd::TrainFgdOptions o;
  std::string data, out, report_path;
  app.add_option("--data", data, "BEAT2-layout corpus")->required();
  app.add_option("--out", out, "run folder (resumed when it holds a checkpoint)")->required();
  app.add_option("--splits", o.splits, "splits to train on");
  app.add_option("--max-steps", o.max_steps, "train until this step");
  app.add_option("--batch", o.batch, "windows per step");
  app.add_option("--window", o.window, "frames per window (a multiple of 16)");
  app.add_option("--stride", o.stride, "frames between windows");
  app.add_option("--lr", o.lr, "Adam learning rate");
  app.add_option("--checkpoint-every", o.checkpoint_every, "steps between checkpoints");
  app.add_option("--threads", o.threads, "libtorch threads");
  app.add_option("--seed", o.seed, "seed (initialisation and data order)");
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
    report.write(o.out / "report.json");
    if (!report_path.empty()) report.write(report_path);
    std::printf("trained steps %lld..%lld%s on %lld windows, %.1f windows/s; checkpoint %s\n",
                static_cast<long long>(r.start_step), static_cast<long long>(r.end_step),
                r.resumed ? " (resumed)" : "", static_cast<long long>(r.windows), r.windows_per_s,
                (o.out / "checkpoint.pt").string().c_str());
    return 0;
  });
}
