// The RVQ-VAE modules (shapes, paper size, EMA codebooks, dead-code reset, quantizer dropout,
// latents vs codes) and the checkpoint file (round trip, truncated, mismatched, PyTorch interop).
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/nn/checkpoint.h"
#include "sh/nn/rvq.h"
#include "sh/nn/tokenizer.h"
#include "sh/testing/testing.h"

namespace sh::nn {
namespace {
namespace fs = std::filesystem;

RvqModelConfig tiny() { return parse_rvq_config(rvq_profile("tiny"), "tiny").model; }

int64_t parameter_count(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// A decoder as a stream gives one forward's frames for any chunking, at the tiny and the paper
// size (the paper's: width 512, dilations 9, 3, 1 at two rates).
TEST(DecoderStream, ChunksOfAnySizeEqualOneForwardOfTheWholeSequence) {
  for (const char* profile : {"tiny", "paper"}) {
    torch::manual_seed(4);
    const RvqModelConfig c = parse_rvq_config(rvq_profile(profile), profile).model;
    RvqVae m = make_part_model(motion::Part::kUpper, c);
    m->eval();
    torch::NoGradGuard no_grad;
    const torch::Tensor x = torch::randn({1, c.code_dim, 41});
    const torch::Tensor whole = m->decoder(x);
    DecoderStream stream(m->decoder);
    std::vector<torch::Tensor> parts;
    int64_t at = 0;
    for (int64_t size : {2, 0, 1, 17, 9}) {
      parts.push_back(stream.push(x.narrow(2, at, size)));
      at += size;
    }
    parts.push_back(stream.push(x.narrow(2, at, x.size(2) - at)));
    parts.push_back(stream.finish());
    const torch::Tensor streamed = torch::cat(parts, 2);
    ASSERT_EQ(streamed.sizes(), whole.sizes()) << profile;
    EXPECT_LT(((streamed - whole).abs().max() / whole.abs().max()).item<double>(), 1e-5) << profile;
  }
}

TEST(RvqVae, ShapesPerPartAndFourTimesDownsampling) {
  torch::manual_seed(0);
  const RvqModelConfig c = tiny();
  for (auto part : motion::kParts) {
    RvqVae m = make_part_model(part, c);
    const int d = motion::part_dims(part);
    const torch::Tensor x = torch::randn({2, 16, d});
    const VaeResult r = m->forward(x);
    EXPECT_EQ(r.recon.sizes(), x.sizes());
    EXPECT_EQ(r.rvq.codes.sizes(), (std::vector<int64_t>{2, 4, 6}));
    EXPECT_TRUE(std::isfinite(r.loss.item<double>()));
    m->eval();
    EXPECT_EQ(m->encode_latent(x).sizes(), (std::vector<int64_t>{2, 4, c.code_dim}));
  }
}

TEST(RvqVae, PaperSizeMatchesTheReferenceParameterCount) {
  // Width 512, 4x down, Resnet1D [9, 3, 1], upper body (78-d): 17.7 M parameters
  // (../shared/reference/stack-feasibility.md 1.3), plus 6 projections of 128 x 129.
  const RvqConfig paper = parse_rvq_config(rvq_profile("paper"), "paper");
  EXPECT_EQ(paper.model.codebook_size, 1024);
  EXPECT_EQ(paper.model.num_quantizers, 6);
  EXPECT_EQ(paper.model.code_dim, 128);
  RvqVae m = make_part_model(motion::Part::kUpper, paper.model);
  const int64_t n = parameter_count(*m);
  EXPECT_GT(n, 17'600'000);
  EXPECT_LT(n, 17'900'000);
  EXPECT_EQ(m->rvq->stages[0]->codebook.sizes(), (std::vector<int64_t>{1024, 128}));
}

TEST(Quantizer, InitialisesFromTheBatchAndEmaPullsCodesToTheirClusters) {
  torch::manual_seed(1);
  RvqModelConfig c = tiny();
  c.codebook_size = 4;
  c.code_dim = 2;
  c.gumbel_tau = 0;  // deterministic nearest codes
  c.dead_code_threshold = 0.0;
  c.ema_decay = 0.5;
  Quantizer q(c);
  q->train();
  // Four tight clusters.
  const torch::Tensor centres = torch::tensor({{5.f, 0.f}, {-5.f, 0.f}, {0.f, 5.f}, {0.f, -5.f}});
  auto batch = [&] {
    const torch::Tensor which = torch::arange(64) % 4;
    return centres.index_select(0, which) + 0.01 * torch::randn({64, 2});
  };
  q->forward(batch());
  EXPECT_EQ(q->inited.item<float>(), 1.0f);
  for (int i = 0; i < 30; ++i) q->forward(batch());
  // Every centre has a code within 0.05 of it, and eval picks that code.
  q->eval();
  const torch::Tensor cb = q->projected_codebook().detach();
  for (int k = 0; k < 4; ++k) {
    const torch::Tensor d = (cb - centres[k]).norm(2, 1);
    EXPECT_LT(d.min().item<float>(), 0.05) << "centre " << k;
    EXPECT_EQ(q->nearest(centres[k].unsqueeze(0)).item<int64_t>(), d.argmin().item<int64_t>());
  }
}

TEST(Quantizer, DeadCodesAreResetToBatchVectors) {
  torch::manual_seed(2);
  RvqModelConfig c = tiny();
  c.codebook_size = 8;
  c.code_dim = 3;
  Quantizer q(c);
  q->train();
  const torch::Tensor x0 = torch::randn({64, 3});
  q->forward(x0);
  // Far away from every code: all codes but the nearest few starve and are reset.
  const torch::Tensor x = torch::randn({4, 3}) + 100.0;
  const QuantizeResult r = q->forward(x);
  EXPECT_GT(r.resets, 0);
  int from_batch = 0;
  for (int k = 0; k < 8; ++k) {
    if (((q->codebook[k] - x).norm(2, 1).min().item<float>()) < 1e-5) ++from_batch;
  }
  EXPECT_GE(from_batch, r.resets);
}

TEST(ResidualVq, DropoutSkipsLaterStagesAndMoreStagesQuantizeBetter) {
  torch::manual_seed(3);
  RvqModelConfig c = tiny();
  c.quantizer_dropout = 1.0;  // always drop
  ResidualVq rvq(c);
  rvq->train();
  const torch::Tensor x = torch::randn({4, c.code_dim, 8});
  bool saw_partial = false;
  for (int i = 0; i < 10; ++i) {
    const RvqResult r = rvq->forward(x);
    EXPECT_GE(r.active, 1);
    EXPECT_LE(r.active, 6);
    if (r.active < 6) {
      saw_partial = true;
      EXPECT_EQ(r.codes.select(2, r.active).min().item<int64_t>(), -1);
    }
    EXPECT_GE(r.codes.select(2, 0).min().item<int64_t>(), 0);
  }
  EXPECT_TRUE(saw_partial);
  // Eval: the residual error after k stages shrinks with k.
  rvq->eval();
  const torch::Tensor codes = rvq->quantize_codes(x);
  double previous = 1e30;
  for (int k = 1; k <= 6; ++k) {
    torch::Tensor partial = codes.clone();
    if (k < 6) partial.slice(2, k).fill_(-1);
    const double err = (rvq->decode_codes(partial) - x).pow(2).mean().item<double>();
    EXPECT_LE(err, previous + 1e-6) << k << " stages";
    previous = err;
  }
}

TEST(RvqVae, LatentsDecodeAsTheirCodes) {
  torch::manual_seed(4);
  RvqVae m = make_part_model(motion::Part::kLower, tiny());
  m->train();
  for (int i = 0; i < 3; ++i) m->forward(torch::randn({4, 16, 57}));  // initialise codebooks
  m->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 32, 57});
  const torch::Tensor z = m->encode_latent(x);
  const torch::Tensor a = m->decode_latent(z), b = m->decode_codes(m->encode_codes(x));
  EXPECT_LT((a - b).abs().max().item<double>(), 1e-4);
}

// Decoding without autograd runs the convolutions through oneDNN directly (1.13 picks slower
// kernels for batch 1): the same motion as the autograd path, up to float rounding.
TEST(RvqVae, DecodingWithoutAutogradEqualsTheAutogradPath) {
  torch::manual_seed(6);
  RvqVae m = make_part_model(motion::Part::kUpper, tiny());
  m->train();
  for (int i = 0; i < 3; ++i) m->forward(torch::randn({4, 16, 78}));
  m->eval();
  const torch::Tensor z = m->encode_latent(torch::randn({1, 32, 78})).detach();
  const torch::Tensor with_grad = m->decode_latent(z);
  torch::NoGradGuard no_grad;
  const torch::Tensor without = m->decode_latent(z);
  EXPECT_GT(with_grad.abs().max().item<double>(), 0.01);
  EXPECT_LT((with_grad - without).abs().max().item<double>(), 1e-5);
}

// A tiny checkpoint as the trainer writes it.
Checkpoint tiny_checkpoint(const RvqConfig& cfg) {
  Checkpoint c;
  c.meta = {{"format", kCheckpointFormat}, {"version", 1}, {"step", 7}, {"config", to_json(cfg)},
            {"parts", {{"upper", 78}, {"hands", 180}, {"lower", 57}}}};
  torch::manual_seed(5);
  for (const auto& name : cfg.train.parts) {
    RvqVae m = make_part_model(motion::part_from_name(name), cfg.model);
    m->train();
    m->forward(torch::randn({2, 16, motion::part_dims(motion::part_from_name(name))}));
    add_module_state(*m, name + ".", &c);
  }
  c.tensors["stats.mean"] = torch::zeros({333}, torch::kFloat64);
  c.tensors["stats.std"] = torch::ones({333}, torch::kFloat64);
  return c;
}

TEST(Checkpoint, RoundTripIsBitExact) {
  const RvqConfig cfg = parse_rvq_config(rvq_profile("tiny"), "tiny");
  const Checkpoint c = tiny_checkpoint(cfg);
  const fs::path path = sh::testing::temp_dir("ckpt_roundtrip") / "c.pt";
  save_checkpoint(path, c);
  const Checkpoint back = load_checkpoint(path);
  EXPECT_EQ(back.meta, c.meta);
  ASSERT_EQ(back.tensors.size(), c.tensors.size());
  for (const auto& [k, t] : c.tensors) EXPECT_TRUE(torch::equal(back.tensors.at(k), t)) << k;
  const RvqTokenizer tok = RvqTokenizer::load(path);
  EXPECT_EQ(tok.step(), 7);
  EXPECT_EQ(tok.parts().size(), 3u);
}

// The dataset loaders encode clips with one tokenizer from several threads (gen_data.cpp): the
// same codes as from one thread. The threads start together on a fresh tokenizer each round, as
// the loaders do: the quantizers fill their codebook cache on the first call (it once raced).
TEST(Tokenizer, EncodesFromSeveralThreadsAsFromOne) {
  const RvqConfig cfg = parse_rvq_config(rvq_profile("tiny"), "tiny");
  const fs::path path = sh::testing::temp_dir("tok_threads") / "c.pt";
  save_checkpoint(path, tiny_checkpoint(cfg));
  torch::manual_seed(7);
  const torch::Tensor x = torch::randn({32, 333}, torch::kDouble);
  const motion::RowMatrixXd frames = Eigen::Map<const motion::RowMatrixXd>(x.data_ptr<double>(), 32, 333);
  const Encoded want = RvqTokenizer::load(path).encode(frames);
  std::atomic<int> mismatches{0};
  for (int round = 0; round < 20; ++round) {
    const RvqTokenizer tok = RvqTokenizer::load(path);
    std::atomic<bool> go{false};
    std::vector<std::thread> pool;
    for (int t = 0; t < 4; ++t) {
      pool.emplace_back([&] {
        while (!go.load()) std::this_thread::yield();
        const Encoded got = tok.encode(frames);
        for (size_t p = 0; p < want.parts.size(); ++p) mismatches += got.parts[p].codes != want.parts[p].codes;
      });
    }
    go = true;
    for (auto& t : pool) t.join();
  }
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Checkpoint, TruncatedForeignAndMismatchedFilesAreClearErrors) {
  const RvqConfig cfg = parse_rvq_config(rvq_profile("tiny"), "tiny");
  const fs::path dir = sh::testing::temp_dir("ckpt_bad");
  const fs::path good = dir / "good.pt";
  save_checkpoint(good, tiny_checkpoint(cfg));
  const std::string bytes = read_file(good);
  auto expect_error = [](const fs::path& p, const std::string& text) {
    try {
      RvqTokenizer::load(p);
      ADD_FAILURE() << p << ": expected an error mentioning " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.path(), p.string());
      EXPECT_NE(e.problem().find(text), std::string::npos) << e.problem();
    }
  };
  write_file_atomic(dir / "truncated.pt", bytes.substr(0, bytes.size() / 2));
  expect_error(dir / "truncated.pt", "truncated");
  write_file_atomic(dir / "empty.pt", "");
  expect_error(dir / "empty.pt", "empty");
  write_file_atomic(dir / "text.pt", "width: 128\n");
  expect_error(dir / "text.pt", "not a readable checkpoint");
  // The config says width 64, the tensors are of width 32.
  Checkpoint wide = tiny_checkpoint(cfg);
  wide.meta["config"]["model"]["width"] = 64;
  save_checkpoint(dir / "wide.pt", wide);
  expect_error(dir / "wide.pt", "has shape");
  // A part of another size than this build's.
  Checkpoint parts = tiny_checkpoint(cfg);
  parts.meta["parts"]["hands"] = 90;
  save_checkpoint(dir / "parts.pt", parts);
  expect_error(dir / "parts.pt", "part 'hands' has 90 dims");
  Checkpoint missing = tiny_checkpoint(cfg);
  missing.tensors.erase("lower.decoder.net.0.weight");
  save_checkpoint(dir / "missing.pt", missing);
  expect_error(dir / "missing.pt", "missing tensor 'lower.decoder.net.0.weight'");
  Checkpoint foreign = tiny_checkpoint(cfg);
  foreign.meta["format"] = "something-else";
  save_checkpoint(dir / "foreign.pt", foreign);
  expect_error(dir / "foreign.pt", "format");
  expect_error(dir / "absent.pt", "");
}

