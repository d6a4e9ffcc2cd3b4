// The denoiser (shapes, ablations, conditions), its config, the exact JVP against central finite
// differences, the four objectives (a few steps reduce the loss) and the samplers.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/nn/denoiser.h"
#include "sh/nn/denoiser_config.h"
#include "sh/nn/flow.h"

namespace sh::nn {
namespace {

DenoiserConfig tiny(const nlohmann::json& overrides = nlohmann::json::object()) {
  auto j = denoiser_profile("tiny");
  j.merge_patch(overrides);
  return parse_denoiser_config(j, "tiny");
}

struct Inputs {
  torch::Tensor z, t, r, g, seed;
  Condition cond;
};

Inputs inputs(const DenoiserConfig& c, int64_t b, uint64_t s = 0, torch::ScalarType dt = torch::kFloat) {
  auto gen = make_generator(s);
  Inputs in;
  const auto o = torch::TensorOptions().dtype(torch::kDouble);
  in.z = torch::randn({b, c.parts, c.tokens, c.latent_dim}, gen, o).to(dt);
  in.t = (0.2 + 0.7 * torch::rand({b}, gen, o)).to(dt);
  in.r = in.t * torch::rand({b}, gen, o).to(dt);
  in.g = torch::stack({1 + torch::rand({b}, gen, o), 0.5 * torch::rand({b}, gen, o), 0.5 + 0.5 * torch::rand({b}, gen, o)}, 1)
             .to(dt);
  in.seed = torch::randn({b, c.seed_tokens, c.parts, c.latent_dim}, gen, o).to(dt);
  in.cond.audio = torch::rand({b, c.frames(), c.audio_row()}, gen, o).to(dt);
  in.cond.emotion = torch::arange(b, torch::kLong) % c.num_emotions;
  in.cond.speaker = torch::full({b}, -1, torch::kLong);
  return in;
}

DenoiserOutput run(Denoiser& net, const Inputs& in) { return net->forward(in.z, in.t, in.r, in.g, in.seed, in.cond); }

double max_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }

// The t - r embedding starts at zero; give it weight so the JVP test sees that path too.
void randomise_zero_inits(Denoiser& net) {
  torch::NoGradGuard g;
  net->time_h->weight.normal_(0, 0.2);
}

TEST(DenoiserConfig, ProfilesParseAndRoundTrip) {
  for (const auto& name : denoiser_profiles()) {
    const DenoiserConfig c = parse_denoiser_config(denoiser_profile(name), name);
    EXPECT_EQ(c.profile, name);
    EXPECT_EQ(to_json(parse_denoiser_config(to_json(c), name)), to_json(c));
  }
  const DenoiserConfig p = parse_denoiser_config(denoiser_profile("paper"), "paper");
  EXPECT_EQ(p.d_model, 256);
  EXPECT_EQ(p.ff, 1024);
  EXPECT_EQ(p.cross_layers, 3);
  EXPECT_EQ(p.st_layers, 8);
  EXPECT_EQ(p.heads, 4);
  EXPECT_EQ(p.tokens, 32);
  EXPECT_EQ(p.seed_tokens, 4);
  EXPECT_EQ(p.objective, "imf");
  EXPECT_EQ(p.resolved_time_sampler(), "uniform");
  EXPECT_FALSE(p.cross_rope);  // paper-literal: Eq. 4 without RoPE or a condition norm
  EXPECT_FALSE(p.cond_norm);
  EXPECT_DOUBLE_EQ(p.emotion_dropout, 0.1);
  EXPECT_DOUBLE_EQ(p.speaker_dropout, 0.1);
  EXPECT_THROW(denoiser_profile("huge"), std::invalid_argument);
}

TEST(DenoiserConfig, RejectsUnknownKeysAndBadValuesNamingTheKey) {
  const auto expect_error = [](const nlohmann::json& patch, const std::string& word) {
    auto j = denoiser_profile("tiny");
    j.merge_patch(patch);
    try {
      parse_denoiser_config(j, "cfg.yaml");
      FAIL() << "accepted " << patch.dump();
    } catch (const Error& e) {
      EXPECT_EQ(e.path(), "cfg.yaml");
      EXPECT_NE(e.problem().find(word), std::string::npos) << e.what();
    }
  };
  expect_error({{"d_modle", 64}}, "d_modle");
  expect_error({{"objective", "ddpm"}}, "objective");
  expect_error({{"heads", 3}}, "d_model");
  expect_error({{"seed_tokens", 8}}, "seed_tokens");
  expect_error({{"delta_max", 0.0}}, "delta_max");
  expect_error({{"t_min_range", {0.6, 0.4}}}, "t_min_range");
  expect_error({{"jvp_tangent", "x"}}, "jvp_tangent");
  expect_error({{"emotion_dropout", 1.5}}, "emotion_dropout");
  expect_error({{"audio_input", "mel"}}, "audio_input");
  expect_error({{"objective", "flow"}, {"lambda_delta", 1.0}}, "lambda_delta");
  expect_error({{"audio_input", "wav"}, {"audio_channels", 3}}, "audio_channels");
  expect_error({{"speaker_dropout", -0.1}}, "speaker_dropout");
  expect_error({{"tokens", "many"}}, "tokens");
  expect_error({{"profile", "huge"}}, "huge");
}

TEST(Denoiser, OutputShapesAndInputChecks) {
  torch::manual_seed(0);
  const DenoiserConfig c = tiny();
  Denoiser net(c);
  auto in = inputs(c, 3);
  auto out = run(net, in);
  EXPECT_EQ(out.u.sizes(), in.z.sizes());
  EXPECT_EQ(out.v.sizes(), in.z.sizes());
  EXPECT_TRUE(torch::isfinite(out.u).all().item<bool>());
  EXPECT_GT(max_diff(out.u, out.v), 1e-4);  // two heads
  auto bad = in;
  bad.z = in.z.narrow(2, 0, c.tokens - 1);
  EXPECT_THROW(run(net, bad), std::invalid_argument);
  bad = in;
  bad.cond.audio = in.cond.audio.narrow(1, 0, c.frames() - 1);
  EXPECT_THROW(run(net, bad), std::invalid_argument);
  bad = in;
  bad.cond.emotion = torch::full({3}, c.num_emotions, torch::kLong);
  EXPECT_THROW(run(net, bad), std::invalid_argument);
  // The paper size: about the reference's 30 M parameters less its 3.4 M word embedding and
  // its large audio encoder.
  Denoiser paper(parse_denoiser_config(denoiser_profile("paper"), "paper"));
  const int64_t n = count_parameters(*paper);
  EXPECT_GT(n, 15'000'000);
  EXPECT_LT(n, 40'000'000);
}

// Attention over 3 keys (the parts) takes broadcast products and sums, over more keys batched
// matmuls: both must be softmax(q k^T / sqrt(hd)) v of the fused projection.
TEST(Attention, BothFormsAreScaledDotProductAttention) {
  torch::manual_seed(0);
  const int dim = 16, heads = 2, hd = dim / heads;
  Attention attn(dim, heads, 0.0, false);
  attn->eval();
  for (int64_t len : {3, 9}) {
    const auto x = torch::randn({4, len, dim});
    const auto got = attn->forward(x, torch::Tensor(), nullptr, nullptr);
    auto qkv = torch::matmul(x, attn->qkv->weight.t()) + attn->qkv->bias;  // (4, L, 3 dim)
    auto split = [&](int i) { return qkv.narrow(-1, i * dim, dim).view({4, len, heads, hd}).transpose(1, 2); };
    auto att = torch::softmax(torch::matmul(split(0), split(1).transpose(-1, -2)) / std::sqrt(double(hd)), -1);
    auto o = torch::matmul(att, split(2)).transpose(1, 2).reshape({4, len, dim});
    const auto want = torch::matmul(o, attn->out->weight.t()) + attn->out->bias;
    EXPECT_LT(max_diff(got, want), 1e-5) << len << " keys";
  }
}

// Without autograd the convolutions run oneDNN directly and the linears as addmm: the same
// outputs as the autograd path, up to float rounding.
TEST(Denoiser, InferenceKernelsGiveTheAutogradForward) {
  torch::manual_seed(0);
  const DenoiserConfig c = tiny();
  Denoiser net(c);
  net->eval();
  const auto in = inputs(c, 2);
  const auto with_grad = run(net, in);
  torch::NoGradGuard no_grad;
  const auto without = run(net, in);
  EXPECT_GT(with_grad.u.abs().max().item<double>(), 0.1);
  EXPECT_LT(max_diff(with_grad.u, without.u), 1e-5);
  EXPECT_LT(max_diff(with_grad.v, without.v), 1e-5);
}

TEST(Denoiser, AblationsRemoveTheirBlocks) {
  torch::manual_seed(0);
  Denoiser full(tiny());
  const int64_t n = count_parameters(*full);
  for (const char* key :
       {"temporal_attention", "spatial_attention", "affect_condition", "speaker_condition", "cond_norm"}) {
    torch::manual_seed(0);
    Denoiser ablated(tiny({{key, false}}));
    EXPECT_LT(count_parameters(*ablated), n) << key;
  }
}

TEST(Denoiser, ConditionsAndGuidanceChangeTheOutput) {
  torch::manual_seed(0);
  const DenoiserConfig c = tiny();
  Denoiser net(c);
  randomise_zero_inits(net);
  net->eval();
  torch::NoGradGuard ng;
  auto in = inputs(c, 2);
  const auto base = run(net, in).u;
  EXPECT_EQ(max_diff(run(net, in).u, base), 0.0);  // eval is deterministic

  auto other = in;
  other.cond.emotion = (in.cond.emotion + 3) % c.num_emotions;
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "emotion";
  other = in;
  other.cond.speaker = torch::full({2}, 5, torch::kLong);
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "speaker";
  other = in;
  other.cond.audio = torch::rand_like(in.cond.audio);
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "audio";
  other = in;
  other.g.select(1, 0).fill_(2.0);
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "guidance";
  other = in;
  other.seed = torch::randn_like(in.seed);
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "seed";
  other = in;
  other.r = in.t.clone();
  EXPECT_GT(max_diff(run(net, other).u, base), 1e-5) << "interval t - r";

  // Dropped condition: the null sequence, whatever the audio and labels.
  auto dropped = in;
  dropped.cond.keep = torch::tensor({false, true});
  auto d1 = run(net, dropped).u;
  dropped.cond.audio = torch::rand_like(in.cond.audio);
  dropped.cond.emotion = torch::tensor({5, 1}, torch::kLong);
  auto d2 = run(net, dropped).u;
  EXPECT_LT(max_diff(d1[0], d2[0]), 1e-6);
  EXPECT_GT(max_diff(d1[1], d2[1]), 1e-5);
  EXPECT_GT(max_diff(d1[0], base[0]), 1e-5);

  // Without the affective condition the emotion does nothing; the speaker still counts.
  torch::manual_seed(0);
  Denoiser plain(tiny({{"affect_condition", false}}));
  randomise_zero_inits(plain);
  plain->eval();
  other = in;
  other.cond.emotion = (in.cond.emotion + 3) % c.num_emotions;
  EXPECT_EQ(max_diff(run(plain, other).u, run(plain, in).u), 0.0);
  other = in;
  other.cond.speaker = torch::full({2}, 5, torch::kLong);
  EXPECT_GT(max_diff(run(plain, other).u, run(plain, in).u), 1e-5) << "speaker without the affective condition";
}

// The paper's audio path: 2 x 512 values per motion frame through the strided encoder, one
// condition vector per token, each token's output moved by its own audio and (through the
// receptive field) its neighbours', never by audio a window away; the JVP stays exact.
TEST(Denoiser, WavAudioPathEncodesEachTokensSamples) {
  torch::manual_seed(0);
  const DenoiserConfig c = tiny({{"audio_input", "wav"}});
  EXPECT_EQ(c.audio_row(), 1024);
  Denoiser net(c);
  net->eval();
  EXPECT_TRUE(static_cast<bool>(net->wav_audio));
  EXPECT_FALSE(static_cast<bool>(net->audio));
  torch::NoGradGuard ng;
  const auto in = inputs(c, 2);
  const auto seq = net->wav_audio(in.cond.audio);
  ASSERT_EQ(seq.sizes(), (std::vector<int64_t>{2, c.tokens, c.cond_dim()}));
  auto changed = in.cond.audio.clone();
  changed.select(1, c.frames() - 1).mul_(3.0);  // the last motion frame's samples
  const auto diff = (net->wav_audio(changed) - seq).abs().amax({0, 2});  // per token
  EXPECT_GT(diff[c.tokens - 1].item<double>(), 1e-6);
  EXPECT_EQ(diff[0].item<double>(), 0.0);
  auto bad = in;
  bad.cond.audio = torch::rand({2, c.frames(), c.audio_channels});
  EXPECT_THROW(run(net, bad), std::invalid_argument);
}

// Cross-attention RoPE off: the condition has no position signal left, so the cross-attention
// output is the same whatever order the audio tokens come in (the token-rate pooling keeps each
// token's frames together). With RoPE on the order matters.
TEST(Denoiser, CrossAttentionRopeIsWhatLetsATokenFindItsAudio) {
  for (bool rope : {false, true}) {
    torch::manual_seed(4);
    const DenoiserConfig c = tiny({{"cross_rope", rope}, {"cond_norm", false}});
    Denoiser net(c);
    net->eval();
    torch::NoGradGuard ng;
    const auto in = inputs(c, 2);
    auto h = torch::randn({2, c.tokens, c.cond_dim()});
    auto cond = torch::randn({2, c.tokens, c.cond_dim()});
    const auto perm = torch::randperm(c.tokens, torch::kLong);
    auto block = net->cross[0]->as<CrossBlock>();
    const auto a = block->forward(h, cond, net->rope_cross);
    const auto b = block->forward(h, cond.index_select(1, perm), net->rope_cross);
    if (rope)
      EXPECT_GT(max_diff(a, b), 1e-4);
    else
      EXPECT_LT(max_diff(a, b), 1e-5);
    EXPECT_EQ(static_cast<bool>(block->norm_c), false);
  }
}

// Label dropout trains the "unknown" rows: with it their gradient is non-zero, without it (and
// with no sample labelled unknown) exactly zero.
TEST(Objectives, LabelDropoutTrainsTheUnknownRows) {
  for (double p : {0.0, 0.5}) {
    torch::manual_seed(3);
    const DenoiserConfig c = tiny({{"emotion_dropout", p}, {"speaker_dropout", p}, {"cond_dropout", 0.0}, {"drop_path", 0.0}});
    Denoiser net(c);
    net->train();
    auto in = inputs(c, 8, 4);
    in.cond.speaker = torch::arange(8, torch::kLong) % c.num_speakers;
    FlowBatch batch{in.z * 0.5, in.cond};
    auto gen = make_generator(2);
    flow_loss(net, c, batch, gen).loss.backward();
    const double ge = net->emotion->weight.grad()[c.num_emotions].abs().max().item<double>();
    const double gs = net->speaker->weight.grad()[c.num_speakers].abs().max().item<double>();
    const double known = net->emotion->weight.grad().narrow(0, 0, c.num_emotions).abs().max().item<double>();
    EXPECT_GT(known, 0.0);
    if (p == 0.0) {
      EXPECT_EQ(ge, 0.0);
      EXPECT_EQ(gs, 0.0);
    } else {
      EXPECT_GT(ge, 0.0);
      EXPECT_GT(gs, 0.0);
    }
  }
}


// The JVP of u along (tz, tt) against central differences, in double precision.
void check_jvp(const DenoiserConfig& c, int64_t b) {
  torch::manual_seed(1);
  Denoiser net(c);
  randomise_zero_inits(net);
  net->to(torch::kDouble);
  net->eval();
  auto in = inputs(c, b, 3, torch::kDouble);
  auto gen = make_generator(9);
  auto tz = torch::randn(in.z.sizes(), gen, torch::kDouble);
  auto tt = torch::rand({b}, gen, torch::kDouble) + 0.5;
  auto j = denoiser_jvp(net, in.z, in.t, in.r, in.g, in.seed, in.cond, tz, tt);
  torch::NoGradGuard ng;
  const double h = 1e-5;
  auto plus = net->forward(in.z + h * tz, in.t + h * tt, in.r, in.g, in.seed, in.cond).u;
  auto minus = net->forward(in.z - h * tz, in.t - h * tt, in.r, in.g, in.seed, in.cond).u;
  auto fd = (plus - minus) / (2 * h);
  const double rel = ((j.du - fd).norm() / fd.norm()).item<double>();
  EXPECT_LT(rel, 1e-3) << c.profile;
  EXPECT_LT(rel, 1e-6) << c.profile << " (double precision should do far better than the goal)";
  EXPECT_GT(fd.norm().item<double>(), 1e-3);
  // The primal of the dual forward is the ordinary forward.
  auto u = net->forward(in.z, in.t, in.r, in.g, in.seed, in.cond).u;
  EXPECT_LT(max_diff(j.u.detach(), u), 1e-10);
  // The t path alone: d/dt with tz = 0.
  auto jt = denoiser_jvp(net, in.z, in.t, in.r, in.g, in.seed, in.cond, torch::zeros_like(tz), tt);
  auto fdt = (net->forward(in.z, in.t + h * tt, in.r, in.g, in.seed, in.cond).u -
              net->forward(in.z, in.t - h * tt, in.r, in.g, in.seed, in.cond).u) /
             (2 * h);
  EXPECT_LT(((jt.du - fdt).norm() / fdt.norm()).item<double>(), 1e-3) << c.profile << " t only";
  std::printf("JVP vs central differences (%s): relative error %.3g (z and t), |du| %.3g\n", c.profile.c_str(),
              rel, fd.norm().item<double>());
}

TEST(Jvp, EqualsCentralDifferencesTiny) { check_jvp(tiny(), 3); }
TEST(Jvp, EqualsCentralDifferencesWavAudio) { check_jvp(tiny({{"audio_input", "wav"}}), 2); }

TEST(Jvp, EqualsCentralDifferencesPaperSize) {
  check_jvp(parse_denoiser_config(denoiser_profile("paper"), "paper"), 1);
}

TEST(Jvp, PrimalKeepsItsGradient) {
  // The loss backpropagates through the dual forward's u: its parameter gradient must equal the
  // ordinary forward's.
  torch::manual_seed(2);
  const DenoiserConfig c = tiny();
  Denoiser net(c);
  randomise_zero_inits(net);
  net->eval();
  auto in = inputs(c, 2);
  auto j = denoiser_jvp(net, in.z, in.t, in.r, in.g, in.seed, in.cond, torch::randn_like(in.z), torch::ones_like(in.t));
  EXPECT_FALSE(j.du.requires_grad());
  (j.u.pow(2).sum() + j.v.sum()).backward();
  std::vector<torch::Tensor> g1;
  for (auto& p : net->parameters()) g1.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
  net->zero_grad();
  auto out = run(net, in);
  (out.u.pow(2).sum() + out.v.sum()).backward();
  auto params = net->parameters();
  int compared = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    ASSERT_EQ(params[i].grad().defined(), g1[i].defined()) << i;  // null_cond is unused here
    if (!g1[i].defined()) continue;
    EXPECT_LT(max_diff(params[i].grad(), g1[i]), 1e-4) << i;
    ++compared;
  }
  EXPECT_GE(compared, static_cast<int>(params.size()) - 1);
}

