#include "sh/nn/tokenizer.h"

#include <cmath>

#include <algorithm>
#include <cstring>

#include "sh/core/error.h"
#include "sh/motion/frame333.h"
#include "sh/motion/parts.h"
#include "sh/nn/checkpoint.h"
#include "sh/nn/precision.h"
#include "sh/nn/rvq.h"

namespace sh::nn {
namespace fs = std::filesystem;
using motion::Part;
using motion::RowMatrixXd;

void set_torch_threads(int threads) { torch::set_num_threads(std::max(1, threads)); }

const PartTokens* Encoded::find(Part part) const {
  for (const auto& p : parts) {
    if (p.part == part) return &p;
  }
  return nullptr;
}

struct RvqTokenizer::Impl {
  RvqConfig config;
  motion::NormStats stats;
  int64_t step = 0;
  torch::Device device{torch::kCPU};
  torch::ScalarType dtype = torch::kFloat32;
  std::vector<std::pair<Part, RvqVae>> models;
};

RvqTokenizer::RvqTokenizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RvqTokenizer::RvqTokenizer(RvqTokenizer&&) noexcept = default;
RvqTokenizer& RvqTokenizer::operator=(RvqTokenizer&&) noexcept = default;
RvqTokenizer::~RvqTokenizer() = default;

RvqTokenizer RvqTokenizer::load(const fs::path& path, const std::string& device, const std::string& precision) {
  require_precision(precision, device);
  const Checkpoint c = load_checkpoint(path);
  auto impl = std::make_unique<Impl>();
  impl->dtype = precision == "bf16" ? torch::kBFloat16 : torch::kFloat32;
  if (!c.meta.contains("config")) throw Error(path.string(), "'__meta__' has no 'config'");
  impl->config = parse_rvq_config(c.meta["config"], path.string() + "[__meta__.config]");
  impl->step = c.meta.value("step", int64_t(0));
  impl->device = torch::Device(device);
  for (const char* key : {"stats.mean", "stats.std"}) {
    auto it = c.tensors.find(key);
    if (it == c.tensors.end()) throw Error(path.string(), std::string("missing tensor '") + key + "'");
    if (it->second.dim() != 1 || it->second.size(0) != 333) {
      throw Error(path.string(), std::string("tensor '") + key + "' has shape " + shape_string(it->second) +
                                     ", expected (333,)");
    }
    const torch::Tensor v = it->second.to(torch::kFloat64).contiguous();
    (std::string(key) == "stats.mean" ? impl->stats.mean : impl->stats.std) =
        Eigen::Map<const Eigen::VectorXd>(v.data_ptr<double>(), 333);
  }
  // Part sizes recorded in the meta must be this build's (a frame layout change would make
  // the weights meaningless even where the shapes happen to agree).
  for (const auto& name : impl->config.train.parts) {
    const Part part = motion::part_from_name(name);
    if (c.meta.contains("parts") && c.meta["parts"].value(name, -1) != motion::part_dims(part)) {
      throw Error(path.string(), "part '" + name + "' has " + std::to_string(c.meta["parts"].value(name, -1)) +
                                     " dims in the checkpoint, expected " + std::to_string(motion::part_dims(part)));
    }
    RvqVae model = make_part_model(part, impl->config.model);
    load_module_state(*model, c, name + ".", path);
    model->to(impl->device, impl->dtype);
    model->eval();
    if (precision == "int8") quantize_int8(*model->decoder);
    impl->models.emplace_back(part, model);
  }
  return RvqTokenizer(std::move(impl));
}

const RvqConfig& RvqTokenizer::config() const { return impl_->config; }
const motion::NormStats& RvqTokenizer::stats() const { return impl_->stats; }
int64_t RvqTokenizer::step() const { return impl_->step; }

int RvqTokenizer::decoder_radius_tokens() const {
  // rvq.h's decoder, in token units: Conv1d(3) at the token rate; per upsampling stage s (at
  // rate 2^s) a Resnet1D (dilated 3-tap convs: radius = the sum of the dilations) and, after
  // the x2 nearest upsampling, a Conv1d(3) at rate 2^(s+1); two Conv1d(3) at the frame rate.
  // Nearest upsampling can shift a tap by one sample of the coarser rate: one token of margin.
  const RvqModelConfig& m = impl_->config.model;
  int dilations = 0;
  for (int k = 0, d = 1; k < m.depth; ++k, d *= m.dilation_growth) dilations += d;
  double r = 1.0;
  for (int s = 0; s < m.down_t; ++s) r += (dilations + 1.0) / double(1 << s) + 0.5 / double(1 << s);
  r += 2.0 / double(1 << m.down_t);
  return static_cast<int>(std::ceil(r)) + 1;
}
std::vector<Part> RvqTokenizer::parts() const {
  std::vector<Part> out;
  for (const auto& m : impl_->models) out.push_back(m.first);
  return out;
}

namespace {

torch::Tensor to_tensor(const motion::RowMatrixXf& m) {
  return torch::from_blob(const_cast<float*>(m.data()), {m.rows(), m.cols()}, torch::kFloat32).clone();
}

motion::RowMatrixXf to_matrix(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU).to(torch::kFloat32).contiguous();
  motion::RowMatrixXf m(c.size(0), c.size(1));
  std::memcpy(m.data(), c.data_ptr<float>(), sizeof(float) * m.size());
  return m;
}

// A part's normalised decoder output (at least out.rows() x part dims) into its raw columns.
void write_part_columns(RowMatrixXd& out, Part part, const motion::RowMatrixXf& m, const motion::NormStats& st) {
  const std::vector<int>& cols = motion::part_columns(part);
  for (size_t j = 0; j < cols.size(); ++j) {
    out.col(cols[j]) =
        (m.col(static_cast<Eigen::Index>(j)).head(out.rows()).cast<double>().array() * st.std[cols[j]] + st.mean[cols[j]])
            .matrix();
  }
}

}  // namespace

