#include "sh/generate/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "sh/audio/features.h"
#include "sh/core/error.h"
#include "sh/motion/clip.h"
#include "sh/motion/emotions.h"
#include "sh/motion/frame333.h"
#include "sh/motion/parts.h"
#include "sh/nn/flow.h"
#include "sh/nn/gen_model.h"
#include "sh/nn/layers.h"
#include "sh/nn/precision.h"
#include "sh/nn/tokenizer.h"

namespace sh::generate {
namespace fs = std::filesystem;
using motion::RowMatrixXd;

namespace {
constexpr int kSampleRate = 16000;
constexpr int kFps = 30;
// Features of a window are computed from a slice that starts this many frames earlier (the
// onset envelope's STFT and filters reach back); slices start on multiples of 3 frames, where
// 16 kHz / 30 fps frame spans fall on whole samples, so slice-relative spans equal global ones.
constexpr int kMarginFrames = 30;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

struct Generator::Impl {
  nn::GenModel model;
  nn::RvqTokenizer tokenizer;
  std::vector<motion::Part> parts;
  torch::Tensor seed0;  // (1, h, P, D): latents of the train-mean pose
  torch::Device device{torch::kCPU};
  torch::ScalarType dtype = torch::kFloat32;  // of the networks and their inputs
  std::string precision = "fp32";
};

Generator::Generator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Generator::Generator(Generator&&) noexcept = default;
Generator& Generator::operator=(Generator&&) noexcept = default;
Generator::~Generator() = default;

Generator Generator::load(const fs::path& run, const std::string& device, const std::string& precision) {
  nn::require_precision(precision, device);  // before anything is read: the clear refusal comes first
  try {
    nn::GenModel model = nn::load_gen_model(run, device);
    if (!fs::exists(model.tokenizer)) throw Error(model.tokenizer.string(), "missing: the run's tokenizer copy");
    nn::RvqTokenizer tok = nn::RvqTokenizer::load(model.tokenizer, device, precision);
    const nn::DenoiserConfig& c = model.config;
    if (tok.config().model.code_dim != c.latent_dim || static_cast<int>(tok.parts().size()) != c.parts ||
        tok.config().model.downsample() != c.frames_per_token) {
      throw Error(model.tokenizer.string(), "does not match the generator's latent shape");
    }
    auto impl = std::make_unique<Impl>(Impl{std::move(model), std::move(tok), {}, {}, torch::Device(device)});
    impl->parts = impl->tokenizer.parts();
    impl->precision = precision;
    if (precision == "bf16") {
      impl->dtype = torch::kBFloat16;
      impl->model.net->to(torch::kBFloat16);
    } else if (precision == "int8") {
      nn::quantize_int8(*impl->model.net);
    }
    // The first window's seed: the train-mean pose held for h tokens.
    const int h = impl->model.config.seed_tokens, fpt = impl->model.config.frames_per_token;
    const RowMatrixXd rest = impl->tokenizer.stats().mean.transpose().replicate(h * fpt, 1);
    const nn::Encoded e = impl->tokenizer.encode(rest);
    torch::Tensor seed = torch::zeros({1, h, c.parts, c.latent_dim});
    for (int p = 0; p < c.parts; ++p) {
      const auto& lat = e.find(impl->parts[static_cast<size_t>(p)])->latent;
      for (int k = 0; k < h; ++k) {
        for (int d = 0; d < c.latent_dim; ++d) seed[0][k][p][d] = lat(k, d);
      }
    }
    impl->seed0 = seed.to(impl->device, impl->dtype);
    return Generator(std::move(impl));
  } catch (const c10::Error& e) {
    throw std::runtime_error(std::string("libtorch: ") + e.what_without_backtrace());
  }
}

int Generator::window_frames() const { return impl_->model.config.frames(); }
int Generator::seed_frames() const { return impl_->model.config.seed_tokens * impl_->model.config.frames_per_token; }
int64_t Generator::step() const { return impl_->model.step; }
int Generator::num_speakers() const { return impl_->model.config.num_speakers; }

std::vector<std::string> Generator::emotions() const {
  std::vector<std::string> names;
  // BEAT2's eight, then AffectMoCap's enthusiasm for a model fine-tuned with nine.
  for (int e = 0; e < std::min(impl_->model.config.num_emotions, motion::kNumEmotionLabels); ++e) {
    names.emplace_back(motion::emotion_name(e));
  }
  names.emplace_back("unknown");
  return names;
}

nlohmann::json Generator::describe() const {
  return {{"checkpoint", impl_->model.checkpoint.string()},
          {"tokenizer", impl_->model.tokenizer.string()},
          {"step", impl_->model.step},
          {"ema_weights", impl_->model.ema},
          {"parameters", nn::count_parameters(*impl_->model.net)},
          {"precision", impl_->precision},
          {"config", nn::to_json(impl_->model.config)}};
}

void Generator::check(const GenerateOptions& o) const {
  const std::vector<std::string> names = emotions();
  std::string lower = o.emotion;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char ch) { return std::tolower(ch); });
  if (std::find(names.begin(), names.end(), lower) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw Error("--emotion", "unknown emotion '" + o.emotion + "' (valid: " + list + ")");
  }
  if (o.speaker != -1 && (o.speaker < 1 || o.speaker >= num_speakers())) {
    throw Error("--speaker", "unknown speaker " + std::to_string(o.speaker) + " (valid: 1-" +
                                 std::to_string(num_speakers() - 1) + ", or -1 for unknown)");
  }
  if (o.hop_frames < 0 || o.hop_frames > window_frames() - seed_frames() ||
      o.hop_frames % impl_->model.config.frames_per_token != 0 || (o.hop_frames == 0 && window_frames() <= seed_frames())) {
    throw Error("--hop", "hop must be a multiple of " + std::to_string(impl_->model.config.frames_per_token) +
                             " in 1.." + std::to_string(window_frames() - seed_frames()));
  }
  if (o.lookahead_frames < 0) throw Error("--lookahead", "must be >= 0");
  if (o.seam_blend_tokens < 0) throw Error("--seam-blend", "must be >= 0");
  if (o.emotion_guidance && *o.emotion_guidance != 0 && !impl_->model.config.affect_condition) {
    throw Error("--emotion-guidance", "this model was trained without the affective condition: nothing to steer by");
  }
}

