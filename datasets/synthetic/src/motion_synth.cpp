// Motion from speech: see corpus.h for what depends on what.
//
// Arms are specified where gesture lives, in task space: the wrist's target in the chest
// frame, relative to its shoulder. A two-bone IK with an elbow pole (out, back, a little down) turns it
// into shoulder and elbow rotations, so arm height and openness are direct knobs, the elbow
// never bends past 143 degrees, and the hand never enters the torso (targets and pole keep
// wrists and elbows outside it; the generator measures it with FK on every clip).
//
// Strokes. Each chosen onset is a "hit": the wrist's loop arrives there with zero velocity,
// coming down from a lift. Between two hits of one gesture unit the hand travels a loop (up,
// and forward then back), timed with a minimum-jerk warp, so the only speed minima of a unit
// are its hits; a gap longer than the emotion's longest loop is a hold, then a loop into the
// next hit. A unit starts with a preparation from the rest pose (arriving at the first hit) and
// ends with a slow retraction (leaving the last hit), both minimum-jerk, so the rest-to-gesture
// transitions are smooth and do not add fast stops off the onsets.
//
// Hits are slow-downs, not stops, and the whole upper body moves with them (beat_phase): while
// the speech is voiced, the torso bows into every hit and sways sideways through it, the
// shoulders lift into it and the hand sweeps sideways through it. So every upper-body joint
// (spine2 up to the wrists) has a speed minimum on each hit that stays above BEAT2's beat
// threshold, and none in the pauses: the ground truth's beat consistency is high against its
// own speech and drops against speech that is not its own.
#include "motion_synth.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "random.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/motion/rotation.h"

