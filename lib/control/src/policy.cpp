// The ONNX tracking-policy runner (policy.h has the observation layout).
#include "sh/control/policy.h"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <cmath>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"
#include "sh/robot/g1.h"

namespace sh::control {
namespace {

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

void push_history(std::deque<Eigen::VectorXd>& h, const Eigen::VectorXd& v) {
  if (h.empty())
    for (int i = 0; i < kPolicyFrames; ++i) h.push_back(v);  // before the first tick: the first value
  h.push_back(v);
  while (static_cast<int>(h.size()) > kPolicyFrames) h.pop_front();
}

}  // namespace

PolicyObservation::PolicyObservation(const robot::RobotModel& model, const JointGains& gains)
    : model_(model), gains_(gains) {
  if (model.nq() != kPolicyActions || model.isaaclab_index.empty())
    throw std::invalid_argument("the ONNX policy needs the G1's 29 joints with an IsaacLab map");
}

void PolicyObservation::reset() {
  hist_w_.clear();
  hist_q_.clear();
  hist_dq_.clear();
  hist_a_.clear();
  hist_g_.clear();
  have_delta_ = false;
}

Eigen::VectorXf PolicyObservation::build(const sim::LowState& s, const QueueOutput& refs,
                                         const Eigen::VectorXd& last_action_il) {
  if (static_cast<int>(refs.window.size()) != kPolicyFrames)
    throw std::invalid_argument("the ONNX policy needs a 10-frame reference window");
  const int n = kPolicyActions;
  Eigen::VectorXd obs(kPolicyObsSize);
  int o = 0;
  obs.segment<4>(o) << 1, 0, 0, 0;
  o += 4;
  for (int k = 0; k < kPolicyFrames; ++k, o += n) obs.segment(o, n) = robot::to_isaaclab(model_, refs.window[k].q);
  for (int k = 0; k < kPolicyFrames; ++k, o += n) obs.segment(o, n) = robot::to_isaaclab(model_, refs.window[k].dq);
  const Eigen::Vector4d qb = s.imu_quat.normalized();
  if (!have_delta_) {
    q_delta_ = qmul(heading(qb), qconj(heading(refs.window[0].root_rot.normalized())));
    have_delta_ = true;
  }
  for (int k = 0; k < kPolicyFrames; ++k, o += 6) {
    const Eigen::Vector4d rel = qmul(qconj(qb), qmul(q_delta_, refs.window[k].root_rot.normalized()));
    const Eigen::Matrix3d R = motion::quat_to_matrix(rel);
    obs.segment<6>(o) << R(0, 0), R(0, 1), R(1, 0), R(1, 1), R(2, 0), R(2, 1);
  }
  const Eigen::Matrix3d Rb = motion::quat_to_matrix(qb);
  push_history(hist_w_, s.imu_gyro);
  push_history(hist_q_, robot::to_isaaclab(model_, s.q - gains_.default_q));
  push_history(hist_dq_, robot::to_isaaclab(model_, s.dq));
  push_history(hist_a_, last_action_il);
  push_history(hist_g_, Rb.transpose() * Eigen::Vector3d(0, 0, -1));
  for (const auto* h : {&hist_w_, &hist_q_, &hist_dq_, &hist_a_, &hist_g_})
    for (const Eigen::VectorXd& v : *h) {
      obs.segment(o, v.size()) = v;
      o += static_cast<int>(v.size());
    }
  if (o != kPolicyObsSize) throw std::logic_error("policy observation layout mismatch");
  return obs.cast<float>();
}

struct OnnxPolicy::Net {
  cv::dnn::Net net;
};

OnnxPolicy::OnnxPolicy(const std::filesystem::path& onnx, const robot::RobotModel& model, const JointGains& gains)
    : net_(std::make_unique<Net>()), path_(onnx.string()), model_(model), gains_(gains), obs_(model, gains) {
  if (!std::filesystem::is_regular_file(onnx)) throw sh::Error(path_, "no such ONNX file");
  try {
    net_->net = cv::dnn::readNetFromONNX(path_);
  } catch (const cv::Exception& e) {
    throw sh::Error(path_, std::string("OpenCV cannot read this ONNX network: ") + e.what());
  }
  if (net_->net.empty()) throw sh::Error(path_, "OpenCV read an empty network");
  net_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  try {
    const Eigen::VectorXf out = forward(Eigen::VectorXf::Zero(kPolicyObsSize));
    if (out.size() != kPolicyActions)
      throw sh::Error(path_, "network gives " + std::to_string(out.size()) + " outputs, expected 29 actions");
  } catch (const cv::Exception& e) {
    throw sh::Error(path_, "network does not take a 1 x 1574 observation: " + std::string(e.what()));
  }
  reset();
}

OnnxPolicy::~OnnxPolicy() = default;

void OnnxPolicy::reset() {
  obs_.reset();
  last_action_il_ = Eigen::VectorXd::Zero(kPolicyActions);
}

Eigen::VectorXf OnnxPolicy::forward(const Eigen::VectorXf& obs) {
  if (obs.size() != kPolicyObsSize) throw std::invalid_argument("observation has the wrong size");
  cv::Mat in(1, kPolicyObsSize, CV_32F);
  for (int i = 0; i < kPolicyObsSize; ++i) in.at<float>(0, i) = obs[i];
  net_->net.setInput(in);
  cv::Mat out = net_->net.forward();
  Eigen::VectorXf y(static_cast<int>(out.total()));
  const cv::Mat flat = out.reshape(1, 1);
  for (int i = 0; i < y.size(); ++i) y[i] = flat.at<float>(0, i);
  return y;
}

Eigen::VectorXd OnnxPolicy::act(const sim::LowState& state, const QueueOutput& refs) {
  last_obs_ = obs_.build(state, refs, last_action_il_);
  const Eigen::VectorXf a = forward(last_obs_);
  last_action_il_ = a.cast<double>();
  return robot::from_isaaclab(model_, last_action_il_);
}

}  // namespace sh::control