// Adam steps on one fixed batch (same noise and times each step): the first and last values of
// the loss and of one of its scalars.
struct Fit {
  double first = 0, last = 0, first_key = 0, last_key = 0;
};
Fit fit_fixed_batch(const DenoiserConfig& c, int steps, const std::string& key) {
  torch::manual_seed(3);
  Denoiser net(c);
  net->train();
  auto in = inputs(c, 8, 4);
  FlowBatch batch{in.z * 0.5, in.cond};
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(2e-3));
  Fit f;
  for (int i = 0; i < steps; ++i) {
    auto gen = make_generator(11);
    auto res = flow_loss(net, c, batch, gen);
    EXPECT_TRUE(std::isfinite(res.scalars.at("loss"))) << c.objective;
    if (i == 0) f.first = res.scalars.at("loss"), f.first_key = res.scalars.at(key);
    f.last = res.scalars.at("loss");
    f.last_key = res.scalars.at(key);
    opt.zero_grad();
    res.loss.backward();
    opt.step();
  }
  std::printf("%s: loss %.4f -> %.4f, %s %.4f -> %.4f in %d steps\n", c.objective.c_str(), f.first, f.last,
              key.c_str(), f.first_key, f.last_key, steps);
  return f;
}

// A few steps lower each objective's loss. The reported loss is adaptively weighted, L / (L +
// 0.01): near 1 while L >> 0.01, so it only has to fall; the plain MSE has to fall by a fifth.
void check_objective_learns(const std::string& objective) {
  const std::string key = objective == "shortcut" ? "mse_fm" : "mse_u";
  const Fit f = fit_fixed_batch(tiny({{"objective", objective}, {"drop_path", 0.0}, {"cond_dropout", 0.0}}), 40, key);
  EXPECT_LT(f.last, f.first) << objective;
  EXPECT_LT(f.last_key, 0.8 * f.first_key) << objective << " " << key;
}

