#include "sh/eval/emotion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/motion/rotation.h"
#include "sh/motion/stack.h"

namespace sh::eval {
namespace {

// SMPL-X joint indices used by the features.
enum : int {
  kPelvis = 0, kSpine3 = 9, kNeck = 12, kHead = 15, kLeftElbow = 18, kRightElbow = 19,
  kLeftWrist = 20, kRightWrist = 21, kLeftHandPose = 75, kRightHandPose = 120,
};

// Joint positions in the heading frame of each frame: (lateral = body's left, up, forward)
// relative to the pelvis, so place and facing in the room drop out.
struct LocalMotion {
  std::vector<std::array<Eigen::Vector3d, 55>> p;  // per frame
  std::vector<Eigen::Vector3d> pelvis_world;
};

LocalMotion to_local(const motion::RowMatrixXd& joints, const motion::RowMatrixXd& poses) {
  LocalMotion m;
  const Eigen::Index n = joints.rows();
  m.p.resize(static_cast<size_t>(n));
  m.pelvis_world.resize(static_cast<size_t>(n));
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Matrix3d r0 = motion::axis_angle_to_matrix(Eigen::Vector3d(poses.block<1, 3>(t, 0).transpose()));
    Eigen::Vector3d f = r0 * Eigen::Vector3d::UnitZ();
    f.y() = 0.0;
    if (f.norm() < 1e-6) f = Eigen::Vector3d::UnitZ();  // lying flat: any heading
    f.normalize();
    const Eigen::Vector3d up = Eigen::Vector3d::UnitY(), lateral = up.cross(f);
    const Eigen::Vector3d pelvis = joints.block<1, 3>(t, 3 * kPelvis).transpose();
    m.pelvis_world[static_cast<size_t>(t)] = pelvis;
    for (int j = 0; j < 55; ++j) {
      const Eigen::Vector3d d = joints.block<1, 3>(t, 3 * j).transpose() - pelvis;
      m.p[static_cast<size_t>(t)][static_cast<size_t>(j)] = Eigen::Vector3d(lateral.dot(d), up.dot(d), f.dot(d));
    }
  }
  return m;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) {
  const double mu = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - mu) * (x - mu);
  return v.size() < 2 ? 0.0 : std::sqrt(s / static_cast<double>(v.size() - 1));
}

