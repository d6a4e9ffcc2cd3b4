#include "sh/nn/rvq.h"

#include <stdexcept>

namespace sh::nn {

// One layer of the decoder as a stream stage: push() takes the next input samples and gives the
// outputs that are final now; finish() gives the rest (the input then ends).
struct DecoderStream::Stage {
  virtual ~Stage() = default;
  virtual torch::Tensor push(const torch::Tensor& x) = 0;
  virtual torch::Tensor finish() = 0;
};

namespace {

// a then b along time (B, C, T). Activations of the int8 convolutions are time-major underneath
// (layers.h): joined time-major they stay so, and the next convolution reads them in place.
torch::Tensor cat_time(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.size(2) == 0) return b;
  if (b.size(2) == 0) return a;
  if (b.stride(1) == 1 && b.size(1) > 1) return torch::cat({a.transpose(1, 2), b.transpose(1, 2)}, 1).transpose(1, 2);
  return torch::cat({a, b}, 2);
}

// A 'same' convolution (stride 1, zero padding p = dilation (k - 1) / 2): output t reads inputs
// t - p .. t + p. It keeps the last 2p inputs; the first p of them start as the left padding.
struct ConvStage : DecoderStream::Stage {
  explicit ConvStage(Conv1dImpl* c) : conv(c) {
    const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&c->options.padding());
    const int64_t k = c->options.kernel_size()->at(0), d = c->options.dilation()->at(0);
    if (!padding || c->options.stride()->at(0) != 1 || 2 * (**padding)[0] != d * (k - 1))
      throw std::invalid_argument("DecoderStream: a convolution that is not stride 1 and 'same' padded");
    pad = (**padding)[0];
  }
  torch::Tensor push(const torch::Tensor& x) override {
    if (!tail.defined()) tail = torch::zeros({x.size(0), x.size(1), pad}, x.options());
    const torch::Tensor buf = cat_time(tail, x);
    const int64_t span = 2 * pad, n = buf.size(2) - span;
    tail = buf.narrow(2, std::max<int64_t>(0, n), std::min(span, buf.size(2))).clone();
    if (n <= 0) return torch::empty({x.size(0), conv->options.out_channels(), 0}, x.options());
    return conv->forward_padded(buf, 0);
  }
  torch::Tensor finish() override {
    if (!tail.defined()) throw std::logic_error("DecoderStream: finish before any push");
    return push(torch::zeros({tail.size(0), tail.size(1), pad}, tail.options()));
  }
  Conv1dImpl* conv;
  int64_t pad = 0;
  torch::Tensor tail;
};

// x + conv2(relu(conv1(relu(x)))): the branch lags its input by conv1's padding, so the block
// keeps the inputs whose branch output has not come yet.
struct ResBlockStage : DecoderStream::Stage {
  explicit ResBlockStage(ResBlockImpl* b) : block(b), conv1(b->conv1.get()) {}
  torch::Tensor branch(const torch::Tensor& h) { return h.size(2) == 0 ? h : block->conv2(torch::relu(h)); }
  torch::Tensor join(const torch::Tensor& fx) {
    const int64_t n = fx.size(2);
    torch::Tensor y = waiting.narrow(2, 0, n) + fx;
    waiting = waiting.narrow(2, n, waiting.size(2) - n);
    return y;
  }
  torch::Tensor push(const torch::Tensor& x) override {
    waiting = waiting.defined() ? cat_time(waiting, x) : x;
    return join(branch(conv1.push(torch::relu(x))));
  }
  torch::Tensor finish() override { return join(branch(conv1.finish())); }
  ResBlockImpl* block;
  ConvStage conv1;
  torch::Tensor waiting;
};

// Layers that act on each time step alone, or on each on its own: ReLU, nearest upsampling.
struct PointwiseStage : DecoderStream::Stage {
  explicit PointwiseStage(torch::nn::AnyModule m) : module(std::move(m)) {}
  torch::Tensor push(const torch::Tensor& x) override {
    if (x.size(2) == 0) return x;
    return module.forward(x);
  }
  torch::Tensor finish() override { return torch::Tensor(); }
  torch::nn::AnyModule module;
};

}  // namespace

DecoderStream::DecoderStream(Decoder& decoder) {
  for (const auto& layer : *decoder->net) {
    const auto ptr = layer.ptr();
    if (auto* c = dynamic_cast<Conv1dImpl*>(ptr.get())) {
      stages_.push_back(std::make_unique<ConvStage>(c));
      out_channels_ = c->options.out_channels();
    } else if (auto* r = dynamic_cast<Resnet1DImpl*>(ptr.get())) {
      for (const auto& b : *r->blocks) stages_.push_back(std::make_unique<ResBlockStage>(b->as<ResBlockImpl>()));
    } else if (dynamic_cast<torch::nn::ReLUImpl*>(ptr.get()) || dynamic_cast<torch::nn::UpsampleImpl*>(ptr.get())) {
      stages_.push_back(std::make_unique<PointwiseStage>(layer));
    } else {
      throw std::invalid_argument("DecoderStream: no stream form for layer " + ptr->name());
    }
  }
}
DecoderStream::DecoderStream(DecoderStream&&) noexcept = default;
DecoderStream::~DecoderStream() = default;

torch::Tensor DecoderStream::push(const torch::Tensor& tokens) {
  if (finished_) throw std::logic_error("DecoderStream::push after finish");
  pushed_ = true;
  torch::NoGradGuard no_grad;
  torch::Tensor x = tokens;
  for (auto& s : stages_) x = s->push(x);
  return x;
}

torch::Tensor DecoderStream::finish() {
  if (finished_) throw std::logic_error("DecoderStream::finish twice");
  finished_ = true;
  if (!pushed_) return torch::empty({1, out_channels_, 0});
  torch::NoGradGuard no_grad;
  torch::Tensor x;
  for (auto& s : stages_) {
    torch::Tensor pushed = x.defined() ? s->push(x) : torch::Tensor();
    torch::Tensor rest = s->finish();
    if (!rest.defined()) {
      x = pushed;
    } else {
      x = pushed.defined() ? cat_time(pushed, rest) : rest;
    }
  }
  return x;
}

}  // namespace sh::nn