// Debian's python3-torch reads our checkpoint with torch.load and writes a plain-dict state
// dict back (as a PyTorch user would export one) that we load.
TEST(Checkpoint, PyTorchReadsAndWritesIt) {
  const char* python = "/usr/bin/python3";
  if (std::system((std::string(python) + " -c 'import torch' 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "python3-torch is not installed (apt-get install python3-torch)";
  }
  const RvqConfig cfg = parse_rvq_config(rvq_profile("tiny"), "tiny");
  const fs::path dir = sh::testing::temp_dir("ckpt_python");
  const Checkpoint c = tiny_checkpoint(cfg);
  save_checkpoint(dir / "cpp.pt", c);
  const std::string cmd = std::string(python) + " " + SH_NN_TEST_DIR + "/interop.py " + (dir / "cpp.pt").string() +
                          " " + (dir / "py.pt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Checkpoint back = load_checkpoint(dir / "py.pt");
  EXPECT_EQ(back.meta["step"], 8);  // the script bumps the step
  // The script doubled every upper-body weight.
  for (const auto& [k, t] : c.tensors) {
    const torch::Tensor expect = (k.rfind("upper.", 0) == 0 && t.is_floating_point()) ? t * 2 : t;
    EXPECT_TRUE(torch::allclose(back.tensors.at(k), expect)) << k;
  }
  const RvqTokenizer tok = RvqTokenizer::load(dir / "py.pt");
  EXPECT_EQ(tok.step(), 8);
}

}  // namespace
}  // namespace sh::nn
