// Reconstruction measures of the tokenizer (torch-free).
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "sh/body/forward.h"
#include "sh/motion/frame333.h"
#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"
#include "sh/nn/tokenizer.h"

namespace sh::nn {
using motion::Part;
using motion::RowMatrixXd;
using nlohmann::json;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double mean_rotation_error_deg(const RowMatrixXd& a, const RowMatrixXd& b, const std::vector<int>& joints) {
  double sum = 0;
  for (Eigen::Index t = 0; t < a.rows(); ++t) {
    for (int j : joints) {
      const Eigen::Matrix3d ra = motion::sixd_to_matrix(a.row(t).segment<6>(6 * j).transpose());
      const Eigen::Matrix3d rb = motion::sixd_to_matrix(b.row(t).segment<6>(6 * j).transpose());
      const double c = std::clamp(((ra.transpose() * rb).trace() - 1.0) / 2.0, -1.0, 1.0);
      sum += std::acos(c);
    }
  }
  return kRadToDeg * sum / std::max<double>(1.0, double(a.rows()) * joints.size());
}

RowMatrixXd positions(const RowMatrixXd& frames, const Eigen::VectorXd& betas, const Eigen::Vector2d& origin,
                      const body::BodyModel& body, RowMatrixXd* trans = nullptr) {
  const motion::DecodedFrames d = motion::decode_frames(frames, origin);
  if (trans) *trans = d.trans;
  return body::joint_positions(body, betas, d.poses, d.trans);
}

// root_relative: positions relative to the pelvis (joint 0) of the same frame, so a drift of
// the integrated root translation does not hide how well the pose itself is reconstructed.
double mean_joint_error_mm(const RowMatrixXd& pa, const RowMatrixXd& pb, const std::vector<int>& joints,
                           bool root_relative = false) {
  double sum = 0;
  for (Eigen::Index t = 0; t < pa.rows(); ++t) {
    const Eigen::Vector3d ra = root_relative ? Eigen::Vector3d(pa.row(t).segment<3>(0)) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d rb = root_relative ? Eigen::Vector3d(pb.row(t).segment<3>(0)) : Eigen::Vector3d::Zero();
    for (int j : joints) {
      sum += ((pa.row(t).segment<3>(3 * j).transpose() - ra) - (pb.row(t).segment<3>(3 * j).transpose() - rb)).norm();
    }
  }
  return 1000.0 * sum / std::max<double>(1.0, double(pa.rows()) * joints.size());
}

std::vector<int> all_joints() {
  std::vector<int> j(motion::kNumJoints);
  for (int i = 0; i < motion::kNumJoints; ++i) j[i] = i;
  return j;
}

// Frame-weighted running means of a nested JSON of numbers.
void add_weighted(json& sum, const json& value, double weight) {
  if (!sum.is_object()) sum = json::object();
  for (auto it = value.begin(); it != value.end(); ++it) {
    if (it.value().is_object()) {
      add_weighted(sum[it.key()], it.value(), weight);
    } else if (it.value().is_number()) {
      sum[it.key()] = sum.value(it.key(), 0.0) + weight * it.value().get<double>();
    }
  }
}

void scale(json& sum, double factor) {
  for (auto it = sum.begin(); it != sum.end(); ++it) {
    if (it.value().is_object()) {
      scale(it.value(), factor);
    } else {
      it.value() = it.value().get<double>() * factor;
    }
  }
}

}  // namespace

json reconstruction_errors(const RowMatrixXd& truth, const RowMatrixXd& recon, const Eigen::VectorXd& betas,
                           const Eigen::Vector2d& origin_xz, const body::BodyModel& body) {
  RowMatrixXd trans_truth, trans_recon;
  const RowMatrixXd p_truth = positions(truth, betas, origin_xz, body, &trans_truth);
  json out;
  for (Part part : motion::kParts) {
    RowMatrixXd hybrid = truth;
    for (int c : motion::part_columns(part)) hybrid.col(c) = recon.col(c);
    const RowMatrixXd p = positions(hybrid, betas, origin_xz, body);
    out[std::string(motion::part_name(part))] = {
        {"rot_deg", mean_rotation_error_deg(truth, recon, motion::part_joints(part))},
        {"joint_mm", mean_joint_error_mm(p_truth, p, motion::part_joints(part))},
        {"joint_mm_root_relative", mean_joint_error_mm(p_truth, p, motion::part_joints(part), true)}};
  }
  const RowMatrixXd p_recon = positions(recon, betas, origin_xz, body, &trans_recon);
  out["all"] = {{"rot_deg", mean_rotation_error_deg(truth, recon, all_joints())},
                {"joint_mm", mean_joint_error_mm(p_truth, p_recon, all_joints())},
                {"joint_mm_root_relative", mean_joint_error_mm(p_truth, p_recon, all_joints(), true)},
                {"root_mm", 1000.0 * (trans_truth - trans_recon).rowwise().norm().mean()}};
  return out;
}

