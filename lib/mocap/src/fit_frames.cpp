// Stage two: per-frame fitting (fit.h), and the helpers both stages share.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include <Eigen/SVD>

#include "fit_costs.h"
#include "fit_shared.h"
#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/motion/rotation.h"

namespace sh::mocap {
namespace detail {

int frame_visible(const MatchedMarkers& mm, const io::MarkerTrajectories& markers, int t) {
  int n = 0;
  for (int c : mm.capture_index) n += markers.valid(t, c) ? 1 : 0;
  return n;
}

void rigid_align(const body::BodyModel& model, const double* rest, const ResolvedLayout& layout,
                 const std::vector<int>& ids, const std::vector<Eigen::Vector3d>& targets,
                 FrameParams* out) {
  // Model markers at the zero pose are rest_joint + offset; Kabsch maps them onto the targets.
  const int n = static_cast<int>(ids.size());
  Eigen::Matrix3Xd A(3, n), B(3, n);
  for (int i = 0; i < n; ++i) {
    const int m = ids[static_cast<size_t>(i)];
    const int j = layout.joint[static_cast<size_t>(m)];
    A.col(i) = Eigen::Vector3d(rest[3 * j], rest[3 * j + 1], rest[3 * j + 2]) + layout.offset[static_cast<size_t>(m)];
    B.col(i) = targets[static_cast<size_t>(i)];
  }
  const Eigen::Vector3d ca = A.rowwise().mean(), cb = B.rowwise().mean();
  const Eigen::Matrix3d H = (A.colwise() - ca) * (B.colwise() - cb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1.0;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  // p = R (x - J0) + J0 + trans must equal R x + (cb - R ca).
  const Eigen::Vector3d J0(rest[0], rest[1], rest[2]);
  const Eigen::Vector3d t = cb - R * ca - J0 + R * J0;
  const Eigen::Vector3d aa = motion::matrix_to_axis_angle(R);
  out->x.setZero();
  for (int c = 0; c < 3; ++c) out->x(c) = t(c), out->x(3 + c) = aa(c);
}

FrameObservation observe(const MatchedMarkers& mm, const io::MarkerTrajectories& markers, int t) {
  FrameObservation o;
  for (int m = 0; m < mm.layout.size(); ++m) {
    const int c = mm.capture_index[static_cast<size_t>(m)];
    if (!markers.valid(t, c)) continue;
    o.ids.push_back(m);
    o.targets.push_back(markers.at(t, c));
  }
  return o;
}

bool layout_has_fingers(const ResolvedLayout& layout) {
  return std::any_of(layout.joint.begin(), layout.joint.end(), [](int j) { return j >= kHandBegin; });
}

void set_silent(ceres::Solver::Options* o) {
  o->logging_type = ceres::SILENT;
  o->minimizer_progress_to_stdout = false;
  o->num_threads = 1;
}

}  // namespace detail

using namespace detail;

MatchedMarkers match_markers(const MarkerLayout& layout, const body::BodyModel& model,
                             const io::MarkerTrajectories& markers, int min_markers, const Eigen::VectorXd& betas) {
  MarkerLayout found;
  found.name = layout.name;
  found.skin_distance = layout.skin_distance;
  MatchedMarkers mm;
  for (const MarkerSpec& s : layout.markers) {
    const int c = markers.find(s.name);
    if (c < 0) continue;
    found.markers.push_back(s);
    mm.capture_index.push_back(c);
  }
  for (const std::string& label : markers.labels) {
    const auto colon = label.rfind(':');
    const std::string bare = colon == std::string::npos ? label : label.substr(colon + 1);
    if (layout.find(bare) < 0 && layout.find(label) < 0) mm.unknown_labels.push_back(label);
  }
  if (found.size() < min_markers) {
    throw Error(layout.name, "only " + std::to_string(found.size()) + " of the capture's " +
                                 std::to_string(markers.num_markers()) + " labels are markers of this layout (" +
                                 std::to_string(min_markers) + " needed); check the layout or the labels");
  }
  mm.layout = resolve_layout(found, model, betas);
  mm.spec = found;
  return mm;
}

io::MarkerTrajectories to_body_frame(const io::MarkerTrajectories& markers) {
  io::MarkerTrajectories out = markers;
  if (markers.up_axis != 'z') return out;
  for (int t = 0; t < out.num_frames(); ++t) {
    for (int m = 0; m < out.num_markers(); ++m) {
      const double y = markers.positions(t, 3 * m + 1), z = markers.positions(t, 3 * m + 2);
      out.positions(t, 3 * m + 1) = z;
      out.positions(t, 3 * m + 2) = -y;
    }
  }
  out.up_axis = 'y';
  return out;
}

namespace detail {

// One frame's problem: marker terms, priors, velocity. `pose_scale` multiplies the priors
// (the first frame's 10x, 5x, 1x passes).
void solve_frame(const body::BodyModel& model, const double* rest, const ResolvedLayout& layout,
                 const FrameObservation& obs, const FitOptions& options, bool fit_hands,
                 const Eigen::VectorXd& hand_mean, const FrameParams* prev1, const FrameParams* prev2,
                 double pose_scale, FrameParams* x) {
  const FitWeights& w = options.weights;
  const int total = layout.size();
  const int seen = static_cast<int>(obs.ids.size());
  const double visible = static_cast<double>(seen) / total;
  const double boost = 1.0 + (1.0 - visible) * w.missing_boost;
  double* trans = x->x.data();
  double* root = trans + 3;
  double* body = trans + 6;
  double* hands = trans + 6 + kBodyPose;

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddParameterBlock(trans, 3);
  problem.AddParameterBlock(root, 3);
  problem.AddParameterBlock(body, kBodyPose);

  MarkerObs body_obs, hand_obs;
  body_obs.weight = hand_obs.weight = w.data * visible;
  for (int i = 0; i < seen; ++i) {
    const int m = obs.ids[static_cast<size_t>(i)];
    MarkerObs& o = layout.joint[static_cast<size_t>(m)] >= kHandBegin ? hand_obs : body_obs;
    o.joint.push_back(layout.joint[static_cast<size_t>(m)]);
    o.offset.push_back(layout.offset[static_cast<size_t>(m)]);
    o.target.push_back(obs.targets[static_cast<size_t>(i)]);
  }
  if (!body_obs.joint.empty()) {
    const int nr = 3 * static_cast<int>(body_obs.joint.size());
    auto* cost = new ceres::AutoDiffCostFunction<BodyMarkerCost, ceres::DYNAMIC, 3, 3, kBodyPose>(
        new BodyMarkerCost{&model, rest, std::move(body_obs)}, nr);
    problem.AddResidualBlock(cost, nullptr, trans, root, body);
  }
  problem.AddResidualBlock(new WeightedDifference(Eigen::VectorXd::Zero(kBodyPose), w.body_prior * boost * pose_scale),
                           nullptr, body);
  if (w.spine_coupling > 0.0) {
    problem.AddResidualBlock(new JointCoupling(3, 6, w.spine_coupling * pose_scale), nullptr, body);
    problem.AddResidualBlock(new JointCoupling(6, 9, w.spine_coupling * pose_scale), nullptr, body);
  }
  if (fit_hands) {
    problem.AddParameterBlock(hands, kHandPose);
    if (!hand_obs.joint.empty()) {
      const int nr = 3 * static_cast<int>(hand_obs.joint.size());
      auto* cost = new ceres::AutoDiffCostFunction<HandMarkerCost, ceres::DYNAMIC, 3, 3, kBodyPose, kHandPose>(
          new HandMarkerCost{&model, rest, std::move(hand_obs)}, nr);
      problem.AddResidualBlock(cost, nullptr, trans, root, body, hands);
    }
    problem.AddResidualBlock(new WeightedDifference(hand_mean, w.hand_prior * boost * pose_scale), nullptr, hands);
  }
  if (prev1 && w.hold > 0.0) {
    // Joints (1..21) with some of their layout markers unseen here: held by the fraction unseen.
    int total_on[kBodyJoints] = {0}, seen_on[kBodyJoints] = {0};
    for (int m = 0; m < total; ++m) {
      const int j = layout.joint[static_cast<size_t>(m)];
      if (j < kBodyJoints) ++total_on[j];
    }
    for (int m : obs.ids) {
      const int j = layout.joint[static_cast<size_t>(m)];
      if (j < kBodyJoints) ++seen_on[j];
    }
    for (int j = 1; j < kBodyJoints; ++j) {
      if (total_on[j] == 0 || seen_on[j] == total_on[j]) continue;
      const double unseen = static_cast<double>(total_on[j] - seen_on[j]) / total_on[j];
      problem.AddResidualBlock(new JointHold(j, prev1->x.segment<3>(6 + 3 * (j - 1)), w.hold * unseen), nullptr,
                               body);
    }
  }
  if (prev1 && prev2 && w.velocity > 0.0) {
    // Constant-velocity prediction 2 x_{t-1} - x_{t-2}, per block.
    const Eigen::VectorXd pred = 2.0 * prev1->x - prev2->x;
    problem.AddResidualBlock(new WeightedDifference(pred.segment(0, 3), w.velocity), nullptr, trans);
    problem.AddResidualBlock(new WeightedDifference(pred.segment(3, 3), w.velocity), nullptr, root);
    problem.AddResidualBlock(new WeightedDifference(pred.segment(6, kBodyPose), w.velocity), nullptr, body);
    if (fit_hands) {
      problem.AddResidualBlock(new WeightedDifference(pred.segment(6 + kBodyPose, kHandPose), w.velocity), nullptr,
                               hands);
    }
  }
  ceres::Solver::Options so;
  set_silent(&so);
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.frame_iterations;
  so.function_tolerance = 1e-7;
  so.parameter_tolerance = 1e-8;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
}

}  // namespace detail

namespace {

// Fits frames [begin, end) in order; frames before `keep` only warm the track up.
void fit_run(const body::BodyModel& model, const double* rest, const MatchedMarkers& mm,
             const io::MarkerTrajectories& markers, const FitOptions& options, const motion::RowMatrixXd* gloves,
             int begin, int keep, int end, std::vector<FrameParams>* params, std::vector<char>* fitted,
             std::atomic<int>* done) {
  const bool fingers = layout_has_fingers(mm.layout);
  FrameParams prev1, prev2, cur;
  int history = 0;  // consecutive fitted frames behind t
  for (int t = begin; t < end; ++t) {
    const FrameObservation obs = observe(mm, markers, t);
    Eigen::VectorXd hand_mean = Eigen::VectorXd::Zero(kHandPose);
    if (gloves) hand_mean = gloves->row(t).transpose();
    if (static_cast<int>(obs.ids.size()) < options.min_markers) {
      history = 0;
      if (t >= keep) (*fitted)[static_cast<size_t>(t)] = 0;
      if (t >= keep) done->fetch_add(1);
      continue;
    }
    if (history == 0) {
      rigid_align(model, rest, mm.layout, obs.ids, obs.targets, &cur);
      cur.x.segment(6 + kBodyPose, kHandPose) = hand_mean;
      for (double scale : {10.0, 5.0, 1.0}) {
        solve_frame(model, rest, mm.layout, obs, options, fingers, hand_mean, nullptr, nullptr, scale, &cur);
      }
    } else {
      cur = prev1;
      if (!fingers) cur.x.segment(6 + kBodyPose, kHandPose) = hand_mean;
      solve_frame(model, rest, mm.layout, obs, options, fingers, hand_mean, &prev1, history >= 2 ? &prev2 : nullptr,
                  1.0, &cur);
    }
    prev2 = prev1;
    prev1 = cur;
    ++history;
    if (t >= keep) {
      (*params)[static_cast<size_t>(t)] = cur;
      (*fitted)[static_cast<size_t>(t)] = 1;
      done->fetch_add(1);
    }
  }
}

}  // namespace

FrameFits fit_frames(const body::BodyModel& model, const SubjectFit& subject, const io::MarkerTrajectories& markers,
                     const FitOptions& options, const motion::RowMatrixXd* glove_hands,
                     const std::function<void(int, int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int T = markers.num_frames();
  if (glove_hands && (glove_hands->rows() != T || glove_hands->cols() != kHandPose)) {
    throw std::invalid_argument("fit_frames: glove hand poses must be " + std::to_string(T) + " x 90, got " +
                                std::to_string(glove_hands->rows()) + " x " + std::to_string(glove_hands->cols()));
  }
  const MatchedMarkers shaped = match_markers(subject.layout, model, markers, options.min_markers, subject.betas);
  const motion::RowMatrixXd rest = body::shaped_joints(model, subject.betas);

  std::vector<FrameParams> params(static_cast<size_t>(T));
  std::vector<char> fitted(static_cast<size_t>(T), 0);
  std::atomic<int> done{0};
  const int runs = std::max(1, std::min(options.threads, T / 64 + 1));
  constexpr int kWarmUp = 15;  // frames a run fits before its first kept frame
  std::vector<std::thread> threads;
  for (int r = 0; r < runs; ++r) {
    const int keep = static_cast<int>(static_cast<int64_t>(T) * r / runs);
    const int end = static_cast<int>(static_cast<int64_t>(T) * (r + 1) / runs);
    const int begin = std::max(0, keep - kWarmUp);
    threads.emplace_back(fit_run, std::cref(model), rest.data(), std::cref(shaped), std::cref(markers),
                         std::cref(options), glove_hands, begin, keep, end, &params, &fitted, &done);
  }
  if (progress) {
    while (done.load() < T) {
      progress(done.load(), T);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    progress(T, T);
  }
  for (auto& th : threads) th.join();

  FrameFits out;
  out.marker_names = shaped.layout.names;
  out.poses = motion::RowMatrixXd::Zero(T, motion::kPoseDims);
  out.trans = motion::RowMatrixXd::Zero(T, 3);
  const int M = shaped.layout.size();
  out.residual = motion::RowMatrixXd::Constant(T, M, std::nan(""));
  double sq = 0.0;
  long count = 0;
  for (int t = 0; t < T; ++t) {
    if (!fitted[static_cast<size_t>(t)]) {
      out.unfitted_frames.push_back(t);
      // The body holds its last fitted pose; the gloves still say what the fingers do.
      if (t > 0) out.poses.row(t) = out.poses.row(t - 1), out.trans.row(t) = out.trans.row(t - 1);
      if (glove_hands) out.poses.block(t, 3 * kHandBegin, 1, kHandPose) = glove_hands->row(t);
      continue;
    }
    const Eigen::VectorXd& x = params[static_cast<size_t>(t)].x;
    out.trans.row(t) = x.segment(0, 3).transpose();
    out.poses.block(t, 0, 1, 3 + kBodyPose) = x.segment(3, 3 + kBodyPose).transpose();
    out.poses.block(t, 3 * kHandBegin, 1, kHandPose) = x.segment(6 + kBodyPose, kHandPose).transpose();
  }
  // Residuals of the fitted frames, with the markers placed as layout.h places them.
  const motion::RowMatrixXd placed = marker_positions(model, subject.betas, shaped.layout, out.poses, out.trans);
  for (int t = 0; t < T; ++t) {
    if (!fitted[static_cast<size_t>(t)]) continue;
    for (int m = 0; m < M; ++m) {
      const int c = shaped.capture_index[static_cast<size_t>(m)];
      if (!markers.valid(t, c)) continue;
      const double d = (placed.block<1, 3>(t, 3 * m).transpose() - markers.at(t, c)).norm();
      out.residual(t, m) = d;
      sq += d * d;
      ++count;
    }
  }
  out.rms_m = count ? std::sqrt(sq / static_cast<double>(count)) : 0.0;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace sh::mocap
