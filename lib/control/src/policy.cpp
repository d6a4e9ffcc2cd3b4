// SONIC's encoder / decoder pair through OpenCV dnn (policy.h has the layout).
#include "sh/control/policy.h"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"
#include "sh/robot/g1.h"

namespace sh::control {
namespace {

namespace fs = std::filesystem;

Eigen::Vector4d qmul(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  return Eigen::Vector4d(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                         a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                         a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                         a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]);
}
Eigen::Vector4d qconj(const Eigen::Vector4d& q) { return Eigen::Vector4d(q[0], -q[1], -q[2], -q[3]); }
Eigen::Vector4d heading(const Eigen::Vector4d& q) {
  const double yaw = std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
  return Eigen::Vector4d(std::cos(yaw / 2), 0, 0, std::sin(yaw / 2));
}

void push_history(std::vector<Eigen::VectorXd>& h, const Eigen::VectorXd& v) {
  if (h.empty()) h.assign(kPolicyFrames, v);  // before the first tick: the first value
  h.erase(h.begin());
  h.push_back(v);
}

// Where a term goes: its offset in `terms`, checked against the width the builder writes and
// against the table's mode-0 flag.
template <std::size_t N>
int slot(const PolicyTerm (&terms)[N], std::string_view name, int width) {
  int o = 0;
  for (const PolicyTerm& t : terms) {
    if (name == t.name && t.width == width && t.mode0) return o;
    o += t.width;
  }
  throw std::logic_error("the SONIC layout table and the builder disagree on " + std::string(name));
}

constexpr const char* kEncoderFile = "model_encoder.onnx";
constexpr const char* kDecoderFile = "model_decoder.onnx";

}  // namespace

std::string sonic_layout_table() {
  std::ostringstream s;
  s << "| input | offset | width | term | mode 0 |\n|---|---:|---:|---|---|\n";
  const auto rows = [&](const char* input, const auto& terms) {
    int o = 0;
    for (const PolicyTerm& t : terms) {
      s << "| " << input << " | " << o << " | " << t.width << " | `" << t.name << "` | "
        << (t.mode0 ? "filled" : "zero") << " |\n";
      o += t.width;
    }
    s << "| " << input << " | " << o << " | | (total) | |\n";
  };
  rows("encoder", kSonicEncoderTerms);
  rows("decoder", kSonicDecoderTerms);
  return s.str();
}

// ---------------------------------------------------------------------------------------------
// The observation

SonicObservation::SonicObservation(const robot::RobotModel& model, const JointGains& gains)
    : model_(model), gains_(gains) {
  if (model.nq() != kPolicyActions || model.isaaclab_index.empty())
    throw std::invalid_argument("the SONIC policy needs the G1's 29 joints with an IsaacLab map");
}

void SonicObservation::reset() {
  hist_w_.clear();
  hist_q_.clear();
  hist_dq_.clear();
  hist_a_.clear();
  hist_g_.clear();
  have_delta_ = false;
  encoder_in_.resize(0);
  history_.resize(0);
}