namespace sh::synthetic {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = 3.14159265358979323846;
constexpr double kSoleRadius = 0.028;  // the stand-in's sole below the foot joint
constexpr double kRestReach = 0.4807;  // the stand-in's arm length at betas 0 (shoulder-wrist)

// SMPL-X joints used here.
enum J : int {
  kPelvis = 0, kLHip = 1, kRHip = 2, kSpine1 = 3, kLKnee = 4, kRKnee = 5, kSpine2 = 6, kLAnkle = 7,
  kRAnkle = 8, kSpine3 = 9, kNeck = 12, kLCollar = 13, kRCollar = 14, kHead = 15, kLShoulder = 16,
  kRShoulder = 17, kLElbow = 18, kRElbow = 19, kLWrist = 20, kRWrist = 21, kJaw = 22,
  kLHand = 25, kRHand = 40
};

Mat3 rx(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 ry(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
Mat3 ypr(double pitch, double yaw, double roll) { return ry(yaw) * rx(pitch) * rz(roll); }

void set_joint(Eigen::VectorXd& pose, int j, const Mat3& R) { pose.segment<3>(3 * j) = motion::matrix_to_axis_angle(R); }

// One gesture unit of one arm: hits with their points (chest-frame offsets from the shoulder,
// already mirrored for the arm) and lifts, the loop durations before each hit (index 0 unused),
// and the preparation and retraction times.
struct Unit {
  std::vector<double> hits, lifts, loops;
  std::vector<Vec3> points;
  std::vector<Eigen::Vector2d> palms;  // per hit: the palm's (twist, flexion) offset, rad
  double prep = 0.5, retract = 0.8;
};

struct ArmPlan {
  std::vector<Unit> units;
  Vec3 rest_base = Vec3::Zero();
  SmoothNoise drift[3];
  // The hands are never quite still, at rest or holding in gesture space (2_scott_0_1_1's
  // wrists are below 0.1 m/s in 2 % of its frames).
  double drift_amp = 0.075;
  Vec3 drift_at(double t) const { return drift_amp * Vec3(drift[0](t), drift[1](t), drift[2](t)); }
  // Half as much in gesture space, where a larger wander would carry a loop's top near the
  // shoulder (the IK's closest reach).
  Vec3 gesture_drift(double t) const { return 0.5 * drift_at(t); }
  Vec3 rest(double t) const { return rest_base + drift_at(t); }
};

// The wrist target at time t as a world-frame offset from the shoulder, and how engaged in
// gesture the arm is (0 rest .. 1 gesturing). Gesture points and lifts live in the chest frame
// (gesture space moves with the torso); rest points in the upright frame (the root's yaw only):
// resting hands hang under the shoulders whatever the torso does, so a slumped torso does not
// push them into the belly.
// palm: the palm's (twist, flexion) offset of the current hits, blended like the points.
Vec3 arm_target(const ArmPlan& plan, double t, const Mat3& chest, const Mat3& upright, double* engagement,
                Eigen::Vector2d* palm) {
  const Vec3 up = chest.col(1), fwd = chest.col(2);
  auto rest = [&] { return Vec3(upright * plan.rest(t)); };
  *engagement = 0;
  palm->setZero();
  for (const Unit& u : plan.units) {
    const double t0 = u.hits.front() - u.prep, t1 = u.hits.back() + u.retract;
    if (t < t0) break;
    if (t > t1) continue;
    if (t <= u.hits.front()) {
      const double s = hit_warp((t - t0) / u.prep);
      *engagement = s;
      *palm = s * u.palms.front();
      return (1 - s) * rest() + s * (chest * u.points.front() + plan.gesture_drift(t)) +
             0.7 * u.lifts.front() * std::sin(kPi * s) * up;
    }
    if (t >= u.hits.back()) {
      const double s = settle_warp((t - u.hits.back()) / u.retract);
      *engagement = 1 - s;
      *palm = (1 - s) * u.palms.back();
      return (1 - s) * (chest * u.points.back() + plan.gesture_drift(t)) + s * rest();
    }
    *engagement = 1;
    const size_t k = static_cast<size_t>(std::upper_bound(u.hits.begin(), u.hits.end(), t) - u.hits.begin());
    // hits[k-1] <= t < hits[k]
    const double L = u.loops[k];
    const double start = u.hits[k] - L;
    if (t < start) {
      *palm = u.palms[k - 1];
      return chest * u.points[k - 1] + plan.gesture_drift(t);
    }
    const double s = hit_warp((t - start) / L);
    *palm = (1 - s) * u.palms[k - 1] + s * u.palms[k];
    return chest * ((1 - s) * u.points[k - 1] + s * u.points[k]) + plan.gesture_drift(t) +
           u.lifts[k] * (std::sin(kPi * s) * up + 0.3 * std::sin(2 * kPi * s) * fwd);
  }
  return rest();
}

// The beat clock of the gesture units: a phase that advances by 2 pi from one hit to the next
// (so it is a multiple of 2 pi on every hit), its rate, and how engaged the body is (0 rest ..
// 1 gesturing, as the arms). The body's coupled motions are functions of it: components that
// peak on the hits (cos) and components that pass through zero there at a set speed (sin, with
// an amplitude of speed / rate), so that every upper-body joint slows down on a hit without
// stopping - a speed minimum above the BC threshold, as the slow-downs of human gesture hits.
struct BeatPhase {
  double phase = 0, rate = 0, engagement = 0;
  double unit_rate = 1;  // the rate over the unit's mean hit interval (constant within a unit)
};
BeatPhase beat_phase(const std::vector<Unit>& units, double t) {
  BeatPhase b;
  for (const Unit& u : units) {
    const double t0 = u.hits.front() - u.prep, t1 = u.hits.back() + u.retract;
    if (t < t0) break;
    if (t > t1) continue;
    const size_t n = u.hits.size();
    b.unit_rate = 2 * kPi * static_cast<double>(std::max<size_t>(1, n - 1)) /
                  (n > 1 ? u.hits.back() - u.hits.front() : u.prep);
    if (t <= u.hits.front()) {
      b.rate = 2 * kPi / u.prep;
      b.phase = -(u.hits.front() - t) * b.rate;
      b.engagement = hit_warp((t - t0) / u.prep);
      return b;
    }
    if (t >= u.hits.back()) {
      const double last = n > 1 ? u.hits[n - 1] - u.hits[n - 2] : u.prep;
      b.rate = 2 * kPi / last;
      b.phase = 2 * kPi * static_cast<double>(n - 1) + (t - u.hits.back()) * b.rate;
      b.engagement = 1 - settle_warp((t - u.hits.back()) / u.retract);
      return b;
    }
    const size_t k = static_cast<size_t>(std::upper_bound(u.hits.begin(), u.hits.end(), t) - u.hits.begin());
    const double gap = u.hits[k] - u.hits[k - 1];
    b.rate = 2 * kPi / gap;
    b.phase = 2 * kPi * static_cast<double>(k - 1) + (t - u.hits[k - 1]) * b.rate;
    b.engagement = 1;
    return b;
  }
  return b;
}

// Two-bone IK for one arm. side = +1 left (outward is +x), -1 right.
struct ArmRig {
  int collar, shoulder, elbow, wrist;
  double side;
  double l1, l2;
  Vec3 a0, h0;  // rest upper-arm direction and elbow hinge axis (world = local at rest)
};

ArmRig make_rig(const motion::RowMatrixXd& J, bool left) {
  ArmRig r;
  r.collar = left ? kLCollar : kRCollar;
  r.shoulder = left ? kLShoulder : kRShoulder;
  r.elbow = left ? kLElbow : kRElbow;
  r.wrist = left ? kLWrist : kRWrist;
  r.side = left ? 1.0 : -1.0;
  const Vec3 s = J.row(r.shoulder).transpose(), e = J.row(r.elbow).transpose(), w = J.row(r.wrist).transpose();
  r.l1 = (e - s).norm();
  r.l2 = (w - e).norm();
  r.a0 = (e - s).normalized();
  // Flexion brings the forearm forward (+z) in the T-pose: the hinge is a0 x z.
  r.h0 = r.a0.cross(Vec3::UnitZ()).normalized();
  return r;
}

// Sets the shoulder and elbow rotations so the wrist reaches `target` (world), given the
// collar's global rotation and the shoulder's world position from FK.
// The torso as the measurement sees it: the segment from the pelvis to the neck joint; wrists
// and elbows stay at least kClearance from it (the chest is 0.155 m wide and 0.10 m deep from
// its axis, the arm 0.04 m thick).
struct TorsoAxis {
  Vec3 a, b;
  // Distance from the segment (a capsule: beyond its ends, from the end point) and the
  // direction away from it. Continuous everywhere, so that an elbow passing the neck's height
  // is not suddenly free of the torso (or suddenly pushed off it) from one frame to the next.
  double distance(const Vec3& p, Vec3* away = nullptr) const {
    const Vec3 ax = b - a;
    const double s = std::clamp((p - a).dot(ax) / ax.squaredNorm(), 0.0, 1.0);
    const Vec3 d = p - (a + s * ax);
    if (away) *away = d.norm() > 1e-9 ? Vec3(d.normalized()) : Vec3(0, 0, 1);
    return d.norm();
  }
};
constexpr double kClearance = 0.145;
// Speeds through a hit (the coupled motions of beat_phase): the torso's sideways sway (rad/s,
// summed over the spine) and the hand's sideways sweep (m/s, on top of what the torso
// carries), and how far the shoulders lift into a hit (rad). BEAT2's beat consistency counts a
// speed minimum as a beat only above 0.3 x BEAT2's mean speed of the joint (0.026-0.031 m/s for
// spine2, spine3, neck, head, collars and shoulders, 0.075-0.081 m/s for the wrists). spine1
// moves only with the pelvis (0.08 m below it): a beat there would need the pelvis to rock by
// several degrees per stroke, so it gets none.
constexpr double kTrunkHitSpeed = 0.45;
// A loop of lift A over L seconds peaks near 4.7 A / L m/s: lifts are capped at this many
// metres per second of loop, so no stroke is faster than about 1.9 m/s (real speakers' hands
// reach 2.5 m/s; 2_scott_0_1_1's do).
constexpr double kLiftPerLoopSecond = 0.4;
// Retractions take this many stroke times, within [min, max] s: the hands drop back to rest
// quickly, as the real clip's do, so that a pause of a second or more is a return to rest.
constexpr double kRetractPerStroke = 1.6;
constexpr double kRetractMin = 0.8;
// Preparations from rest take at least this long: a hand raised half a metre from the side in
// less would pass 2.5 m/s (the real clip's fastest).
constexpr double kPrepMin = 0.45;
// Gesture points (right-arm convention: x toward the midline, y up, z forward, from the
// shoulder) stay in this box: far enough in front and to the side that the two-bone IK never
// folds the arm into the torso (a target low, close and across the belly flips the elbow).
const Vec3 kGestureSpaceLo(-0.45, -0.42, 0.22);
const Vec3 kGestureSpaceHi(0.08, -0.08, 0.44);
constexpr double kHandTop = 0.06;     // m above the shoulder, in the chest frame
constexpr double kTravelPerLoopSecond = 0.85;  // m/s: min-jerk travel peaks at 1.875 x its mean
constexpr double kHandInward = 0.06;  // m from the shoulder toward the midline
constexpr double kRetractMax = 1.2;
constexpr double kHandHitSpeed = 0.07;
constexpr double kShoulderLift = 0.06;

void solve_arm(const ArmRig& r, const Mat3& collar_rot, const Vec3& shoulder, Vec3 target, const Vec3& pole,
               const TorsoAxis& torso, Eigen::VectorXd& pose) {
  Vec3 away;
  const double dt = torso.distance(target, &away);
  if (dt < kClearance) target += (kClearance - dt) * away;  // wrist targets never inside the torso
  Vec3 dvec = target - shoulder;
  double d = dvec.norm();
  // At most 94 % of the full reach, approached smoothly from 80 %: near full extension a small
  // change of distance takes a large turn of the elbow, and a hard stop there would spin and
  // then halt it within a frame (over 15 rad/s in a fast stroke).
  const double d_max = 0.94 * (r.l1 + r.l2), d_knee = 0.80 * (r.l1 + r.l2);
  // The wrist at least half the arm's length from the shoulder (elbow flexion at most about
  // 120 degrees): the upper arm's direction turns at the hand's speed over that distance, and
  // a hand passing close to its shoulder would spin the shoulder over 15 rad/s.
  const double d_min = 0.5 * (r.l1 + r.l2);
  const Vec3 u = d > 1e-9 ? Vec3(dvec / d) : Vec3(0, -1, 0);
  if (d > d_knee) d = d_knee + (d_max - d_knee) * std::tanh((d - d_knee) / (d_max - d_knee));
  d = std::max(d, d_min);
  Vec3 p = pole - pole.dot(u) * u;
  if (p.norm() < 1e-6) p = Vec3(0, 0, -1) - Vec3(0, 0, -1).dot(u) * u;
  p.normalize();
  const double cos_alpha = std::clamp((r.l1 * r.l1 + d * d - r.l2 * r.l2) / (2 * r.l1 * d), -1.0, 1.0);
  const double alpha = std::acos(cos_alpha);
  // The elbow swivels about the shoulder-wrist line; if the pole's choice puts it into the
  // torso, turn it (in 10 degree steps, either way) to the nearest clear position.
  Vec3 elbow = shoulder + r.l1 * (cos_alpha * u + std::sin(alpha) * p);
  if (torso.distance(elbow) < kClearance) {
    double best = torso.distance(elbow);
    const Vec3 p0 = p;
    for (int step = 1; step <= 18 && best < kClearance; ++step) {
      for (double sign : {1.0, -1.0}) {
        const Vec3 pk = Eigen::AngleAxisd(sign * step * kPi / 18, u) * p0;
        const Vec3 ek = shoulder + r.l1 * (cos_alpha * u + std::sin(alpha) * pk);
        const double dk = torso.distance(ek);
        if (dk > best) {
          best = dk;
          p = pk;
          elbow = ek;
        }
      }
    }
  }
  const Vec3 wrist = shoulder + d * u;
  const Vec3 a = (elbow - shoulder).normalized();
  const Vec3 b = (wrist - elbow).normalized();
  const Vec3 h = p.cross(u).normalized();
  Mat3 F0, F;
  F0 << r.a0, r.h0, r.a0.cross(r.h0);
  const Vec3 h_ortho = (h - h.dot(a) * a).normalized();
  F << a, h_ortho, a.cross(h_ortho);
  const Mat3 G_s = F * F0.transpose();
  const double theta = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
  set_joint(pose, r.shoulder, collar_rot.transpose() * G_s);
  pose.segment<3>(3 * r.elbow) = theta * r.h0;
}

// Hand shape: fingers curled by `curl` (rad per joint), spread, for the hand starting at `base`
// (25 left, 40 right). Flexion is -z on the left hand and +z on the right (toward the palm);
// the mirror image of an axis-angle (x, y, z) is (x, -y, -z).
void set_hand(Eigen::VectorXd& pose, int base, bool left, double curl, double spread) {
  const double s = left ? -1.0 : 1.0;
  const double seg_w[3] = {0.8, 1.0, 0.7};
  // SMPL-X finger order: index, middle, pinky, ring, thumb; spread away from the middle finger.
  const double spread_w[4] = {1.0, 0.0, -1.0, -0.5};
  for (int f = 0; f < 4; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int j = base + 3 * f + k;
      const Mat3 R = rz(s * curl * seg_w[k]) * (k == 0 ? ry(s * spread * spread_w[f]) : Mat3::Identity());
      set_joint(pose, j, R);
    }
  }
  for (int k = 0; k < 3; ++k) set_joint(pose, base + 12 + k, rz(s * 0.45 * curl * seg_w[k]));
}

Vec3 rest_offset(RestKind kind, bool dominant) {
  switch (kind) {
    case RestKind::kSides: return {-0.05, -0.44, 0.07};
    case RestKind::kClasped: return {0.12, -0.40, 0.22};
    case RestKind::kHandOnWrist: return dominant ? Vec3(0.15, -0.41, 0.22) : Vec3(0.09, -0.45, 0.20);
  }
  return {-0.05, -0.44, 0.07};
}

// Right-arm convention (x toward the midline) to the arm's chest-frame offset.
Vec3 mirror_for(bool left, const Vec3& v) { return left ? Vec3(-v.x(), v.y(), v.z()) : v; }

}  // namespace

MotionOutput synthesize_motion(const MotionInput& in) {
  const EmotionStyle& st = *in.style;
  const SpeakerStyle& spk = *in.speaker;
  const int T = in.frames;
  const double fps = in.fps;
  const double duration = T / fps;
  Rng rng{in.seed, 0x4D07ull};

  const body::BodyModel& model = body::standin_body();
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(300);
  betas(0) = spk.betas[0];
  betas(1) = spk.betas[1];
  const motion::RowMatrixXd J = body::shaped_joints(model, betas);
  const ArmRig rigs[2] = {make_rig(J, true), make_rig(J, false)};  // 0 left, 1 right
  const double scale = (rigs[0].l1 + rigs[0].l2) / kRestReach;

  // ---- strokes on onsets ----
  const double rate = std::clamp(st.stroke_prob * spk.gesture_rate, 0.05, 0.97);
  const double min_gap = st.min_gap_s / std::sqrt(spk.gesture_rate);
  std::vector<double> hits, hit_onsets;
  double last = -1e9;
  for (const auto& [ps, pe] : in.phrases) {
    bool first = true;
    for (double o : in.onsets) {
      if (o < ps - 0.03 || o > pe + 0.03) continue;
      if (o < 0.8 || o > duration - 0.4 || o - last < min_gap) continue;
      if (rng.chance(first ? std::max(rate, 0.85) : rate)) {
        hits.push_back(o);
        last = o;
      }
      first = false;
    }
  }

  // ---- gesture units ----
  const int dominant = spk.handedness > 0 ? 1 : 0;  // arm index
  const double prep_max = std::clamp(st.stroke_time_s * 1.2, kPrepMin, 1.0);
  const double retract_max = std::clamp(kRetractPerStroke * st.stroke_time_s, kRetractMin, kRetractMax);
  const double unit_gap = prep_max + retract_max + 0.25;
  ArmPlan plans[2];
  for (int a = 0; a < 2; ++a) {
    const bool left = a == 0;
    plans[a].rest_base = scale * mirror_for(left, rest_offset(spk.rest, a == dominant) + spk.rest_offset);
    for (auto& n : plans[a].drift) n = SmoothNoise(rng, 0.1, 0.35);
  }
  std::vector<Stroke> strokes;
  std::vector<Unit> clock_units;  // the units' hits and times, for the body's beat clock
  const double amp_ratio = st.amplitude / 0.1;
  for (size_t i = 0; i < hits.size();) {
    size_t j = i + 1;
    while (j < hits.size() && hits[j] - hits[j - 1] <= unit_gap) ++j;
    const bool both = rng.chance(st.two_hand_prob);
    Unit u;
    u.prep = std::min(std::clamp(st.stroke_time_s * rng.uniform(0.9, 1.2), kPrepMin, 1.0), hits[i] - 0.1);
    u.retract = std::clamp(kRetractPerStroke * st.stroke_time_s * rng.uniform(0.85, 1.0), kRetractMin, kRetractMax);
    const Vec3 unit_shift(rng.uniform(-0.10, 0.10), rng.uniform(-0.08, 0.08), rng.uniform(-0.06, 0.06));
    std::vector<Vec3> base_points;  // right-arm convention
    for (size_t k = i; k < j; ++k) {
      u.hits.push_back(hits[k]);
      double L = 0;
      if (k > i) {
        const double gap = hits[k] - hits[k - 1];
        L = gap <= st.max_loop_s ? gap : std::clamp(st.stroke_time_s * 1.3, 0.3, st.max_loop_s);
      }
      u.loops.push_back(L);
      const double lift_time = k > i ? L : u.prep;
      const double lift = scale * st.amplitude * spk.amplitude_scale * rng.uniform(0.7, 1.3);
      // Each hit lands somewhere else in gesture space (the emotion's travel: across, up and
      // down, in and out), and the palm turns from one hit to the next: real speakers' hands
      // rarely beat twice at one place (docs/synthetic-corpus.md, "against real capture").
      const Vec3 jitter = st.travel * Vec3(rng.uniform(-1.3, 1.3), rng.uniform(-1, 1), rng.uniform(-0.6, 0.6));
      Vec3 point = (st.hold + unit_shift * std::min(1.5, amp_ratio) * spk.amplitude_scale +
                          jitter * spk.amplitude_scale)
                             .cwiseMax(kGestureSpaceLo)
                             .cwiseMin(kGestureSpaceHi);
      // The loop into this hit rises by its lift above the higher of its two points: capped so
      // that the hand stays below kHandTop, away from the face, where the folded arm's elbow
      // would have to swing around the torso.
      // The hand travels from the last hit's point to this one within the loop: at most
      // kTravelPerLoopSecond x the loop time, so that no travel is faster than about 1.6 m/s.
      if (k > i) {
        const Vec3 step = point - base_points.back();
        const double limit = kTravelPerLoopSecond * L;
        if (step.norm() > limit) point = base_points.back() + step * (limit / step.norm());
      }
      const double top = std::max(point.y(), k > i ? base_points.back().y() : point.y());
      u.lifts.push_back(std::min({lift, kLiftPerLoopSecond * lift_time, scale * std::max(0.0, kHandTop - top)}));
      base_points.push_back(point);
      u.palms.emplace_back(st.palm_swing * rng.uniform(-1, 1), 0.8 * st.palm_swing * rng.uniform(-1, 1));
      strokes.push_back({hits[k], both ? 0 : (dominant == 1 ? 1 : -1), hits[k]});
    }
    for (int a = 0; a < 2; ++a) {
      if (!both && a != dominant) continue;
      Unit ua = u;
      ua.points.clear();
      for (const Vec3& p : base_points) ua.points.push_back(scale * mirror_for(a == 0, p));
      if (a != dominant) {
        for (double& l : ua.lifts) l *= 0.8;
      }
      plans[a].units.push_back(ua);
    }
    clock_units.push_back(u);
    i = j;
  }

  // ---- slow signals: speaking indicator, breathing, noise, weight shifts ----
  std::vector<double> speaking(static_cast<size_t>(T), 0.0);
  for (int f = 0; f < T; ++f) {
    const double t = f / fps;
    for (const auto& [ps, pe] : in.phrases) {
      if (t >= ps && t <= pe) speaking[static_cast<size_t>(f)] = 1.0;
    }
  }
  {  // smooth with a 0.5 s moving average so transitions are gradual
    std::vector<double> sm(speaking.size(), 0.0);
    const int w = static_cast<int>(0.25 * fps);
    for (int f = 0; f < T; ++f) {
      double s = 0;
      int n = 0;
      for (int k = std::max(0, f - w); k <= std::min(T - 1, f + w); ++k, ++n) s += speaking[static_cast<size_t>(k)];
      sm[static_cast<size_t>(f)] = n ? s / n : 0;
    }
    speaking = sm;
  }
  // Voicing, ramping up over the 0.2 s before a phrase and down over its last 0.2 s: the
  // coupled motions (beat_phase) live in speech only, so the body's beats are where the
  // speech's are and it is quiet in the pauses (BC's audio beats are all in the phrases).
  std::vector<double> voiced(static_cast<size_t>(T), 0.0);
  for (int f = 0; f < T; ++f) {
    const double t = f / fps;
    for (const auto& [ps, pe] : in.phrases) {
      const double g = hit_warp((t - ps + 0.2) / 0.2) * hit_warp((pe - t) / 0.2);
      voiced[static_cast<size_t>(f)] = std::max(voiced[static_cast<size_t>(f)], g);
    }
  }
  const double breath_hz = (st.emotion == 3 ? 0.20 : (st.emotion == 2 || st.emotion == 6) ? 0.33 : 0.26) *
                           rng.uniform(0.9, 1.1);
  const double breath_phase = rng.uniform(0, 2 * kPi);
  SmoothNoise head_yaw(rng, 0.1, 0.4), head_pitch(rng, 0.1, 0.5), head_roll(rng, 0.05, 0.3),
      spine_yaw(rng, 0.05, 0.25), spine_pitch(rng, 0.05, 0.2), root_yaw(rng, 0.03, 0.15), spine_roll(rng, 0.05, 0.2),
      sway_x(rng, 0.04, 0.15), sway_z(rng, 0.03, 0.12), curl_noise(rng, 0.1, 0.4);
  struct Shift {
    double t, from, to;
  };
  std::vector<Shift> shifts;
  {
    double x = rng.uniform(-0.03, 0.03), t = rng.uniform(2.0, 6.0);
    double sign = x > 0 ? -1 : 1;
    while (t < duration) {
      const double to = sign * rng.uniform(0.015, 0.04);
      shifts.push_back({t, x, to});
      x = to;
      sign = -sign;
      t += rng.uniform(4.0, 10.0);
    }
    if (shifts.empty()) shifts.push_back({duration + 1, x, x});
  }
  const double shift_time = 1.2;
  auto weight_shift = [&](double t) {
    double x = shifts.front().from;
    for (const Shift& s : shifts) {
      if (t < s.t) break;
      x = s.from + (s.to - s.from) * min_jerk((t - s.t) / shift_time);
    }
    return x;
  };
  auto stroke_bump = [&](double t) {
    double b = 0;
    for (const Stroke& s : strokes) {
      const double d = (t - s.time_s) / 0.11;
      if (std::abs(d) < 4) b += std::exp(-d * d);
    }
    return b;
  };

  // Jaw from the audio amplitude, smoothed forward and backward (no lag).
  std::vector<double> jaw(static_cast<size_t>(T), 0.0);
  for (int f = 0; f < T && f < static_cast<int>(in.frame_amplitude.size()); ++f) {
    jaw[static_cast<size_t>(f)] = std::min(1.0, in.frame_amplitude[static_cast<size_t>(f)] / 0.3);
  }
  for (int pass = 0; pass < 2; ++pass) {
    double y = 0;
    for (int k = 0; k < T; ++k) {
      const size_t f = static_cast<size_t>(pass == 0 ? k : T - 1 - k);
      y += 0.45 * (jaw[f] - y);
      jaw[f] = y;
    }
  }

  // Standing height: soles on y = 0 in the stance pose.
  const double leg_len = (J.row(kLHip) - J.row(kLAnkle)).norm();
  double y0 = 0;
  {
    Eigen::VectorXd pose = Eigen::VectorXd::Zero(165);
    set_joint(pose, kLHip, rz(spk.stance));
    set_joint(pose, kRHip, rz(-spk.stance));
    set_joint(pose, kLAnkle, rz(-spk.stance));
    set_joint(pose, kRAnkle, rz(spk.stance));
    body::BodyState s;
    body::forward_kinematics(model, betas, pose, Vec3::Zero(), &s);
    y0 = -(std::min(s.joints(10, 1), s.joints(11, 1)) - kSoleRadius);
  }

  MotionOutput out;
  out.poses = motion::RowMatrixXd::Zero(T, 165);
  out.trans = motion::RowMatrixXd::Zero(T, 3);
  out.betas = betas;
  out.strokes = strokes;
  body::BodyState state;
  const double posture_pitch = st.spine_pitch + spk.lean;
  for (int f = 0; f < T; ++f) {
    const double t = f / fps;
    const double sp = speaking[static_cast<size_t>(f)];
    const double br = std::sin(2 * kPi * breath_hz * t + breath_phase) * (1.0 + 0.6 * (1 - sp));
    const double bump = stroke_bump(t);
    Eigen::VectorXd pose = Eigen::VectorXd::Zero(165);

    // Root and legs: a weight shift moves the pelvis sideways; both legs lean the other way
    // (a parallelogram) so the feet stay planted and flat.
    const double yaw = 0.025 * root_yaw(t);
    const Mat3 R0 = ry(yaw);
    set_joint(pose, kPelvis, R0);
    // The forward-back sway likewise: the legs lean back as the pelvis moves forward.
    const double dx = weight_shift(t) + 0.006 * sway_x(t), dz = 0.006 * sway_z(t);
    const double theta = std::asin(std::clamp(dz / leg_len, -0.3, 0.3));
    const double phi = std::asin(std::clamp(-dx / (leg_len * std::cos(theta)), -0.3, 0.3));
    for (int leg = 0; leg < 2; ++leg) {
      const double side = leg == 0 ? 1.0 : -1.0;
      const Mat3 G = rz(phi + side * spk.stance) * rx(theta);
      set_joint(pose, leg == 0 ? kLHip : kRHip, R0.transpose() * G);
      set_joint(pose, leg == 0 ? kLAnkle : kRAnkle, G.transpose());
    }
    out.trans(f, 0) = dx;
    out.trans(f, 1) = y0 - leg_len * (1 - std::cos(phi) * std::cos(theta));
    out.trans(f, 2) = dz;

    // Torso: emotion posture + personal lean + breathing + a small bounce on strokes, and the
    // sway coupled to the strokes: forward on every hit (pitch, at rest there) while swaying
    // sideways through it (roll, at kTrunkHitSpeed), so the chest, neck, head, collars and
    // shoulders slow down on the hit without stopping. The sideways amplitude is speed / rate
    // (continuous velocity from one interval to the next); the forward one is constant within
    // a unit and larger, so the hits stay the speed minima.
    BeatPhase bp = beat_phase(clock_units, t);
    bp.engagement *= voiced[static_cast<size_t>(f)];
    const double sway_b = std::min(kTrunkHitSpeed / bp.rate, 0.06);
    const double sway_a = std::min(1.7 * kTrunkHitSpeed / bp.unit_rate, 0.09);
    const double sway_pitch = bp.engagement * sway_a * std::cos(bp.phase);
    const double sway_roll = bp.engagement * std::min(sway_b, 0.7 * sway_a) * std::sin(bp.phase);
    const double pitch = posture_pitch - 0.012 * br + 0.015 * bump * amp_ratio + 0.04 * spine_pitch(t);
    // The posture wanders (leaning in, turning to one side) as a speaker's does: every joint
    // above the waist moves with it, the largest share of the real clip's diversity outside
    // the hands.
    const double tyaw = st.spine_yaw + 0.08 * spine_yaw(t) * (0.5 + sp);
    const double roll = st.spine_roll + 0.03 * spine_roll(t);
    const double w[3] = {0.35, 0.35, 0.30};
    // The sway bends low in the spine (spine1 most), so the spine2 joint above it moves too.
    const double sw[3] = {0.60, 0.25, 0.15};
    const int spine[3] = {kSpine1, kSpine2, kSpine3};
    for (int k = 0; k < 3; ++k) {
      set_joint(pose, spine[k], ypr(pitch * w[k] + sway_pitch * sw[k], tyaw * w[k], roll * w[k] + sway_roll * sw[k]));
    }
    const double hp = st.head_pitch + st.nod * bump + 0.04 * head_pitch(t) - 0.3 * posture_pitch * 0.5;
    const double hyaw = 0.10 * head_yaw(t) * (0.5 + sp) - 0.5 * st.spine_yaw;
    const double hroll = st.head_roll + spk.head_tilt + 0.02 * head_roll(t);
    set_joint(pose, kNeck, ypr(0.4 * hp, 0.4 * hyaw, 0.4 * hroll));
    set_joint(pose, kHead, ypr(0.6 * hp, 0.6 * hyaw, 0.6 * hroll));
    // Shoulders lift into every hit.
    const double raise = st.collar_raise + 0.015 * br + kShoulderLift * bp.engagement * (0.5 + 0.5 * std::cos(bp.phase));
    set_joint(pose, kLCollar, rz(raise));
    set_joint(pose, kRCollar, rz(-raise));
    pose(3 * kJaw) = 0.2 * jaw[static_cast<size_t>(f)];

    // Arms: FK of the torso, then IK to the targets in the chest frame.
    body::forward_kinematics(model, betas, pose, Vec3(out.trans.row(f).transpose()), &state);
    const Mat3& chest = state.global_rot[kSpine3];
    for (int a = 0; a < 2; ++a) {
      const ArmRig& r = rigs[a];
      double e = 0;
      Eigen::Vector2d palm;
      Vec3 offset = arm_target(plans[a], t, chest, R0, &e, &palm);
      // The hand sweeps sideways through every hit, with the torso's sway: it slows down on
      // the hit instead of stopping.
      if (bp.rate > 0) offset -= e * bp.engagement * (kHandHitSpeed / bp.rate) * std::sin(bp.phase) * Vec3(chest.col(0));
      {  // Never across the face: at most kHandInward toward the midline and kHandTop up (drift,
         // sweep and loops included), where the folded arm's elbow would swing over the torso.
        Vec3 c = chest.transpose() * offset;
        const double inward = -r.side * c.x();
        if (inward > scale * kHandInward) c.x() = -r.side * scale * kHandInward;
        c.y() = std::min(c.y(), scale * kHandTop);
        offset = chest * c;
      }
      const Vec3 shoulder = state.joints.row(r.shoulder).transpose();
      // Elbows point out, down and back: far from the arm's line (a hanging arm points down;
      // a pole along it would spin the upper arm) and away from the torso. The pole leans
      // down as much as out, so that a hand raised in front of the shoulder (a pole's
      // perpendicular there turns upward when the pole leans back) keeps its elbow down
      // instead of swinging it over the shoulder.
      const Vec3 pole = chest * Vec3(1.0 * r.side, -0.8, -0.5).normalized();
      const TorsoAxis torso{state.joints.row(kPelvis).transpose(), state.joints.row(kNeck).transpose()};
      solve_arm(r, state.global_rot[r.collar], shoulder, shoulder + offset, pole, torso, pose);
      const bool left = a == 0;
      const double flex_sign = left ? 1.0 : -1.0;  // extension: +z left, -z right
      const double ext = e * st.wrist_extension + (1 - e) * -0.12 + palm.y();
      set_joint(pose, r.wrist, rx(e * st.wrist_twist + palm.x()) * rz(flex_sign * ext));
      // Resting hands keep part of the emotion's hand shape (tense, fisted, open), so a clip
      // with few gestures still shows its emotion in the hands.
      const double rest_curl = 0.35 + 0.6 * (st.finger_curl - 0.35);
      const double curl = std::max(0.0, (1 - e) * rest_curl + e * st.finger_curl + 0.04 * curl_noise(t + a));
      set_hand(pose, left ? kLHand : kRHand, left, curl, e * st.finger_spread);
    }
    out.poses.row(f) = pose.transpose();
  }
  return out;
}

}  // namespace sh::synthetic
