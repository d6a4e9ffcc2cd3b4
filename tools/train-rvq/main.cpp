// socialhumanoid train-rvq: train the part-wise RVQ-VAEs on a BEAT2-layout folder.
// The same command on an existing run folder resumes it (see sh/nn/train.h).
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/core/error.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/io/config.h"
#include "sh/nn/rvq_config.h"
#include "sh/nn/train.h"

int main(int argc, char** argv) {
  CLI::App app{"Train the part-wise RVQ-VAE motion tokenizers (libtorch, CPU or CUDA)"};
  std::string data, config, out, profile = "paper", device, report;
  std::vector<std::string> sets;
  long long max_steps = -1, seed = -1;
  int threads = 0;
  bool quiet = false;
  app.add_option("--data", data, "BEAT2-layout folder (smplxflame_30/, train_test_split.csv)")->required();
  app.add_option("--config", config, "YAML or JSON config (default: the run's config.json when resuming)");
  app.add_option("--out", out, "run folder; an existing one with a checkpoint is resumed")->required();
  app.add_option("--profile", profile, "defaults when the config names none: paper, cpu, tiny");
  app.add_option("--set", sets, "override a config key, e.g. --set train.batch_size=32");
  app.add_option("--max-steps", max_steps, "train until this step");
  app.add_option("--threads", threads, "torch threads (default: the config's train.threads)");
  app.add_option("--device", device, "cpu, cuda or cuda:N");
  app.add_option("--seed", seed, "seed of weights, data order and sampling");
  app.add_option("--report", report, "also write the JSON report here (always in RUN/report.json)");
  app.add_flag("--quiet", quiet, "no progress bar");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-train-rvq", [&] {
    namespace fs = std::filesystem;
    std::string file = config;
    if (file.empty() && fs::exists(fs::path(out) / "config.json")) file = (fs::path(out) / "config.json").string();
    std::vector<std::string> overrides = sets;
    if (max_steps >= 0) overrides.push_back("train.max_steps=" + std::to_string(max_steps));
    if (threads > 0) overrides.push_back("train.threads=" + std::to_string(threads));
    if (!device.empty()) overrides.push_back("train.device=\"" + device + "\"");
    if (seed >= 0) overrides.push_back("train.seed=" + std::to_string(seed));
    nlohmann::json resolved;
    try {
      resolved = sh::nn::resolve_rvq_config(file, overrides, profile);
    } catch (const std::invalid_argument& e) {
      throw sh::Error("--set", e.what());
    }
    const sh::nn::RvqConfig parsed = sh::nn::parse_rvq_config(resolved, file.empty() ? "config" : file);
    sh::init_process(parsed.train.threads);
    sh::nn::TrainRvqOptions o;
    o.data = data;
    o.out = out;
    o.config = resolved;
    o.show_progress = !quiet;
    const sh::nn::TrainRvqResult r = sh::nn::train_rvq(o);
    if (!report.empty()) sh::io::write_json(report, r.report);
    const auto& last = r.report["metrics"]["last_step"];
    std::printf("%s: steps %lld -> %lld%s, %lld windows, %.1f windows/s, loss %s -> %s\n", out.c_str(),
                static_cast<long long>(r.start_step), static_cast<long long>(r.end_step),
                r.resumed ? " (resumed)" : "", static_cast<long long>(r.windows), r.windows_per_s,
                last.contains("loss") ? std::to_string(last["loss"].get<double>()).c_str() : "-",
                (fs::path(out) / "checkpoint.pt").string().c_str());
    return 0;
  });
}