struct Stream::State {
  const Generator::Impl* g = nullptr;
  GenerateOptions o;
  int64_t emotion = -1;
  std::vector<float> buffer;  // samples from buffer_start on
  int64_t buffer_start = 0, received = 0;
  int next_window = 0;
  torch::Tensor seed;
  // The latent stream (parts side by side, P*D per token) goes into the decoders as it is
  // made; the stream keeps only its last token (the next window's seam blend reads it).
  std::unique_ptr<nn::LatentDecoder> decoder;
  Eigen::RowVectorXf last_token;
  int64_t frames_out = 0;
  StreamStats stats;
  bool finished = false;

  int W() const { return g->model.config.frames(); }

  // Audio features (W x C, normalised) of window i; frames past the audio are zero.
  torch::Tensor features(int i) {
    const int64_t start = int64_t(i) * o.hop_frames;
    const int64_t k0 = std::max<int64_t>(0, start - kMarginFrames) / 3 * 3;
    const int64_t k1 = start + W() + o.lookahead_frames;
    const int64_t s0 = audio::motion_frame_span(k0, kSampleRate, kFps).begin;
    const int64_t s1 = std::min(received, audio::motion_frame_span(k1, kSampleRate, kFps).begin);
    std::vector<float> slice;
    if (s1 > s0) slice.assign(buffer.begin() + (s0 - buffer_start), buffer.begin() + (s1 - buffer_start));
    const auto& norm = g->model.audio_norm;
    const int C = static_cast<int>(norm.mean.size());
    torch::Tensor out = torch::empty({1, W(), C});
    float* p = out.data_ptr<float>();
    const auto fill = [&](const auto& values) {
      for (int k = 0; k < W(); ++k) {
        for (int c = 0; c < C; ++c) p[k * C + c] = (values(start - k0 + k, c) - norm.mean[c]) / norm.std[c];
      }
    };
    if (g->model.config.audio_input == "wav") {
      fill(audio::sample_features(slice, kSampleRate, k1 - k0).values);
    } else {
      audio::FrameFeatureOptions fo;
      fo.num_frames = k1 - k0;
      fill(audio::frame_features(slice, kSampleRate, fo).values);
    }
    return out.to(g->device, g->dtype);
  }

