// Stage one: one shape and one set of latent marker offsets per subject (fit.h).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <numeric>
#include <random>

#include "fit_costs.h"
#include "fit_shared.h"
#include "sh/body/forward.h"
#include "sh/core/error.h"

namespace sh::mocap {

using namespace detail;

namespace {

// MoSh++ takes its frames at random (seed 100) among those where every marker is seen; with
// fewer such frames than asked, the best-covered frames make up the rest.
std::vector<int> pick_frames(const MatchedMarkers& mm, const io::MarkerTrajectories& markers, int count,
                             unsigned seed, int min_markers) {
  const int T = markers.num_frames();
  std::vector<int> seen(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t) seen[static_cast<size_t>(t)] = frame_visible(mm, markers, t);
  const int best = T ? *std::max_element(seen.begin(), seen.end()) : 0;
  if (best < min_markers) {
    throw Error(mm.layout.names.empty() ? "markers" : mm.spec.name,
                "no frame shows " + std::to_string(min_markers) + " or more of the layout's markers");
  }
  std::vector<int> full, rest;
  for (int t = 0; t < T; ++t) (seen[static_cast<size_t>(t)] == best ? full : rest).push_back(t);
  std::mt19937 rng(seed);
  std::shuffle(full.begin(), full.end(), rng);
  std::vector<int> picked(full.begin(), full.begin() + std::min<size_t>(full.size(), static_cast<size_t>(count)));
  if (static_cast<int>(picked.size()) < count) {
    std::stable_sort(rest.begin(), rest.end(),
                     [&](int a, int b) { return seen[static_cast<size_t>(a)] > seen[static_cast<size_t>(b)]; });
    for (int t : rest) {
      if (static_cast<int>(picked.size()) >= count || seen[static_cast<size_t>(t)] < min_markers) break;
      picked.push_back(t);
    }
  }
  std::sort(picked.begin(), picked.end());
  return picked;
}

io::MarkerTrajectories one_frame(const io::MarkerTrajectories& markers, int t) { return io::frames_of(markers, t, 1); }

}  // namespace

SubjectFit fit_subject(const body::BodyModel& model, const MarkerLayout& layout, const io::MarkerTrajectories& markers,
                       const FitOptions& options) {
  const MatchedMarkers mm = match_markers(layout, model, markers, options.min_markers);
  const int M = mm.layout.size();
  const int nb = std::min(options.num_betas, model.num_betas());
  const bool fingers = layout_has_fingers(mm.layout);
  const FitWeights& w = options.weights;

  SubjectFit out;
  out.ignored_labels = mm.unknown_labels;
  out.frames = pick_frames(mm, markers, options.subject_frames, options.seed, options.min_markers);
  out.betas = Eigen::VectorXd::Zero(nb);

  // Each frame's pose from the layout as given (betas 0), one frame at a time.
  SubjectFit initial;
  initial.layout = mm.spec;
  initial.betas = out.betas;
  const int K = static_cast<int>(out.frames.size());
  std::vector<FrameParams> frames(static_cast<size_t>(K));
  FitOptions single = options;
  single.threads = 1;
  for (int k = 0; k < K; ++k) {
    const FrameFits f = fit_frames(model, initial, one_frame(markers, out.frames[static_cast<size_t>(k)]), single);
    Eigen::VectorXd& x = frames[static_cast<size_t>(k)].x;
    x.segment(0, 3) = f.trans.row(0).transpose();
    x.segment(3, 3 + kBodyPose) = f.poses.row(0).segment(0, 3 + kBodyPose).transpose();
    x.segment(6 + kBodyPose, kHandPose) = f.poses.row(0).segment(3 * kHandBegin, kHandPose).transpose();
  }

  // The joint problem: betas, latent offsets, and the K frames' poses.
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(std::max(nb, 1));
  Eigen::VectorXd local(3 * M);
  for (int m = 0; m < M; ++m) local.segment<3>(3 * m) = mm.layout.local[static_cast<size_t>(m)];
  const Eigen::VectorXd local0 = local;
  std::vector<FrameObservation> observations;
  for (int t : out.frames) observations.push_back(observe(mm, markers, t));
  constexpr int kRounds = 2;

  // Block coordinate descent on the stage-one objective: the shape and offsets with the poses
  // held (the markers are then nearly linear in them, so a few iterations do), then each
  // frame's pose with the shape held, a few rounds per annealing step. Solving all of it at
  // once spent two minutes on a 44-marker capture for the same optimum.
  const auto shaped_layout = [&] {
    MarkerLayout l = mm.spec;
    for (int m = 0; m < M; ++m) {
      MarkerSpec& s = l.markers[static_cast<size_t>(m)];
      s.joint = mm.layout.joint[static_cast<size_t>(m)];
      s.at = mm.layout.at[static_cast<size_t>(m)];
      s.vertex = -1;
      s.offset = local.segment<3>(3 * m);
    }
    return l;
  };
  for (size_t step = 0; step <= w.anneal.size(); ++step) {
    // The last pass frees the shape and the poses together at the final annealing factor: from
    // the alternation's point it converges in a few iterations where the alternation would
    // need many (the poses compensate bone lengths, so shape and pose steps zig-zag).
    const bool joint = step == w.anneal.size();
    const double anneal = w.anneal[std::min(step, w.anneal.size() - 1)];
    for (int round = 0; round < (joint ? 1 : kRounds); ++round) {
      ceres::Problem::Options po;
      po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      problem.AddParameterBlock(betas.data(), static_cast<int>(betas.size()));
      problem.AddParameterBlock(local.data(), 3 * M);
      if (nb == 0) problem.SetParameterBlockConstant(betas.data());
      // The joint pass holds the offsets (the shape steps placed them) and frees the shape with
      // the poses, the pair that zig-zags: a quarter of the derivatives of freeing all three.
      if (!options.fit_offsets) problem.SetParameterBlockConstant(local.data());
      for (int k = 0; k < K; ++k) {
        const FrameObservation& obs = observations[static_cast<size_t>(k)];
        double* x = frames[static_cast<size_t>(k)].x.data();
        auto* functor = new SubjectMarkerCost;
        functor->model = &model;
        functor->num_betas = nb;
        functor->n = fingers ? motion::kNumJoints : kBodyJoints;
        functor->weight = w.subject_data * (static_cast<double>(obs.ids.size()) / M) / anneal;
        for (size_t i = 0; i < obs.ids.size(); ++i) {
          const int m = obs.ids[i];
          functor->marker.push_back(m);
          functor->joint.push_back(mm.layout.joint[static_cast<size_t>(m)]);
          functor->at.push_back(mm.layout.at[static_cast<size_t>(m)]);
          functor->target.push_back(obs.targets[i]);
        }
        auto* cost = new ceres::DynamicAutoDiffCostFunction<SubjectMarkerCost, 8>(functor);
        cost->AddParameterBlock(static_cast<int>(betas.size()));
        cost->AddParameterBlock(3 * M);
        cost->AddParameterBlock(3);
        cost->AddParameterBlock(3);
        cost->AddParameterBlock(kBodyPose);
        cost->AddParameterBlock(kHandPose);
        cost->SetNumResiduals(3 * static_cast<int>(obs.ids.size()));
        problem.AddResidualBlock(cost, nullptr, std::vector<double*>{betas.data(), local.data(), x, x + 3, x + 6,
                                                                     x + 6 + kBodyPose});
        // The poses are held here (no derivatives are taken for constant blocks), except in the
        // joint pass, where their priors join.
        if (!joint) {
          for (double* block : {x, x + 3, x + 6, x + 6 + kBodyPose}) problem.SetParameterBlockConstant(block);
          continue;
        }
        problem.AddResidualBlock(new WeightedDifference(Eigen::VectorXd::Zero(kBodyPose), w.subject_body_prior * anneal),
                                 nullptr, x + 6);
        if (!fingers) {
          problem.SetParameterBlockConstant(x + 6 + kBodyPose);
        } else {
          problem.AddResidualBlock(new WeightedDifference(Eigen::VectorXd::Zero(kHandPose), w.hand_prior * anneal),
                                   nullptr, x + 6 + kBodyPose);
        }
      }
      if (nb > 0) {
        problem.AddResidualBlock(new WeightedDifference(Eigen::VectorXd::Zero(nb), w.subject_betas * anneal), nullptr,
                                 betas.data());
      }
      if (options.fit_offsets) {
        problem.AddResidualBlock(new WeightedDifference(local0, w.subject_offset * anneal), nullptr, local.data());
      }
      ceres::Solver::Options so;
      set_silent(&so);
      so.linear_solver_type = joint ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
      so.max_num_iterations = options.subject_iterations;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &problem, &summary);
      out.iterations += static_cast<int>(summary.iterations.size());
      if (std::getenv("SH_DEBUG_FIT")) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
      if (joint) break;

      // Each frame's pose under stage one's weights, with the shape and offsets just found.
      const ResolvedLayout resolved = resolve_layout(shaped_layout(), model, betas.head(nb));
      const motion::RowMatrixXd rest = body::shaped_joints(model, betas.head(nb));
      FitOptions pose_options = options;
      pose_options.weights.data = w.subject_data / anneal;
      pose_options.weights.body_prior = w.subject_body_prior * anneal;
      pose_options.weights.hand_prior = w.hand_prior * anneal;
      pose_options.weights.missing_boost = 0.0;
      const Eigen::VectorXd no_hands = Eigen::VectorXd::Zero(kHandPose);
      for (int k = 0; k < K; ++k) {
        solve_frame(model, rest.data(), resolved, observations[static_cast<size_t>(k)], pose_options, fingers,
                    no_hands, nullptr, nullptr, 1.0, &frames[static_cast<size_t>(k)]);
      }
    }
  }

  out.betas = betas.head(nb);
  out.layout = mm.spec;
  for (int m = 0; m < M; ++m) {
    MarkerSpec& s = out.layout.markers[static_cast<size_t>(m)];
    s.joint = mm.layout.joint[static_cast<size_t>(m)];
    s.at = mm.layout.at[static_cast<size_t>(m)];
    s.vertex = -1;  // now carried by its joint
    s.offset = local.segment<3>(3 * m);
  }
  // The subject's RMS over its frames, with the shape and offsets found.
  double sq = 0.0;
  long count = 0;
  for (int t : out.frames) {
    const FrameFits f = fit_frames(model, out, one_frame(markers, t), single);
    for (int m = 0; m < f.residual.cols(); ++m) {
      if (!std::isnan(f.residual(0, m))) sq += f.residual(0, m) * f.residual(0, m), ++count;
    }
  }
  out.rms_m = count ? std::sqrt(sq / static_cast<double>(count)) : 0.0;
  return out;
}

}  // namespace sh::mocap