Encoded RvqTokenizer::encode(const RowMatrixXd& frames) const {
  if (frames.cols() != motion::kFrameDims || frames.rows() == 0) {
    throw std::invalid_argument("RvqTokenizer::encode: expected T x 333 frames with T > 0");
  }
  torch::NoGradGuard no_grad;
  const int ds = impl_->config.model.downsample();
  const int T = static_cast<int>(frames.rows());
  const int padded = (T + ds - 1) / ds * ds;
  motion::RowMatrixXf x(padded, motion::kFrameDims);
  const RowMatrixXd norm = motion::normalize(frames, impl_->stats);
  x.topRows(T) = norm.cast<float>();
  for (int t = T; t < padded; ++t) x.row(t) = x.row(T - 1);
  const torch::Tensor all = to_tensor(x).to(impl_->device, impl_->dtype);
  Encoded out;
  out.frames = T;
  for (auto& [part, model] : impl_->models) {
    const std::vector<int>& cols = motion::part_columns(part);
    const torch::Tensor idx = torch::tensor(std::vector<int64_t>(cols.begin(), cols.end()), torch::kLong).to(impl_->device);
    const torch::Tensor xp = all.index_select(1, idx).unsqueeze(0);
    PartTokens p;
    p.part = part;
    p.latent = to_matrix(model->encode_latent(xp).squeeze(0));
    const torch::Tensor codes = model->encode_codes(xp).squeeze(0).to(torch::kCPU).to(torch::kInt32).contiguous();
    p.codes.resize(codes.size(0), codes.size(1));
    std::memcpy(p.codes.data(), codes.data_ptr<int32_t>(), sizeof(int32_t) * p.codes.size());
    out.parts.push_back(std::move(p));
  }
  return out;
}