  // seam_blend_tokens, in place: z0 (1, P, N, D), float on the CPU and the window's own tensor
  // (nn::sample returns a fresh one); its tokens from first_new on are new, the stream's last
  // token (the seed's last) comes before them.
  void blend_seam(torch::Tensor& z0, int first_new) {
    const nn::DenoiserConfig& c = g->model.config;
    const int B = o.seam_blend_tokens;
    if (B <= 0 || first_new >= c.tokens || last_token.size() == 0) return;
    for (int p = 0; p < c.parts; ++p) {
      Eigen::Map<motion::RowMatrixXf> m(z0[0][p].data_ptr<float>(), c.tokens, c.latent_dim);
      blend_seam_tokens(m, first_new, last_token.segment(int64_t(p) * c.latent_dim, c.latent_dim), B);
    }
  }

  // Window i's new tokens (window 0: all of them), decoded as far as they make frames final.
  MotionWindow make_window(int i) {
    const nn::DenoiserConfig& c = g->model.config;
    auto t0 = std::chrono::steady_clock::now();
    nn::Condition cond;
    cond.audio = features(i);
    cond.emotion = torch::full({1}, emotion, torch::kInt64).to(g->device);
    cond.speaker = torch::full({1}, int64_t(o.speaker), torch::kInt64).to(g->device);
    stats.features_s += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    at::Generator rng = nn::make_generator(o.seed * 1000003ULL + static_cast<uint64_t>(i));
    const torch::Tensor noise =
        torch::randn({1, c.parts, c.tokens, c.latent_dim}, rng, torch::TensorOptions().dtype(torch::kFloat32))
            .to(g->device, g->dtype);
    nn::SampleOptions so;
    so.method = o.method;
    so.steps = o.steps;
    so.cfg = o.cfg;
    so.t_min = o.t_min;
    so.t_max = o.t_max;
    so.emotion_guidance = o.emotion_guidance ? *o.emotion_guidance : c.affect_condition ? kDefaultEmotionGuidance : 0.0;
    nn::SampleStats ss;
    nn::Denoiser net = g->model.net;  // a handle: the module is shared, sampling does not change it
    torch::Tensor z0 = nn::sample(net, c, noise, seed, cond, so, &ss).to(torch::kCPU, torch::kFloat32).contiguous();
    stats.nfe += ss.nfe;
    stats.denoise_s += seconds_since(t0);
    const int hop_tokens = o.hop_frames / c.frames_per_token;
    const int first_new = i == 0 ? 0 : c.tokens - hop_tokens;
    if (i > 0) blend_seam(z0, first_new);
    seed = nn::seed_tokens(z0.narrow(2, hop_tokens, c.seed_tokens), c.seed_tokens).to(g->device, g->dtype);
    motion::RowMatrixXf fresh(c.tokens - first_new, int64_t(c.parts) * c.latent_dim);
    for (int p = 0; p < c.parts; ++p) {
      const torch::Tensor zp = z0[0][p].contiguous();
      const Eigen::Map<const motion::RowMatrixXf> m(zp.data_ptr<float>(), c.tokens, c.latent_dim);
      fresh.middleCols(int64_t(p) * c.latent_dim, c.latent_dim) = m.bottomRows(c.tokens - first_new);
    }
    last_token = fresh.bottomRows(1);
    ++stats.windows;
    t0 = std::chrono::steady_clock::now();
    MotionWindow w;
    w.first_frame = frames_out;
    w.frames = decoder->push(fresh);
    frames_out += w.frames.rows();
    stats.decode_s += seconds_since(t0);
    drop_audio_before(next_window);
    return w;
  }

  // The frames the decoders still hold back: the stream has ended.
  MotionWindow flush() {
    const auto t0 = std::chrono::steady_clock::now();
    MotionWindow w;
    w.first_frame = frames_out;
    w.frames = decoder->finish();
    frames_out += w.frames.rows();
    stats.decode_s += seconds_since(t0);
    return w;
  }

