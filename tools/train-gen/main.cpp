// socialhumanoid train-gen: train the speech-to-motion generator on the latents of a trained
// RVQ-VAE. The same command on an existing run folder resumes it (see sh/nn/train_gen.h).
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/core/error.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/io/config.h"
#include "sh/nn/train_gen.h"

int main(int argc, char** argv) {
  CLI::App app{"Train the speech-to-motion generator (improved MeanFlow, MeanFlow, Shortcut, flow matching)"};
  std::string data, rvq, config, out, init, profile = "paper", device, report, objective, export_to;
  std::vector<std::string> sets;
  long long max_steps = -1, seed = -1;
  int threads = 0;
  bool quiet = false, balance = false;
  app.add_option("--data", data, "BEAT2-layout folder (smplxflame_30/, wave16k/, train_test_split.csv)")->required();
  app.add_option("--rvq", rvq, "the tokenizer: a train-rvq run folder (needed for a new run)");
  app.add_option("--config", config, "YAML or JSON config (default: the run's config.json when resuming)");
  app.add_option("--out", out, "run folder; an existing one with a checkpoint is resumed")->required();
  app.add_option("--init", init, "start from another train-gen run's weights (fine-tuning)");
  app.add_option("--profile", profile, "defaults when the config names none: paper, cpu, tiny");
  app.add_option("--objective", objective, "imf (default), meanflow, shortcut or flow");
  app.add_flag("--balance-emotions", balance, "draw every emotion equally often (fine-tuning on an affect corpus)");
  app.add_option("--set", sets, "override a config key, e.g. --set train.batch_size=32 --set model.d_model=128");
  app.add_option("--max-steps", max_steps, "train until this step");
  app.add_option("--threads", threads, "torch threads (default: the config's train.threads)");
  app.add_option("--device", device, "cpu, cuda or cuda:N");
  app.add_option("--seed", seed, "seed of weights, data order and sampling");
  app.add_option("--report", report, "also write the JSON report here (always in RUN/report.json)");
  app.add_flag("--quiet", quiet, "no progress bar");
  app.add_option("--export", export_to, "after training, write a generation-only copy of the run here (weights only)");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-train-gen", [&] {
    namespace fs = std::filesystem;
    std::string file = config;
    if (file.empty() && fs::exists(fs::path(out) / "config.json")) file = (fs::path(out) / "config.json").string();
    std::vector<std::string> overrides = sets;
    if (!objective.empty()) overrides.push_back("model.objective=\"" + objective + "\"");
    if (balance) overrides.push_back("data.balance_emotions=true");
    if (max_steps >= 0) overrides.push_back("train.max_steps=" + std::to_string(max_steps));
    if (threads > 0) overrides.push_back("train.threads=" + std::to_string(threads));
    if (!device.empty()) overrides.push_back("train.device=\"" + device + "\"");
    if (seed >= 0) overrides.push_back("train.seed=" + std::to_string(seed));
    nlohmann::json resolved;
    try {
      resolved = sh::nn::resolve_gen_config(file, overrides, profile);
    } catch (const std::invalid_argument& e) {
      throw sh::Error("--set", e.what());
    }
    const sh::nn::GenConfig parsed = sh::nn::parse_gen_config(resolved, file.empty() ? "config" : file);
    sh::init_process(parsed.train.threads);
    sh::nn::TrainGenOptions o;
    o.data = data;
    o.rvq = rvq;
    o.out = out;
    o.init = init;
    o.config = resolved;
    o.show_progress = !quiet;
    const sh::nn::TrainGenResult r = sh::nn::train_gen(o);
    if (!report.empty()) sh::io::write_json(report, r.report);
    if (!export_to.empty()) sh::nn::export_gen_run(out, export_to);
    const auto& last = r.report["metrics"]["last_step"];
    std::printf("%s: steps %lld -> %lld%s, %lld windows, %.1f windows/s, loss %s -> %s\n", out.c_str(),
                static_cast<long long>(r.start_step), static_cast<long long>(r.end_step),
                r.resumed ? " (resumed)" : "", static_cast<long long>(r.windows), r.windows_per_s,
                last.contains("loss") ? std::to_string(last["loss"].get<double>()).c_str() : "-",
                (fs::path(out) / "checkpoint.pt").string().c_str());
    return 0;
  });
}