double percentile90(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t k = static_cast<size_t>(0.9 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Features of frames [a, b) (b - a >= 3).
Eigen::VectorXd window_features(const LocalMotion& m, const motion::RowMatrixXd& poses, Eigen::Index a,
                                Eigen::Index b, double fps) {
  std::vector<double> ls, rs, le, re, lh, rh, spread, lreach, rreach, lean, side, pitch, lfing, rfing, sway,
      height, lacc, racc, head, elbows, asym;
  int fast = 0;
  auto speed = [&](Eigen::Index t, int j) {
    const Eigen::Index u = std::min(t + 1, b - 1), s = std::max(t - 1, a);
    return (m.p[static_cast<size_t>(u)][static_cast<size_t>(j)] - m.p[static_cast<size_t>(s)][static_cast<size_t>(j)])
               .norm() * fps / static_cast<double>(u - s);
  };
  for (Eigen::Index t = a; t < b; ++t) {
    const auto& p = m.p[static_cast<size_t>(t)];
    ls.push_back(speed(t, kLeftWrist));
    rs.push_back(speed(t, kRightWrist));
    le.push_back(speed(t, kLeftElbow));
    re.push_back(speed(t, kRightElbow));
    head.push_back(speed(t, kHead));
    fast += (ls.back() > 0.5 || rs.back() > 0.5);
    lh.push_back(p[kLeftWrist].y());
    rh.push_back(p[kRightWrist].y());
    asym.push_back(std::fabs(p[kLeftWrist].y() - p[kRightWrist].y()));
    spread.push_back(std::fabs(p[kLeftWrist].x() - p[kRightWrist].x()));
    elbows.push_back(std::fabs(p[kLeftElbow].x() - p[kRightElbow].x()));
    lreach.push_back(p[kLeftWrist].z());
    rreach.push_back(p[kRightWrist].z());
    const Eigen::Vector3d torso = p[kSpine3];
    lean.push_back(std::atan2(torso.z(), torso.y()));
    side.push_back(std::fabs(std::atan2(torso.x(), torso.y())));
    const Eigen::Vector3d neck_head = p[kHead] - p[kNeck];
    pitch.push_back(std::atan2(neck_head.z(), neck_head.y()));
    double fl = 0.0, fr = 0.0;
    for (int k = 0; k < 15; ++k) {
      fl += poses.block<1, 3>(t, kLeftHandPose + 3 * k).norm();
      fr += poses.block<1, 3>(t, kRightHandPose + 3 * k).norm();
    }
    lfing.push_back(fl / 15.0);
    rfing.push_back(fr / 15.0);
    const Eigen::Index u = std::min(t + 1, b - 1), s = std::max(t - 1, a);
    Eigen::Vector3d dv = m.pelvis_world[static_cast<size_t>(u)] - m.pelvis_world[static_cast<size_t>(s)];
    dv.y() = 0.0;
    sway.push_back(dv.norm() * fps / static_cast<double>(u - s));
    height.push_back(m.pelvis_world[static_cast<size_t>(t)].y());
  }
  for (size_t i = 1; i + 1 < ls.size(); ++i) {
    lacc.push_back(std::fabs(ls[i + 1] - ls[i - 1]) * fps / 2.0);
    racc.push_back(std::fabs(rs[i + 1] - rs[i - 1]) * fps / 2.0);
  }
  Eigen::VectorXd f(kEmotionFeatures);
  f << mean(ls), stddev(ls), percentile90(ls), mean(rs), stddev(rs), percentile90(rs), mean(le), mean(re), mean(lh),
      mean(rh), percentile90(lh), percentile90(rh), mean(spread), stddev(spread), mean(lreach), mean(rreach), mean(lean),
      mean(side), mean(pitch), mean(lfing), mean(rfing), mean(sway), stddev(height),
      static_cast<double>(fast) / static_cast<double>(b - a), mean(lacc), mean(racc), mean(head), mean(elbows),
      mean(asym), stddev(lean);
  return f;
}

cv::Mat to_mat(const motion::RowMatrixXd& features) {
  cv::Mat out(static_cast<int>(features.rows()), static_cast<int>(features.cols()), CV_32F);
  for (int i = 0; i < out.rows; ++i)
    for (int j = 0; j < out.cols; ++j) out.at<float>(i, j) = static_cast<float>(features(i, j));
  return out;
}

}  // namespace

motion::RowMatrixXd emotion_features(const motion::RowMatrixXd& joints, const motion::RowMatrixXd& poses,
                                     const EmotionFeatureOptions& o) {
  if (joints.cols() != 165 || poses.cols() != 165 || joints.rows() != poses.rows()) {
    throw std::invalid_argument("emotion_features: joints and poses must both be T x 165");
  }
  if (joints.rows() < 3) throw std::invalid_argument("emotion_features: needs at least 3 frames");
  if (!joints.allFinite() || !poses.allFinite()) throw std::invalid_argument("emotion_features: NaN or inf in motion");
  if (o.window < 3 || o.stride < 1 || !(o.fps > 0.0)) {
    throw std::invalid_argument("emotion_features: window >= 3, stride >= 1 and fps > 0 needed");
  }
  const LocalMotion m = to_local(joints, poses);
  const Eigen::Index n = joints.rows(), w = std::min<Eigen::Index>(o.window, n);
  std::vector<Eigen::VectorXd> rows;
  for (Eigen::Index a = 0; a + w <= n; a += o.stride) rows.push_back(window_features(m, poses, a, a + w, o.fps));
  motion::RowMatrixXd out(static_cast<Eigen::Index>(rows.size()), kEmotionFeatures);
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return out;
}

motion::RowMatrixXd emotion_features(const body::BodyModel& body, const motion::Clip& clip,
                                     const EmotionFeatureOptions& o) {
  const motion::RowMatrixXd joints = body::joint_positions(body, clip.betas, clip.poses, clip.trans);
  return emotion_features(joints, clip.poses, o);
}

struct EmotionClassifier::Impl {
  cv::Ptr<cv::ml::RTrees> forest;
  EmotionFeatureOptions features;
};

EmotionClassifier::EmotionClassifier() : impl_(std::make_unique<Impl>()) {}
EmotionClassifier::~EmotionClassifier() = default;
EmotionClassifier::EmotionClassifier(EmotionClassifier&&) noexcept = default;
EmotionClassifier& EmotionClassifier::operator=(EmotionClassifier&&) noexcept = default;

const EmotionFeatureOptions& EmotionClassifier::feature_options() const { return impl_->features; }

EmotionClassifier EmotionClassifier::train(const motion::RowMatrixXd& features, const std::vector<int>& labels,
                                           const EmotionTrainOptions& o) {
  if (features.rows() != static_cast<Eigen::Index>(labels.size()) || features.cols() != kEmotionFeatures) {
    throw std::invalid_argument("EmotionClassifier::train: features must be N x " + std::to_string(kEmotionFeatures) +
                                " with N labels");
  }
  std::array<int, motion::kNumEmotions> count{};
  for (int l : labels) {
    if (l < 0 || l >= motion::kNumEmotions) throw std::invalid_argument("EmotionClassifier::train: label outside 0..7");
    ++count[static_cast<size_t>(l)];
  }
  if (std::count_if(count.begin(), count.end(), [](int c) { return c > 0; }) < 2) {
    throw Error("emotion classifier", "training needs windows of at least two emotions");
  }
  cv::theRNG().state = static_cast<uint64_t>(o.seed);
  EmotionClassifier c;
  c.impl_->features = o.features;
  c.impl_->forest = cv::ml::RTrees::create();
  c.impl_->forest->setMaxDepth(o.max_depth);
  c.impl_->forest->setMinSampleCount(2);
  c.impl_->forest->setActiveVarCount(0);  // sqrt(number of features)
  c.impl_->forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, o.trees, 0.0));
  cv::Mat y(static_cast<int>(labels.size()), 1, CV_32S);
  for (size_t i = 0; i < labels.size(); ++i) y.at<int>(static_cast<int>(i)) = labels[i];
  c.impl_->forest->train(cv::ml::TrainData::create(to_mat(features), cv::ml::ROW_SAMPLE, y));
  return c;
}