void SonicObservation::update(const robot::LowState& s, const QueueOutput& refs, const Eigen::VectorXd& last_action_il) {
  if (static_cast<int>(refs.window.size()) != kPolicyFrames)
    throw std::invalid_argument("the SONIC policy needs a 10-frame reference window");
  if (last_action_il.size() != kPolicyActions) throw std::invalid_argument("the last action needs 29 values");
  const int n = kPolicyActions, F = kPolicyFrames;

  // Encoder: mode 0's terms; the rest of the superset stays zero.
  Eigen::VectorXd enc = Eigen::VectorXd::Zero(kSonicEncoderInput);
  enc.segment<4>(slot(kSonicEncoderTerms, "encoder_mode_4", 4)) << kSonicEncoderMode, 0, 0, 0;
  int o = slot(kSonicEncoderTerms, "motion_joint_positions_10frame_step5", F * n);
  for (int k = 0; k < F; ++k) enc.segment(o + k * n, n) = robot::to_isaaclab(model_, refs.window[k].q);
  o = slot(kSonicEncoderTerms, "motion_joint_velocities_10frame_step5", F * n);
  for (int k = 0; k < F; ++k) enc.segment(o + k * n, n) = robot::to_isaaclab(model_, refs.window[k].dq);
  const Eigen::Vector4d qb = s.imu_quat.normalized();
  if (!have_delta_) {
    q_delta_ = qmul(heading(qb), qconj(heading(refs.window[0].root_rot.normalized())));
    have_delta_ = true;
  }
  o = slot(kSonicEncoderTerms, "motion_anchor_orientation_10frame_step5", F * 6);
  for (int k = 0; k < F; ++k) {
    const Eigen::Vector4d rel = qmul(qconj(qb), qmul(q_delta_, refs.window[k].root_rot.normalized()));
    const Eigen::Matrix3d R = motion::quat_to_matrix(rel);
    enc.segment<6>(o + 6 * k) << R(0, 0), R(0, 1), R(1, 0), R(1, 1), R(2, 0), R(2, 1);
  }
  encoder_in_ = enc.cast<float>();

  // Decoder: the proprioceptive history after the token.
  const Eigen::Matrix3d Rb = motion::quat_to_matrix(qb);
  push_history(hist_w_, s.imu_gyro);
  push_history(hist_q_, robot::to_isaaclab(model_, s.q - gains_.default_q));
  push_history(hist_dq_, robot::to_isaaclab(model_, s.dq));
  push_history(hist_a_, last_action_il);
  push_history(hist_g_, Rb.transpose() * Eigen::Vector3d(0, 0, -1));
  Eigen::VectorXd dec = Eigen::VectorXd::Zero(kSonicDecoderInput);
  const std::pair<const char*, const std::vector<Eigen::VectorXd>*> hist[] = {
      {"his_base_angular_velocity_10frame_step1", &hist_w_},
      {"his_body_joint_positions_10frame_step1", &hist_q_},
      {"his_body_joint_velocities_10frame_step1", &hist_dq_},
      {"his_last_actions_10frame_step1", &hist_a_},
      {"his_gravity_dir_10frame_step1", &hist_g_}};
  for (const auto& [term, h] : hist) {
    const int d = static_cast<int>(h->front().size());
    o = slot(kSonicDecoderTerms, term, F * d);
    for (int k = 0; k < F; ++k) dec.segment(o + k * d, d) = (*h)[k];
  }
  history_ = dec.tail(kSonicDecoderInput - kSonicTokenSize).cast<float>();
}

const Eigen::VectorXf& SonicObservation::encoder_input() const {
  if (encoder_in_.size() != kSonicEncoderInput) throw std::logic_error("SonicObservation: no update() yet");
  return encoder_in_;
}

Eigen::VectorXf SonicObservation::decoder_input(const Eigen::VectorXf& token) const {
  if (history_.size() != kSonicDecoderInput - kSonicTokenSize) throw std::logic_error("SonicObservation: no update() yet");
  if (token.size() != kSonicTokenSize) throw std::invalid_argument("the SONIC token has 64 values");
  static_assert(sonic_offset(kSonicDecoderTerms, "token_state") == 0, "the token leads the decoder input");
  Eigen::VectorXf in(kSonicDecoderInput);
  in << token, history_;
  return in;
}

// ---------------------------------------------------------------------------------------------
// The networks

SonicPolicyFiles sonic_policy_files(const fs::path& folder) {
  if (fs::is_regular_file(folder))
    throw sh::Error(folder.string(), std::string("is one file; SONIC's policy is a pair: give the folder holding ") +
                                         kEncoderFile + " and " + kDecoderFile);
  if (!fs::is_directory(folder))
    throw sh::Error(folder.string(), std::string("no such folder (SONIC's policy folder holds ") + kEncoderFile +
                                         " and " + kDecoderFile + ")");
  SonicPolicyFiles f{folder / kEncoderFile, folder / kDecoderFile};
  const bool e = fs::is_regular_file(f.encoder), d = fs::is_regular_file(f.decoder);
  if (!e || !d)
    throw sh::Error(folder.string(), std::string("SONIC's policy folder lacks ") +
                                         (!e && !d ? std::string(kEncoderFile) + " and " + kDecoderFile
                                                   : std::string(!e ? kEncoderFile : kDecoderFile)));
  return f;
}

struct SonicPolicy::Net {
  cv::dnn::Net net;
  std::string path;
  int input = 0, output = 0;  // expected widths