json codebook_stats(const Encoded& tokens, int codebook_size) {
  json out = json::object();
  for (const auto& p : tokens.parts) {
    json stages = json::array();
    for (Eigen::Index s = 0; s < p.codes.cols(); ++s) {
      std::map<int, int64_t> counts;
      for (Eigen::Index t = 0; t < p.codes.rows(); ++t) ++counts[p.codes(t, s)];
      double entropy = 0;
      const double n = double(p.codes.rows());
      for (const auto& [code, k] : counts) entropy -= (k / n) * std::log(k / n);
      stages.push_back({{"usage", double(counts.size()) / codebook_size}, {"perplexity", std::exp(entropy)},
                        {"codes_used", counts.size()}});
    }
    out[std::string(motion::part_name(p.part))] = stages;
  }
  return out;
}

json evaluate_reconstruction(const RvqTokenizer& tokenizer, const datasets::ClipSet& set, const body::BodyModel& body) {
  json model_sum = json::object(), base_sum = json::object();
  double frames = 0;
  Encoded all_tokens;
  json per_clip = json::array();
  const std::vector<Part> parts = tokenizer.parts();
  for (const auto& clip : set.clips) {
    const RowMatrixXd truth = clip.frames.cast<double>();
    const Encoded tokens = tokenizer.encode(truth);
    const RowMatrixXd recon = tokenizer.decode(tokens, false, &truth);
    // Mean-pose baseline: the parts the model reconstructs are replaced by the train mean.
    RowMatrixXd baseline = truth;
    for (Part part : parts) {
      for (int c : motion::part_columns(part)) baseline.col(c).setConstant(tokenizer.stats().mean[c]);
    }
    const json e = reconstruction_errors(truth, recon, clip.betas, clip.origin_xz, body);
    const json b = reconstruction_errors(truth, baseline, clip.betas, clip.origin_xz, body);
    per_clip.push_back({{"id", clip.id}, {"frames", clip.length()}, {"model", e}, {"mean_pose", b}});
    add_weighted(model_sum, e, clip.length());
    add_weighted(base_sum, b, clip.length());
    frames += clip.length();
    for (const auto& p : tokens.parts) {
      PartTokens* dst = nullptr;
      for (auto& q : all_tokens.parts) {
        if (q.part == p.part) dst = &q;
      }
      if (!dst) {
        all_tokens.parts.push_back(p);
        continue;
      }
      CodeMatrix joined(dst->codes.rows() + p.codes.rows(), p.codes.cols());
      joined << dst->codes, p.codes;
      dst->codes = joined;
    }
  }
  scale(model_sum, 1.0 / std::max(1.0, frames));
  scale(base_sum, 1.0 / std::max(1.0, frames));
  json ratio = json::object(), ratio_rel = json::object();
  for (auto it = model_sum.begin(); it != model_sum.end(); ++it) {
    const double m = it.value()["joint_mm"].get<double>();
    const double mr = it.value()["joint_mm_root_relative"].get<double>();
    ratio[it.key()] = m > 0 ? base_sum[it.key()]["joint_mm"].get<double>() / m : 0.0;
    ratio_rel[it.key()] = mr > 0 ? base_sum[it.key()]["joint_mm_root_relative"].get<double>() / mr : 0.0;
  }
  std::vector<std::string> part_names;
  for (Part p : parts) part_names.emplace_back(motion::part_name(p));
  return {{"clips", set.clips.size()},
          {"frames", frames},
          {"parts", part_names},
          {"model", model_sum},
          {"mean_pose", base_sum},
          {"baseline_over_model_joint_mm", ratio},
          {"baseline_over_model_joint_mm_root_relative", ratio_rel},
          {"codebooks", codebook_stats(all_tokens, tokenizer.config().model.codebook_size)},
          {"per_clip", per_clip}};
}

}  // namespace sh::nn
