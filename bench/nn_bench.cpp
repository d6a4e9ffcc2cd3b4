// Training throughput of the part-wise RVQ-VAE (windows per second): one step = forward,
// backward and AdamW for the three part models on a batch of normalised windows, at the paper
// size and at the CPU profile. The train-rvq tool adds batch assembly on worker threads
// (overlapped) and logging; its report's windows_per_s is the end-to-end figure.
//   build/bench/bench_nn [--benchmark_filter=cpu]
// Set OMP_WAIT_POLICY=PASSIVE on a machine shared with other jobs: spinning OpenMP threads
// were ~10x slower there.
#include <benchmark/benchmark.h>

#include "sh/core/runtime.h"
#include "sh/nn/rvq.h"
#include "sh/nn/rvq_config.h"

namespace {

void train_step(benchmark::State& state, const std::string& profile) {
  sh::init_process(2);
  torch::set_num_threads(2);
  torch::manual_seed(0);
  const sh::nn::RvqConfig cfg = sh::nn::parse_rvq_config(sh::nn::rvq_profile(profile), profile);
  const int batch = state.range(0) > 0 ? static_cast<int>(state.range(0)) : cfg.train.batch_size;
  const int window = cfg.train.window;
  std::vector<sh::nn::RvqVae> models;
  std::vector<std::unique_ptr<torch::optim::AdamW>> optimizers;
  std::vector<torch::Tensor> inputs;
  for (auto part : sh::motion::kParts) {
    models.push_back(sh::nn::make_part_model(part, cfg.model));
    models.back()->train();
    optimizers.push_back(std::make_unique<torch::optim::AdamW>(
        models.back()->parameters(), torch::optim::AdamWOptions(cfg.train.lr).betas({0.9, 0.99}).weight_decay(0)));
    inputs.push_back(torch::randn({batch, window, sh::motion::part_dims(part)}));
  }
  for (auto _ : state) {
    for (size_t p = 0; p < models.size(); ++p) {
      optimizers[p]->zero_grad();
      const sh::nn::VaeResult r = models[p]->forward(inputs[p]);
      r.loss.backward();
      optimizers[p]->step();
      benchmark::DoNotOptimize(r.loss.item<double>());
    }
  }
  state.counters["windows_per_s"] = benchmark::Counter(double(batch) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["batch"] = batch;
  state.SetLabel(profile + ", 3 parts, " + std::to_string(window) + "-frame windows");
}

void BM_RvqTrainStepPaper(benchmark::State& state) { train_step(state, "paper"); }
void BM_RvqTrainStepCpu(benchmark::State& state) { train_step(state, "cpu"); }
void BM_RvqTrainStepTiny(benchmark::State& state) { train_step(state, "tiny"); }

// Arg 0 = the profile's own batch size (paper 256, cpu 64, tiny 16).
BENCHMARK(BM_RvqTrainStepPaper)->Arg(64)->Arg(0)->Iterations(2)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_RvqTrainStepCpu)->Arg(0)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RvqTrainStepTiny)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace


