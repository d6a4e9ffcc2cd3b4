// Speed of one-step generation at the paper size on 2 threads (issues 6 and 15): the denoiser
// forward for one 128-frame window (batch 1, condition encoder included), the three paper-size
// RVQ decodes of a window's 32 tokens at once and of its 28 new tokens as generate streams them
// (nn::DecoderStream), the whole one-step window (forward and streamed decodes, what a window
// costs in generate), and the baselines beside it: Shortcut 8 steps, 25 Euler
// steps of flow matching and ARKODE (adaptive Dormand-Prince) flow matching, each with and
// without classifier-free guidance (with guidance they run the condition and the null
// condition as one batch of 2; the iMF net takes the scale as input and needs one forward).
// Untrained weights: the time per forward does not depend on them (ARKODE's step count does).
// The forward, the decodes and the one-step window run again in each reduced precision this
// CPU supports (--precision bf16, int8; sh/nn/precision.h).
// The last lines printed are a summary with the ratios to the one-step window.
//   build/bench/bench_gen [--benchmark_filter=Window]
//   build/bench/bench_gen --profile      (the forward op by op in each precision: self time per op)
// To stand in for an AVX2-only CPU on an AVX-512 one: ONEDNN_MAX_CPU_ISA=AVX2
// OPENBLAS_CORETYPE=Haswell build/bench/bench_gen (oneDNN and OpenBLAS then use AVX2 kernels
// only, and the toolkit treats AVX-512 as absent; ATen's own kernels are AVX2 in this build).
// Set OMP_WAIT_POLICY=PASSIVE on a machine shared with other jobs.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <torch/csrc/autograd/profiler_legacy.h>

#include "machine_context.h"
#include "sh/core/cpu.h"
#include "sh/core/runtime.h"
#include "sh/nn/denoiser.h"
#include "sh/nn/flow.h"
#include "sh/nn/layers.h"
#include "sh/nn/precision.h"
#include "sh/nn/rvq.h"
#include "sh/nn/rvq_config.h"
#include "sh/nn/tokenizer.h"

namespace {
using namespace sh::nn;

// Each part's latents (1, P, N, D) through its RVQ decoder.
std::vector<torch::Tensor> decode_parts(std::vector<RvqVae>& decoders, const torch::Tensor& z0) {
  std::vector<torch::Tensor> out;
  for (size_t p = 0; p < decoders.size(); ++p) out.push_back(decoders[p]->decode_latent(z0.select(1, p)));
  return out;
}

// A window's decode as generate runs it (nn::LatentDecoder): each part's new tokens (the last
// hop of the window's 32) re-quantised and pushed through a DecoderStream that a first window
// of 32 tokens has filled; the stream keeps only each layer's tail, so every call costs one hop.
struct HopDecoder {
  HopDecoder(std::vector<RvqVae>& decoders, const torch::Tensor& z0, int64_t hop) : models(&decoders), hop(hop) {
    torch::NoGradGuard no_grad;
    for (auto& m : decoders) streams.emplace_back(m->decoder);
    push(z0, z0.size(2));
  }
  torch::Tensor push(const torch::Tensor& z0, int64_t n) {
    torch::Tensor y;
    for (size_t p = 0; p < models->size(); ++p) {
      RvqVae& m = (*models)[p];
      const torch::Tensor z = z0.select(1, static_cast<int64_t>(p)).narrow(1, z0.size(2) - n, n).transpose(1, 2);
      y = streams[p].push(m->rvq->decode_codes(m->rvq->quantize_codes(z * m->config.latent_scale)));
    }
    return y;
  }
  torch::Tensor operator()(const torch::Tensor& z0) { return push(z0, hop); }
  // `slot`'s decoder, made on first use (one window's hop: the tokens after the seed).
  static HopDecoder& lazy(std::unique_ptr<HopDecoder>& slot, std::vector<RvqVae>& decoders, const torch::Tensor& z0,
                          const DenoiserConfig& c) {
    if (!slot) {
      c10::InferenceMode im;
      slot = std::make_unique<HopDecoder>(decoders, z0, c.tokens - c.seed_tokens);
    }
    return *slot;
  }
  std::vector<RvqVae>* models;
  std::vector<DecoderStream> streams;
  int64_t hop;
};

struct Fixture {
  Fixture() {
    sh::init_process(2);
    set_torch_threads(2);
    torch::manual_seed(0);
    for (const char* objective : {"imf", "shortcut", "flow"}) {
      auto j = denoiser_profile("paper");
      j["objective"] = objective;
      configs[objective] = parse_denoiser_config(j, "paper");
      nets.emplace(objective, Denoiser(configs[objective]));
      nets.at(objective)->eval();
    }
    const DenoiserConfig& c = configs["imf"];
    auto gen = make_generator(1);
    noise = torch::randn({1, c.parts, c.tokens, c.latent_dim}, gen, torch::kDouble).to(torch::kFloat);
    seed = torch::randn({1, c.seed_tokens, c.parts, c.latent_dim}, gen, torch::kDouble).to(torch::kFloat);
    cond.audio = torch::rand({1, c.frames(), c.audio_row()}, gen, torch::kDouble).to(torch::kFloat);
    cond.emotion = torch::tensor({3}, torch::kLong);
    cond.speaker = torch::tensor({1}, torch::kLong);
    const RvqConfig rc = parse_rvq_config(rvq_profile("paper"), "paper");
    for (auto part : sh::motion::kParts) {
      decoders.push_back(make_part_model(part, rc.model));
      decoders.back()->eval();
    }
  }
  std::vector<torch::Tensor> decode(const torch::Tensor& z0) { return decode_parts(decoders, z0); }
  HopDecoder& hop_decoder() { return HopDecoder::lazy(hop, decoders, noise, configs.at("imf")); }
  std::map<std::string, DenoiserConfig> configs;
  std::map<std::string, Denoiser> nets;
  std::vector<RvqVae> decoders;
  torch::Tensor noise, seed;
  Condition cond;
  std::unique_ptr<HopDecoder> hop;  // after the decoders it streams, so it goes first
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

struct Figure {
  double ms = 0;      // wall clock
  double cpu_ms = 0;  // process CPU time, all threads: on a machine shared with other jobs the
                      // wall clock includes waiting for a core, this does not
  int nfe = 0;
};

double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-3;
}
std::map<std::string, Figure>& figures() {
  static std::map<std::string, Figure> m;
  return m;
}

template <typename Fn>
void timed(benchmark::State& state, const std::string& name, Fn&& fn) {
  fn();  // warm-up (first-call allocations, thread pool start)
  double total = 0;
  int nfe = 0;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    nfe = fn();
    total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const double n = static_cast<double>(state.iterations());
  figures()[name] = {total / n, (process_cpu_ms() - cpu0) / n, nfe};
  state.counters["nfe"] = nfe;
  state.counters["ms"] = total / n;
  state.counters["cpu_ms"] = figures()[name].cpu_ms;
}

void BM_DenoiserForward(benchmark::State& state) {
  auto& f = fixture();
  auto& net = f.nets.at("imf");
  const auto& c = f.configs.at("imf");
  c10::InferenceMode im;
  const auto t = torch::ones({1}), r = torch::zeros({1}), g = torch::tensor({{1.8, 0.0, 1.0}});
  timed(state, "denoiser forward", [&] {
    auto u = net->forward(f.noise, t, r, g, f.seed, f.cond).u;
    benchmark::DoNotOptimize(u.data_ptr<float>());
    return 1;
  });
  state.SetLabel("paper size, batch 1, " + std::to_string(c.frames()) + " frames, condition encoder included; " +
                 std::to_string(count_parameters(*net)) + " parameters");
}

// Where the forward's time goes: the same forward without the cross blocks, and without the
// spatial-temporal blocks (the differences to the full forward are those blocks' cost).
void forward_without(benchmark::State& state, const char* key, const std::string& name) {
  auto& f = fixture();
  auto j = denoiser_profile("paper");
  j[key] = 0;
  torch::manual_seed(0);
  Denoiser net(parse_denoiser_config(j, "paper"));
  net->eval();
  c10::InferenceMode im;
  const auto t = torch::ones({1}), r = torch::zeros({1}), g = torch::tensor({{1.8, 0.0, 1.0}});
  timed(state, name, [&] {
    auto u = net->forward(f.noise, t, r, g, f.seed, f.cond).u;
    benchmark::DoNotOptimize(u.data_ptr<float>());
    return 1;
  });
}
// The same forward, decodes and one-step window in a reduced precision, as
// Generator::load(..., precision) runs them: bf16 (weights and activations in bfloat16,
// oneDNN's AVX-512 kernels) or int8 (products in int8 on oneDNN's kernels, sh/nn/layers.h).
// Registered only where this CPU runs the precision (sh/nn/precision.h); the summary says why not.
struct Reduced {
  explicit Reduced(const std::string& precision) {
    auto& f = fixture();
    dtype = precision == "bf16" ? torch::kBFloat16 : torch::kFloat;
    torch::manual_seed(0);
    net = Denoiser(f.configs.at("imf"));
    net->eval();
    net->to(dtype);
    const RvqConfig rc = parse_rvq_config(rvq_profile("paper"), "paper");
    for (auto part : sh::motion::kParts) {
      decoders.push_back(make_part_model(part, rc.model));
      decoders.back()->eval();
      decoders.back()->to(dtype);
      if (precision == "int8") quantize_int8(*decoders.back()->decoder);
    }
    if (precision == "int8") quantize_int8(*net);
    cond = f.cond;
    cond.audio = cond.audio.to(dtype);
    noise = f.noise.to(dtype);
    seed = f.seed.to(dtype);
  }
  torch::Tensor decode(const torch::Tensor& z0) { return decode_parts(decoders, z0).back(); }
  HopDecoder& hop_decoder() { return HopDecoder::lazy(hop, decoders, noise, fixture().configs.at("imf")); }
  torch::ScalarType dtype;
  Denoiser net{nullptr};
  std::vector<RvqVae> decoders;
  torch::Tensor noise, seed;
  Condition cond;
  std::unique_ptr<HopDecoder> hop;  // after the decoders it streams, so it goes first
};
Reduced& reduced(const std::string& precision) {
  static std::map<std::string, std::unique_ptr<Reduced>> all;
  auto& r = all[precision];
  if (!r) r = std::make_unique<Reduced>(precision);
  return *r;
}

void forward_reduced(benchmark::State& state, const std::string& precision) {
  auto& b = reduced(precision);
  c10::InferenceMode im;
  const auto t = torch::ones({1}, b.dtype), r = torch::zeros({1}, b.dtype),
             g = torch::tensor({{1.8, 0.0, 1.0}}).to(b.dtype);
  timed(state, "denoiser forward " + precision, [&] {
    auto u = b.net->forward(b.noise, t, r, g, b.seed, b.cond).u;
    benchmark::DoNotOptimize(u.data_ptr());
    return 1;
  });
}
void decodes_reduced(benchmark::State& state, const std::string& precision) {
  auto& b = reduced(precision);
  c10::InferenceMode im;
  timed(state, "3 RVQ decodes " + precision, [&] {
    auto y = b.decode(b.noise);
    benchmark::DoNotOptimize(y.data_ptr());
    return 0;
  });
}
void hop_decodes_reduced(benchmark::State& state, const std::string& precision) {
  auto& b = reduced(precision);
  auto& hop = b.hop_decoder();
  c10::InferenceMode im;
  timed(state, "3 hop decodes " + precision, [&] {
    auto y = hop(b.noise);
    benchmark::DoNotOptimize(y.data_ptr());
    return 0;
  });
}
void window_reduced(benchmark::State& state, const std::string& precision) {
  auto& b = reduced(precision);
  auto& hop = b.hop_decoder();
  SampleOptions o;
  o.method = "onestep";
  o.cfg = 1.8;
  timed(state, "one-step window " + precision, [&] {
    SampleStats s;
    auto z0 = sample(b.net, fixture().configs.at("imf"), b.noise, b.seed, b.cond, o, &s);
    c10::InferenceMode im;
    auto y = hop(z0);
    benchmark::DoNotOptimize(y.data_ptr());
    return s.nfe;
  });
}
void BM_DenoiserForwardNoCross(benchmark::State& s) { forward_without(s, "cross_layers", "forward, 0 cross blocks"); }
void BM_DenoiserForwardNoSt(benchmark::State& s) { forward_without(s, "st_layers", "forward, 0 ST blocks"); }

void BM_RvqDecodes(benchmark::State& state) {
  auto& f = fixture();
  c10::InferenceMode im;
  timed(state, "3 RVQ decodes", [&] {
    auto out = f.decode(f.noise);
    benchmark::DoNotOptimize(out.back().data_ptr<float>());
    return 0;
  });
  state.SetLabel("paper RVQ (width 512, 6 x 1024 codes) x upper, hands, lower on (1, 32, 128), at once");
}
void BM_HopDecodes(benchmark::State& state) {
  auto& f = fixture();
  auto& hop = f.hop_decoder();
  c10::InferenceMode im;
  timed(state, "3 hop decodes", [&] {
    auto y = hop(f.noise);
    benchmark::DoNotOptimize(y.data_ptr<float>());
    return 0;
  });
  state.SetLabel("the same decoders streamed: one window's 28 new tokens, as generate decodes them");
}

void window(benchmark::State& state, const std::string& name, const std::string& objective, const std::string& method,
            int steps, double cfg) {
  auto& f = fixture();
  auto& hop = f.hop_decoder();
  auto& net = f.nets.at(objective);
  const auto& c = f.configs.at(objective);
  SampleOptions o;
  o.method = method;
  o.steps = steps;
  o.cfg = cfg;
  timed(state, name, [&] {
    SampleStats s;
    auto z0 = sample(net, c, f.noise, f.seed, f.cond, o, &s);
    c10::InferenceMode im;
    auto out = hop(z0);
    benchmark::DoNotOptimize(out.data_ptr<float>());
    return s.nfe;
  });
  state.SetLabel(objective + " net, " + method + ", cfg " + std::to_string(cfg).substr(0, 3) + ", with 3 hop decodes");
}

void BM_WindowOneStep(benchmark::State& s) { window(s, "one-step window (iMF)", "imf", "onestep", 1, 1.8); }
void BM_WindowShortcut8(benchmark::State& s) { window(s, "Shortcut 8 window", "shortcut", "shortcut", 8, 1.0); }
void BM_WindowShortcut8Cfg(benchmark::State& s) { window(s, "Shortcut 8 window, CFG", "shortcut", "shortcut", 8, 1.8); }
void BM_WindowEuler25(benchmark::State& s) { window(s, "Euler 25 flow window", "flow", "euler", 25, 1.0); }
void BM_WindowEuler25Cfg(benchmark::State& s) { window(s, "Euler 25 flow window, CFG", "flow", "euler", 25, 1.8); }
void BM_WindowArkode(benchmark::State& s) { window(s, "ARKODE flow window", "flow", "arkode", 0, 1.0); }

// The ceiling: the two GEMM shapes that carry most of the denoiser's FLOPs (spatial-temporal
// MLP: 96 tokens x 256 -> 1024; cross-attention MLP: 32 x 768 -> 3072), as torch::linear
// (OpenBLAS here) and as oneDNN's mkldnn_linear. GFLOP/s per wall second and per CPU second.
void gemm(benchmark::State& state, int64_t m, int64_t k, int64_t n, bool mkldnn) {
  fixture();
  c10::InferenceMode im;
  auto x = torch::randn({m, k}), w = torch::randn({n, k}), b = torch::randn({n});
  const std::string name = std::string(mkldnn ? "oneDNN" : "torch::linear") + " " + std::to_string(m) + "x" +
                           std::to_string(k) + "x" + std::to_string(n);
  auto xm = x.to_mkldnn();
  timed(state, name, [&] {
    if (mkldnn) {
      auto y = at::mkldnn_linear(xm, w, b);
      benchmark::DoNotOptimize(y.defined());
    } else {
      auto y = torch::linear(x, w, b);
      benchmark::DoNotOptimize(y.data_ptr<float>());
    }
    return 0;
  });
  const double flop = 2.0 * m * k * n;
  state.counters["GFLOPs_wall"] = flop / (figures()[name].ms * 1e6);
  state.counters["GFLOPs_cpu"] = flop / (figures()[name].cpu_ms * 1e6);
}
void BM_GemmSt(benchmark::State& s) { gemm(s, 96, 256, 1024, false); }
void BM_GemmCross(benchmark::State& s) { gemm(s, 32, 768, 3072, false); }
void BM_GemmStOneDnn(benchmark::State& s) { gemm(s, 96, 256, 1024, true); }
void BM_GemmCrossOneDnn(benchmark::State& s) { gemm(s, 32, 768, 3072, true); }

// `bench_gen --profile`: where one forward's (and one window's three decodes', at once and as a
// streamed hop) time goes, op by
// op. Runs `fn` `reps` times under libtorch's (legacy) profiler and prints, per op name, the
// self time (the op's span minus the ops it called) per call, largest first. Thread-pool work
// done for an op is inside its span on the calling thread; the profiler's own cost per op
// (a few microseconds) lands in the self times of the many small ops.
template <typename Fn>
void profile(const std::string& label, Fn&& fn, int reps) {
  namespace prof = torch::autograd::profiler;
  c10::InferenceMode im;
  for (int i = 0; i < 3; ++i) fn();
  prof::enableProfilerLegacy(torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU));
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) fn();
  const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / reps;
  const auto lists = prof::disableProfilerLegacy();
  std::map<std::string, std::pair<double, int>> self;  // name -> (us, calls)
  double top_level = 0;
  for (const auto& events : lists) {
    struct Open { const prof::LegacyEvent* e; double child_us; };
    std::vector<Open> stack;
    for (const auto& e : events) {
      if (e.kindStr() == "push") stack.push_back({&e, 0.0});
      if (e.kindStr() != "pop" || stack.empty()) continue;
      const Open o = stack.back();
      stack.pop_back();
      const double us = o.e->cpuElapsedUs(e);
      auto& s = self[o.e->name()];
      s.first += us - o.child_us;
      s.second += 1;
      if (stack.empty()) top_level += us; else stack.back().child_us += us;
    }
  }
  std::vector<std::pair<double, std::string>> order;
  for (const auto& [name, s] : self) order.push_back({s.first, name});
  std::sort(order.rbegin(), order.rend());
  std::printf("\n%s: %.2f ms wall per call under the profiler, %.2f ms inside ops (calling thread)\n", label.c_str(), wall,
              top_level / reps / 1e3);
  std::printf("  %-40s %10s %8s\n", "op", "self ms", "calls");
  for (size_t i = 0; i < order.size() && i < 25; ++i)
    std::printf("  %-40s %10.3f %8.1f\n", order[i].second.c_str(), order[i].first / reps / 1e3,
                double(self[order[i].second].second) / reps);
}
BENCHMARK(BM_GemmSt)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(0.5);
BENCHMARK(BM_GemmCross)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(0.5);
BENCHMARK(BM_GemmStOneDnn)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(0.5);
BENCHMARK(BM_GemmCrossOneDnn)->Unit(benchmark::kMicrosecond)->UseRealTime()->MinTime(0.5);

BENCHMARK(BM_DenoiserForward)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_DenoiserForwardNoCross)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_DenoiserForwardNoSt)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RvqDecodes)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_HopDecodes)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowOneStep)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowShortcut8)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowShortcut8Cfg)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowEuler25)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowEuler25Cfg)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WindowArkode)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

// One training step (loss, backward, Adam) at batch 64 (the paper's), for planning train-gen:
// iMF costs a no-grad forward at batch 128 plus a forward-mode-AD forward and its backward;
// flow matching one forward and backward.
void train_step(benchmark::State& state, const std::string& profile, const std::string& objective) {
  fixture();
  auto j = denoiser_profile(profile);
  j["objective"] = objective;
  const DenoiserConfig c = parse_denoiser_config(j, profile);
  torch::manual_seed(0);
  Denoiser net(c);
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(2e-4));
  const int64_t b = 64;
  auto g = make_generator(3);
  FlowBatch batch;
  batch.x0 = torch::randn({b, c.parts, c.tokens, c.latent_dim}, g, torch::kDouble).to(torch::kFloat);
  batch.cond.audio = torch::rand({b, c.frames(), c.audio_row()}, g, torch::kDouble).to(torch::kFloat);
  batch.cond.emotion = torch::randint(-1, c.num_emotions, {b}, g, torch::kLong);
  batch.cond.speaker = torch::randint(-1, c.num_speakers, {b}, g, torch::kLong);
  timed(state, "train step " + profile + " " + objective + " b64", [&] {
    auto res = flow_loss(net, c, batch, g);
    opt.zero_grad();
    res.loss.backward();
    opt.step();
    return 0;
  });
  state.counters["windows_per_s"] = double(b) * 1e3 / figures()["train step " + profile + " " + objective + " b64"].ms;
}
void BM_TrainStepCpuImf(benchmark::State& s) { train_step(s, "cpu", "imf"); }
void BM_TrainStepCpuFlow(benchmark::State& s) { train_step(s, "cpu", "flow"); }
BENCHMARK(BM_TrainStepCpuImf)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_TrainStepCpuFlow)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

// OpenBLAS 0.3.21 does not know this CPU family (Zen 5): unset, OPENBLAS_CORETYPE makes it pick
// a kernel set by itself. These machines set OPENBLAS_CORETYPE=Haswell (AVX2 kernels; tests and
// CI keep it, ../shared/reference/stack-feasibility.md), and the benchmark respects whatever is
// set. Only when it is unset does the benchmark re-execute itself with the kernels of the CPU's
// features as sh/core/cpu.h reads them (capped by ONEDNN_MAX_CPU_ISA): SkylakeX with the AVX-512
// subsets those kernels use, Haswell with AVX2. The first lines printed say which, and the CPU.
int main(int argc, char** argv) {
  const sh::CpuFeatures& cpu = sh::cpu_features();
  if (!std::getenv("OPENBLAS_CORETYPE") && cpu.avx2) {
    setenv("OPENBLAS_CORETYPE", cpu.avx512f && cpu.avx512bw && cpu.avx512dq && cpu.avx512vl ? "SkylakeX" : "Haswell", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: then run as is
  }
  const std::string features = sh::describe(cpu);
  std::printf("CPU %s, features %s\n", sh::machine_summary().value("cpu", std::string("?")).c_str(), features.c_str());
  std::printf("OPENBLAS_CORETYPE=%s\n", std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)");
  std::vector<std::string> reduced_precisions;
  for (const auto& p : precision_support(cpu)) {
    std::printf("precision %-5s %s: %s\n", p.name.c_str(), p.usable ? "runs" : "NOT run", p.detail.c_str());
    if (p.usable && p.name != "fp32") reduced_precisions.push_back(p.name);
  }
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) != "--profile") continue;
    auto& f = fixture();
    const auto forward = [](Denoiser& net, const torch::Tensor& noise, const torch::Tensor& seed, const Condition& cond) {
      const auto dtype = noise.scalar_type();
      const auto t = torch::ones({1}, dtype), r = torch::zeros({1}, dtype),
                 g = torch::tensor({{1.8, 0.0, 1.0}}).to(dtype);
      net->forward(noise, t, r, g, seed, cond);
    };
    profile("denoiser forward fp32", [&] { forward(f.nets.at("imf"), f.noise, f.seed, f.cond); }, 50);
    profile("3 RVQ decodes fp32", [&] { f.decode(f.noise); }, 50);
    profile("3 hop decodes fp32", [&] { f.hop_decoder()(f.noise); }, 50);
    for (const auto& p : reduced_precisions) {
      auto& b = reduced(p);
      profile("denoiser forward " + p, [&] { forward(b.net, b.noise, b.seed, b.cond); }, 50);
      profile("3 RVQ decodes " + p, [&] { b.decode(b.noise); }, 50);
      profile("3 hop decodes " + p, [&] { b.hop_decoder()(b.noise); }, 50);
    }
    return 0;
  }
  for (const auto& p : reduced_precisions) {
    benchmark::RegisterBenchmark(("BM_DenoiserForward_" + p).c_str(), forward_reduced, p)
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    benchmark::RegisterBenchmark(("BM_RvqDecodes_" + p).c_str(), decodes_reduced, p)
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    benchmark::RegisterBenchmark(("BM_HopDecodes_" + p).c_str(), hop_decodes_reduced, p)
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    benchmark::RegisterBenchmark(("BM_WindowOneStep_" + p).c_str(), window_reduced, p)
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  sh::bench::add_machine_context();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const auto& f = figures();
  const auto base = f.find("one-step window (iMF)");
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  std::printf("\nSummary (paper size, %d torch threads, mean per call; load average %.2f %.2f %.2f on %s; %s):\n",
              torch::get_num_threads(), load[0], load[1], load[2],
              sh::machine_summary().value("cpu", std::string("?")).c_str(), features.c_str());
  std::printf("  %-28s %11s %15s %4s\n", "", "wall", "CPU all thr.", "NFE");
  for (const auto& [name, fig] : f) {
    if (name.rfind("oneDNN", 0) == 0 || name.rfind("torch::linear", 0) == 0) {
      std::printf("  %-28s %8.3f ms %12.3f ms  (GEMM ceiling check)\n", name.c_str(), fig.ms, fig.cpu_ms);
      continue;
    }
    std::printf("  %-28s %8.2f ms %12.2f ms %4d", name.c_str(), fig.ms, fig.cpu_ms, fig.nfe);
    if (base != f.end() && name != base->first)
      std::printf("  = %.2f x one-step window (CPU %.2f x)", fig.ms / base->second.ms, fig.cpu_ms / base->second.cpu_ms);
    std::printf("\n");
  }
  // The goals: on an AVX-512 CPU (issue 6) the forward in 20 ms and the window in 50 ms; on an
  // AVX2-only CPU (issue 15) the window in 60 ms. Each precision's figures against them.
  const bool avx512 = cpu.avx512f && cpu.avx512bw && cpu.avx512dq && cpu.avx512vl;
  std::printf("  goals on this %s CPU: %s\n", avx512 ? "AVX-512" : "AVX2-only",
              avx512 ? "denoiser forward <= 20 ms, one-step window <= 50 ms" : "one-step window <= 60 ms");
  std::vector<std::string> all = {"fp32"};
  all.insert(all.end(), reduced_precisions.begin(), reduced_precisions.end());
  for (const auto& p : all) {
    const auto fw = f.find(p == "fp32" ? "denoiser forward" : "denoiser forward " + p);
    const auto w = f.find(p == "fp32" ? "one-step window (iMF)" : "one-step window " + p);
    if (fw == f.end() && w == f.end()) continue;
    std::printf("  %-5s", p.c_str());
    if (fw != f.end())
      std::printf(" forward %.2f ms%s", fw->second.ms, avx512 ? (fw->second.ms <= 20 ? " (met)" : " (NOT met)") : "");
    if (w != f.end())
      std::printf("%s window %.2f ms (%s)", fw != f.end() ? "," : "", w->second.ms,
                  w->second.ms <= (avx512 ? 50 : 60) ? "met" : "NOT met");
    std::printf("\n");
  }
  return 0;
}