  // Drops the audio no window from `window` on reads.
  void drop_audio_before(int window) {
    const int64_t next_start = int64_t(window) * o.hop_frames;
    const int64_t k0 = std::max<int64_t>(0, next_start - kMarginFrames) / 3 * 3;
    const int64_t keep_from = audio::motion_frame_span(k0, kSampleRate, kFps).begin;
    if (keep_from > buffer_start) {
      buffer.erase(buffer.begin(), buffer.begin() + std::min<int64_t>(keep_from - buffer_start, int64_t(buffer.size())));
      buffer_start = keep_from;
    }
  }

  MotionWindow emit() { return make_window(next_window++); }
};

Stream::Stream(const Generator& generator, const GenerateOptions& options) : s_(std::make_unique<State>()) {
  generator.check(options);
  s_->g = &generator.impl();
  s_->o = options;
  if (s_->o.hop_frames == 0) s_->o.hop_frames = generator.window_frames() - generator.seed_frames();
  s_->emotion = motion::emotion_from_name(options.emotion);  // -1 for "unknown"
  s_->seed = s_->g->seed0;
  s_->decoder = std::make_unique<nn::LatentDecoder>(s_->g->tokenizer);
}
Stream::Stream(Stream&&) noexcept = default;
Stream::~Stream() = default;

void Stream::push_audio(const float* samples, size_t count) {
  if (s_->finished) throw std::logic_error("Stream::push_audio after finish");
  s_->buffer.insert(s_->buffer.end(), samples, samples + count);
  s_->received += static_cast<int64_t>(count);
}

std::vector<MotionWindow> Stream::pull() {
  torch::NoGradGuard no_grad;
  std::vector<MotionWindow> out;
  const int64_t available = audio::motion_frame_count(s_->received, kSampleRate, kFps);
  while (int64_t(s_->next_window) * s_->o.hop_frames + s_->W() + s_->o.lookahead_frames <= available) {
    out.push_back(s_->emit());
  }
  return out;
}

std::vector<MotionWindow> Stream::finish() {
  if (s_->finished) throw std::logic_error("Stream::finish twice");
  torch::NoGradGuard no_grad;
  std::vector<MotionWindow> out = pull();
  s_->finished = true;
  const int64_t total = audio::motion_frame_count(s_->received, kSampleRate, kFps);
  // Windows until one reaches the last frame (the audio past the end reads as silence).
  while (total > 0 && (s_->next_window == 0 || int64_t(s_->next_window - 1) * s_->o.hop_frames + s_->W() < total)) {
    out.push_back(s_->emit());
  }
  {
    MotionWindow rest = s_->flush();
    if (rest.frames.rows() > 0) out.push_back(std::move(rest));
  }
  // Cut everything at the audio's last frame.
  std::vector<MotionWindow> cut;
  for (auto& w : out) {
    if (w.first_frame >= total) continue;
    if (w.first_frame + w.frames.rows() > total) w.frames.conservativeResize(total - w.first_frame, Eigen::NoChange);
    cut.push_back(std::move(w));
  }
  s_->frames_out = std::min(s_->frames_out, total);
  return cut;
}

int64_t Stream::frames_out() const { return s_->frames_out; }
const StreamStats& Stream::stats() const { return s_->stats; }

ClipResult generate_clip(const Generator& generator, const std::vector<float>& samples, const GenerateOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Stream stream(generator, o);
  stream.push_audio(samples.data(), samples.size());
  std::vector<MotionWindow> windows = stream.finish();
  ClipResult r;
  const int64_t total = audio::motion_frame_count(static_cast<int64_t>(samples.size()), kSampleRate, kFps);
  r.frames.resize(total, motion::kFrameDims);
  for (const auto& w : windows) r.frames.middleRows(w.first_frame, w.frames.rows()) = w.frames;
  r.stats = stream.stats();
  r.seconds = seconds_since(t0);
  return r;
}

void blend_seam_tokens(Eigen::Ref<motion::RowMatrixXf> tokens, int first, const Eigen::RowVectorXf& last, int B) {
  if (first < 0 || last.size() != tokens.cols()) throw std::invalid_argument("blend_seam_tokens: bad sizes");
  const int n = std::min<int>(B, static_cast<int>(tokens.rows()) - first);
  for (int k = 0; k < n; ++k) {
    const float ramp = float(k + 1) / float(B + 1);
    const float keep = ramp * ramp;
    tokens.row(first + k) = keep * tokens.row(first + k) + (1.0f - keep) * last;
  }
}

}  // namespace sh::generate