TEST(Objectives, ImprovedMeanFlowLearns) { check_objective_learns("imf"); }

// The token-difference term: absent by default, reported and learnt when weighted.
TEST(Objectives, TokenDifferenceLossIsReportedAndLearns) {
  torch::manual_seed(3);
  auto in = inputs(tiny(), 8, 4);
  FlowBatch batch{in.z * 0.5, in.cond};
  auto gen = make_generator(11);
  Denoiser plain(tiny());
  EXPECT_EQ(flow_loss(plain, tiny(), batch, gen).scalars.count("mse_delta"), 0u);
  const Fit f = fit_fixed_batch(tiny({{"lambda_delta", 1.0}, {"drop_path", 0.0}}), 30, "mse_delta");
  EXPECT_GT(f.first_key, 0.0);
  EXPECT_LT(f.last_key, 0.8 * f.first_key);
}

// Both JVP tangents train: the net's own v (iMF) and the guided target v* (the paper as written).
TEST(Objectives, BothJvpTangentsLearn) {
  for (const char* tangent : {"model", "target"}) {
    const Fit f = fit_fixed_batch(tiny({{"jvp_tangent", tangent}, {"drop_path", 0.0}, {"omega_max", 1.0}}), 30, "mse_u");
    EXPECT_LT(f.last_key, 0.8 * f.first_key) << tangent;
  }
}