RowMatrixXd RvqTokenizer::decode(const Encoded& tokens, bool from_latents, const RowMatrixXd* base) const {
  torch::NoGradGuard no_grad;
  const int T = tokens.frames;
  if (base && (base->rows() != T || base->cols() != motion::kFrameDims)) {
    throw std::invalid_argument("RvqTokenizer::decode: base must be T x 333");
  }
  // Start from the base (or the mean) and overwrite each decoded part, so the other columns
  // (jaw, eyes, parts without a model) are the base's exactly.
  const motion::NormStats& st = impl_->stats;
  RowMatrixXd out = base ? *base : RowMatrixXd(st.mean.transpose().replicate(T, 1));
  for (auto& [part, model] : impl_->models) {
    const PartTokens* p = tokens.find(part);
    if (!p) continue;
    torch::Tensor y;
    if (from_latents) {
      y = model->decode_latent(to_tensor(p->latent).to(impl_->device, impl_->dtype).unsqueeze(0));
    } else {
      const torch::Tensor codes =
          torch::from_blob(const_cast<int32_t*>(p->codes.data()), {p->codes.rows(), p->codes.cols()}, torch::kInt32)
              .to(torch::kLong).to(impl_->device);
      y = model->decode_codes(codes.unsqueeze(0));
    }
    const motion::RowMatrixXf m = to_matrix(y.squeeze(0));
    if (m.rows() < T) throw std::invalid_argument("RvqTokenizer::decode: fewer tokens than frames / 4");
    write_part_columns(out, part, m, st);
  }
  return out;
}

struct LatentDecoder::Impl {
  RvqTokenizer::Impl* tok = nullptr;  // the modules run (not change) through it
  std::vector<DecoderStream> streams;  // one per model, in RvqTokenizer::parts() order

  // Each part's decoder output (1, C, m) as raw frames; every part's decoder has the same
  // layers, so each gives the same m.
  RowMatrixXd frames(const std::vector<torch::Tensor>& outputs) const {
    const int64_t m = outputs.empty() ? 0 : outputs[0].size(2);
    RowMatrixXd out = tok->stats.mean.transpose().replicate(m, 1);
    for (size_t p = 0; p < outputs.size(); ++p) {
      if (outputs[p].size(2) != m) throw std::logic_error("LatentDecoder: parts out of step");
      if (m > 0) write_part_columns(out, tok->models[p].first, to_matrix(outputs[p].squeeze(0).t()), tok->stats);
    }
    return out;
  }
};

LatentDecoder::LatentDecoder(const RvqTokenizer& tokenizer) : impl_(std::make_unique<Impl>()) {
  impl_->tok = tokenizer.impl_.get();
  for (auto& [part, model] : impl_->tok->models) impl_->streams.emplace_back(model->decoder);
}
LatentDecoder::LatentDecoder(LatentDecoder&&) noexcept = default;
LatentDecoder::~LatentDecoder() = default;

RowMatrixXd LatentDecoder::push(const motion::RowMatrixXf& latents) {
  RvqTokenizer::Impl& t = *impl_->tok;
  const int64_t D = t.config.model.code_dim;
  if (latents.cols() != D * static_cast<int64_t>(t.models.size()))
    throw std::invalid_argument("LatentDecoder::push: expected n x " + std::to_string(D * t.models.size()) + " latents");
  if (latents.rows() == 0) return RowMatrixXd(0, motion::kFrameDims);
  torch::NoGradGuard no_grad;
  const torch::Tensor all = to_tensor(latents).to(t.device, t.dtype);  // (n, P D)
  std::vector<torch::Tensor> outputs;
  for (size_t p = 0; p < t.models.size(); ++p) {
    RvqVae& model = t.models[p].second;
    const torch::Tensor z = all.narrow(1, static_cast<int64_t>(p) * D, D).t().unsqueeze(0);  // (1, D, n)
    const torch::Tensor q = model->rvq->decode_codes(model->rvq->quantize_codes(z * model->config.latent_scale));
    outputs.push_back(impl_->streams[p].push(q));
  }
  return impl_->frames(outputs);
}

RowMatrixXd LatentDecoder::finish() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> outputs;
  for (auto& s : impl_->streams) outputs.push_back(s.finish());
  return impl_->frames(outputs);
}

RowMatrixXd RvqTokenizer::reconstruct(const RowMatrixXd& frames) const {
  return decode(encode(frames), false, &frames);
}

}  // namespace sh::nn