EmotionClassifier EmotionClassifier::train(const body::BodyModel& body, const std::vector<motion::Clip>& clips,
                                           const EmotionTrainOptions& o) {
  std::vector<motion::RowMatrixXd> parts;
  std::vector<int> labels;
  for (const motion::Clip& clip : clips) {
    if (clip.emotion < 0 || clip.emotion >= motion::kNumEmotions) continue;
    parts.push_back(emotion_features(body, clip, o.features));
    labels.insert(labels.end(), static_cast<size_t>(parts.back().rows()), clip.emotion);
  }
  const motion::RowMatrixXd all = motion::stack_rows(parts, kEmotionFeatures);
  return train(all, labels, o);
}

std::vector<int> EmotionClassifier::votes(const motion::RowMatrixXd& features) const {
  if (!impl_->forest || !impl_->forest->isTrained()) throw std::logic_error("EmotionClassifier: not trained");
  if (features.cols() != kEmotionFeatures) throw std::invalid_argument("EmotionClassifier: wrong feature size");
  std::vector<int> v(motion::kNumEmotions, 0);
  cv::Mat out;
  impl_->forest->predict(to_mat(features), out);
  for (int i = 0; i < out.rows; ++i) {
    const int k = static_cast<int>(std::lround(out.at<float>(i)));
    if (k >= 0 && k < motion::kNumEmotions) ++v[static_cast<size_t>(k)];
  }
  return v;
}

int EmotionClassifier::predict(const motion::RowMatrixXd& features) const {
  const std::vector<int> v = votes(features);
  return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());  // ties: the lower id
}

int EmotionClassifier::predict(const body::BodyModel& body, const motion::Clip& clip) const {
  return predict(emotion_features(body, clip, impl_->features));
}

void EmotionClassifier::save(const std::filesystem::path& path) const {
  if (!impl_->forest || !impl_->forest->isTrained()) throw std::logic_error("EmotionClassifier: not trained");
  // OpenCV picks the format from the extension, so the temporary name keeps it.
  const std::filesystem::path tmp = path.parent_path() / (".tmp-" + path.filename().string());
  {
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw Error(path.string(), "cannot write (format from the extension: .yml .json .xml)");
    fs << "format" << "socialhumanoid-emotion-classifier-1";
    fs << "window" << impl_->features.window << "stride" << impl_->features.stride << "fps" << impl_->features.fps;
    fs << "forest" << "{";
    impl_->forest->write(fs);
    fs << "}";
    fs.release();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path.string(), "cannot move the finished file into place");
  }
}

EmotionClassifier EmotionClassifier::load(const std::filesystem::path& path) {
  require_file(path);
  EmotionClassifier c;
  try {
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    if (!fs.isOpened()) throw Error(path.string(), "not an OpenCV model file");
    if (static_cast<std::string>(fs["format"]) != "socialhumanoid-emotion-classifier-1") {
      throw Error(path.string(), "not an emotion classifier (format key missing or different)");
    }
    c.impl_->features.window = static_cast<int>(fs["window"]);
    c.impl_->features.stride = static_cast<int>(fs["stride"]);
    c.impl_->features.fps = static_cast<double>(fs["fps"]);
    c.impl_->forest = cv::ml::RTrees::create();
    c.impl_->forest->read(fs["forest"]);
  } catch (const cv::Exception& e) {
    throw Error(path.string(), std::string("unreadable classifier: ") + e.what());
  }
  if (!c.impl_->forest->isTrained() || c.impl_->forest->getVarCount() != kEmotionFeatures) {
    throw Error(path.string(), "holds no trained forest over " + std::to_string(kEmotionFeatures) + " features");
  }
  return c;
}

}  // namespace sh::eval