TEST(Objectives, MeanFlowLearns) { check_objective_learns("meanflow"); }
TEST(Objectives, ShortcutLearns) { check_objective_learns("shortcut"); }
TEST(Objectives, FlowMatchingLearns) { check_objective_learns("flow"); }

TEST(Objectives, SeedPositionsDoNotEnterTheLoss) {
  // With no attention, no cross-attention and no seed embedding every token is processed on its
  // own, so the loss's gradient at the seed positions of x0 is zero exactly when the seed
  // positions are masked out of the loss.
  for (const std::string objective : {"imf", "meanflow", "shortcut", "flow"}) {
    torch::manual_seed(5);
    const DenoiserConfig c = tiny({{"drop_path", 0.0},
                                   {"objective", objective},
                                   {"temporal_attention", false},
                                   {"spatial_attention", false},
                                   {"cross_layers", 0}});
    Denoiser net(c);
    {
      torch::NoGradGuard g;
      net->seed_proj->weight.zero_();
    }
    auto in = inputs(c, 4, 6);
    auto x0 = in.z.clone().requires_grad_(true);
    FlowBatch batch{x0, in.cond};
    auto gen = make_generator(1);
    flow_loss(net, c, batch, gen).loss.backward();
    const auto gseed = x0.grad().narrow(2, 0, c.seed_tokens).abs().max().item<double>();
    const auto grest = x0.grad().narrow(2, c.seed_tokens, c.tokens - c.seed_tokens).abs().max().item<double>();
    EXPECT_EQ(gseed, 0.0) << objective;
    EXPECT_GT(grest, 0.0) << objective;
  }
}