  Net(const fs::path& file, const char* role, int in, int out) : path(file.string()), input(in), output(out) {
    if (!fs::is_regular_file(file)) throw sh::Error(path, std::string("no such ONNX file (SONIC's ") + role + ")");
    try {
      net = cv::dnn::readNetFromONNX(path);
    } catch (const cv::Exception& e) {
      throw sh::Error(path, std::string("OpenCV cannot read this ONNX network: ") + e.what());
    }
    if (net.empty()) throw sh::Error(path, "OpenCV read an empty network");
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    const std::string expected = std::string(", expected SONIC's ") + role + " 1 x " + std::to_string(in) + " -> " +
                                 std::to_string(out);
    Eigen::VectorXf y;
    try {
      y = run(Eigen::VectorXf::Zero(in));
    } catch (const cv::Exception& e) {
      const int found = first_layer_inputs();
      if (found > 0 && found != in)
        throw sh::Error(path, "network takes 1 x " + std::to_string(found) + expected + swapped_hint(found));
      throw sh::Error(path, "network does not run on 1 x " + std::to_string(in) + " zeros" + expected +
                                " (OpenCV: " + e.err + ")");
    }
    if (y.size() != out)
      throw sh::Error(path, "network maps 1 x " + std::to_string(in) + " -> " + std::to_string(y.size()) + expected);
  }

  Eigen::VectorXf run(const Eigen::VectorXf& x) {
    cv::Mat in(1, static_cast<int>(x.size()), CV_32F);
    for (int i = 0; i < x.size(); ++i) in.at<float>(0, i) = x[i];
    net.setInput(in);
    const cv::Mat out = net.forward();
    const cv::Mat flat = out.reshape(1, 1);
    Eigen::VectorXf y(static_cast<int>(out.total()));
    for (int i = 0; i < y.size(); ++i) y[i] = flat.at<float>(0, i);
    return y;
  }

  // The input width of the first fully connected layer (what an MLP takes); 0 if unknown.
  int first_layer_inputs() {
    for (const std::string& name : net.getLayerNames()) {
      const cv::Ptr<cv::dnn::Layer> layer = net.getLayer(name);
      if (layer && layer->type == "InnerProduct" && !layer->blobs.empty() && layer->blobs[0].dims == 2)
        return layer->blobs[0].size[1];
    }
    return 0;
  }

  std::string swapped_hint(int found) const {
    if (input == kSonicEncoderInput && found == kSonicDecoderInput) return " (is this the decoder?)";
    if (input == kSonicDecoderInput && found == kSonicEncoderInput) return " (is this the encoder?)";
    return "";
  }
};

SonicPolicy::SonicPolicy(const fs::path& encoder_onnx, const fs::path& decoder_onnx, const robot::RobotModel& model,
                         const JointGains& gains)
    : model_(model), obs_(model, gains) {
  encoder_ = std::make_unique<Net>(encoder_onnx, "encoder", kSonicEncoderInput, kSonicTokenSize);
  decoder_ = std::make_unique<Net>(decoder_onnx, "decoder", kSonicDecoderInput, kPolicyActions);
  reset();
}

SonicPolicy::SonicPolicy(const fs::path& folder, const robot::RobotModel& model, const JointGains& gains)
    : SonicPolicy(sonic_policy_files(folder), model, gains) {}

SonicPolicy::SonicPolicy(const SonicPolicyFiles& files, const robot::RobotModel& model, const JointGains& gains)
    : SonicPolicy(files.encoder, files.decoder, model, gains) {}

SonicPolicy::~SonicPolicy() = default;

void SonicPolicy::reset() {
  obs_.reset();
  last_action_il_ = Eigen::VectorXd::Zero(kPolicyActions);
  token_.resize(0);
}

Eigen::VectorXf SonicPolicy::encode(const Eigen::VectorXf& x) {
  if (x.size() != kSonicEncoderInput) throw std::invalid_argument("SONIC's encoder input has 1762 values");
  return encoder_->run(x);
}

Eigen::VectorXf SonicPolicy::decode(const Eigen::VectorXf& x) {
  if (x.size() != kSonicDecoderInput) throw std::invalid_argument("SONIC's decoder input has 994 values");
  return decoder_->run(x);
}

Eigen::VectorXd SonicPolicy::act(const robot::LowState& state, const QueueOutput& refs) {
  obs_.update(state, refs, last_action_il_);
  token_ = encode(obs_.encoder_input());
  const Eigen::VectorXf a = decode(obs_.decoder_input(token_));
  last_action_il_ = a.cast<double>();
  return robot::from_isaaclab(model_, last_action_il_);
}

}  // namespace sh::control