TEST(Samplers, DeterministicClampedAndCounted) {
  torch::manual_seed(7);
  for (const std::string objective : {"imf", "flow"}) {
    const DenoiserConfig c = tiny({{"objective", objective}});
    Denoiser net(c);
    auto in = inputs(c, 2, 8);
    struct Case {
      std::string method;
      int steps, nfe;
    };
    for (const Case& k : {Case{"onestep", 1, 1}, Case{"meanflow_steps", 2, 2}, Case{"shortcut", 8, 8},
                          Case{"euler", 25, 25}, Case{"arkode", 0, -1}}) {
      SampleOptions o;
      o.method = k.method;
      o.steps = k.steps;
      SampleStats s1, s2;
      auto a = sample(net, c, in.z, in.seed, in.cond, o, &s1);
      auto b = sample(net, c, in.z, in.seed, in.cond, o, &s2);
      EXPECT_EQ(max_diff(a, b), 0.0) << k.method;
      EXPECT_EQ(a.sizes(), in.z.sizes());
      EXPECT_EQ(max_diff(a.narrow(2, 0, c.seed_tokens), in.seed.permute({0, 2, 1, 3})), 0.0) << k.method;
      EXPECT_GT(max_diff(a.narrow(2, c.seed_tokens, c.tokens - c.seed_tokens),
                         in.z.narrow(2, c.seed_tokens, c.tokens - c.seed_tokens)),
                1e-3);
      if (k.nfe > 0) EXPECT_EQ(s1.nfe, k.nfe) << k.method;
      else EXPECT_GE(s1.nfe, 6) << k.method;  // at least one Dormand-Prince step
      EXPECT_EQ(s1.nfe, s2.nfe);
    }
    // The guidance scale changes the one-step result (input for imf, CFG pair otherwise).
    SampleOptions o1, o2;
    o2.cfg = 1.0;
    EXPECT_GT(max_diff(sample(net, c, in.z, in.seed, in.cond, o1), sample(net, c, in.z, in.seed, in.cond, o2)), 1e-5)
        << objective;
    EXPECT_THROW(
        [&] {
          SampleOptions bad;
          bad.method = "rk4";
          sample(net, c, in.z, in.seed, in.cond, bad);
        }(),
        std::invalid_argument);
  }
}

TEST(Samplers, OneStepIsNoiseMinusU) {
  torch::manual_seed(8);
  const DenoiserConfig c = tiny();
  Denoiser net(c);
  auto in = inputs(c, 2, 9);
  SampleOptions o;
  o.cfg = 1.5;
  o.t_min = 0.1;
  o.t_max = 0.9;
  auto z0 = sample(net, c, in.z, in.seed, in.cond, o);
  torch::NoGradGuard g;
  auto guid = torch::tensor({1.5, 0.1, 0.9}).repeat({2, 1});
  auto u = net->forward(in.z, torch::ones({2}), torch::zeros({2}), guid, in.seed, in.cond).u;
  auto want = in.z - u;
  EXPECT_LT(max_diff(z0.narrow(2, c.seed_tokens, c.tokens - c.seed_tokens),
                     want.narrow(2, c.seed_tokens, c.tokens - c.seed_tokens)),
            1e-5);
}

TEST(Samplers, EmotionGuidanceExtrapolatesFromTheUnknownEmotion) {
  // One step, imf (the guidance is an input) and flow (classic CFG pair): with emotion guidance
  // g the step is the plain step's u plus g (u - u with the emotion unknown), speech kept.
  for (const std::string objective : {"imf", "flow"}) {
    torch::manual_seed(9);
    const DenoiserConfig c = tiny({{"objective", objective}});
    Denoiser net(c);
    auto in = inputs(c, 2, 10);
    ASSERT_TRUE(in.cond.emotion.defined());
    SampleOptions plain, guided;
    guided.emotion_guidance = 2.0;
    SampleStats sp, sg;
    const auto z_plain = sample(net, c, in.z, in.seed, in.cond, plain, &sp);
    const auto z_guided = sample(net, c, in.z, in.seed, in.cond, guided, &sg);
    Condition unknown = in.cond;
    unknown.emotion = torch::Tensor();
    const auto z_unknown = sample(net, c, in.z, in.seed, unknown, plain);
    // z = eps - u: the guided result is z_plain - g (u_c - u_unknown). For imf (one forward)
    // z_plain - z_unknown = -(u_c - u_unknown); with classic CFG (null branch shared) it is
    // -cfg (u_c - u_unknown).
    const double per = objective == "imf" ? 1.0 : plain.cfg;
    const auto want = z_plain + (2.0 / per) * (z_plain - z_unknown);
    const auto fresh = [&](const torch::Tensor& z) { return z.narrow(2, c.seed_tokens, c.tokens - c.seed_tokens); };
    EXPECT_LT(max_diff(fresh(z_guided), fresh(want)), 1e-4) << objective;
    EXPECT_GT(max_diff(fresh(z_guided), fresh(z_plain)), 1e-4) << objective;
    EXPECT_EQ(sg.nfe, sp.nfe) << "one batched forward per step";
    // An unknown emotion asked: nothing to steer by, the plain step.
    EXPECT_LT(max_diff(fresh(sample(net, c, in.z, in.seed, unknown, guided)), fresh(z_unknown)), 1e-5) << objective;
  }
  const DenoiserConfig no_affect = tiny({{"affect_condition", false}});
  Denoiser net(no_affect);
  auto in = inputs(no_affect, 1, 11);
  SampleOptions guided;
  guided.emotion_guidance = 1.0;
  EXPECT_THROW(sample(net, no_affect, in.z, in.seed, in.cond, guided), std::invalid_argument);
}

TEST(Samplers, ArkodeIntegratesALinearFieldExactly) {
  // dz/dt = a z from t = 1 to 0: z(0) = z(1) exp(-a), per element rates a.
  auto z1 = torch::randn({2, 3, 4, 5}, torch::kFloat);
  auto a = torch::linspace(-2, 2, z1.numel()).view(z1.sizes());
  SampleStats s;
  auto z0 = integrate_arkode([&](const torch::Tensor& z, double) { return a * z; }, z1, 1.0, 0.0, 1e-7, 1e-9, &s);
  auto want = z1 * torch::exp(-a);
  EXPECT_LT(max_diff(z0, want), 1e-5);
  EXPECT_GT(s.nfe, 6);
  EXPECT_GT(s.steps, 1);
  // A time-dependent field: dz/dt = 2 t -> z(0) = z(1) - 1.
  auto z0b = integrate_arkode([&](const torch::Tensor& z, double t) { return torch::full_like(z, 2 * t); }, z1, 1.0,
                              0.0, 1e-6, 1e-8);
  EXPECT_LT(max_diff(z0b, z1 - 1), 1e-5);
}

}  // namespace
}  // namespace sh::nn
