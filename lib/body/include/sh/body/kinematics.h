// The one forward-kinematics code path, templated on the scalar: double for forward.h's FK,
// clip joint positions and skinning; Ceres' Jet for marker fitting (automatic derivatives of
// the same arithmetic, not a second copy of it).
//
// Arrays are flat and row-major: a rotation is 9 values, a point 3, joint j at [9j] / [3j].
// The pose is the 165-d SMPL-X axis-angle vector; the model's mean hand is added to the finger
// joints unless model.flat_hand_mean (the reference layer's pose_mean).
#pragma once

#include <cmath>

#include "sh/body/model.h"

namespace sh::body {

// Rodrigues from the half angle: R = I + (sin t / t) K + ((1 - cos t) / t^2) K^2 with K = [aa]x,
// sin t / t = sinc(t/2) cos(t/2) and (1 - cos t) / t^2 = sinc(t/2)^2 / 2. Near zero the ratios
// come from their series in t^2 alone, so no square root of 0 is taken (its derivative is
// infinite) and automatic derivatives stay exact at the rest pose.
template <typename T>
void axis_angle_rotation(const T* aa, T* R) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T t2 = aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2];
  T h, c;  // sinc(t/2), cos(t/2)
  if (t2 < T(4e-6)) {
    const T q = t2 / T(4.0);  // (t/2)^2
    h = T(1.0) - q / T(6.0) + q * q / T(120.0);
    c = T(1.0) - q / T(2.0) + q * q / T(24.0);
  } else {
    const T half = T(0.5) * sqrt(t2);
    h = sin(half) / half;
    c = cos(half);
  }
  const T a = h * c;
  const T b = T(0.5) * h * h;
  const T d = T(1.0) - b * t2;
  R[0] = b * aa[0] * aa[0] + d;
  R[1] = b * aa[0] * aa[1] - a * aa[2];
  R[2] = b * aa[0] * aa[2] + a * aa[1];
  R[3] = b * aa[1] * aa[0] + a * aa[2];
  R[4] = b * aa[1] * aa[1] + d;
  R[5] = b * aa[1] * aa[2] - a * aa[0];
  R[6] = b * aa[2] * aa[0] - a * aa[1];
  R[7] = b * aa[2] * aa[1] + a * aa[0];
  R[8] = b * aa[2] * aa[2] + d;
}

// out = A (3x3) x (3), and out = A B for 3x3 matrices; out must not alias the inputs.
template <typename T>
void mat3_vec(const T* A, const T* x, T* out) {
  for (int r = 0; r < 3; ++r) out[r] = A[3 * r] * x[0] + A[3 * r + 1] * x[1] + A[3 * r + 2] * x[2];
}
template <typename T>
void mat3_mul(const T* A, const T* B, T* out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
  }
}

// Axis-angle of joint j as the model applies it (the mean hand added unless flat_hand_mean).
template <typename T>
void model_axis_angle(const BodyModel& model, const T* pose, int j, T* aa) {
  constexpr int kLeftHandBegin = 25, kRightHandBegin = 40, kHandJoints = 15;
  for (int c = 0; c < 3; ++c) aa[c] = pose[3 * j + c];
  if (model.flat_hand_mean) return;
  if (j >= kLeftHandBegin && j < kLeftHandBegin + kHandJoints) {
    for (int c = 0; c < 3; ++c) aa[c] += T(model.hands_mean_left(3 * (j - kLeftHandBegin) + c));
  } else if (j >= kRightHandBegin && j < kRightHandBegin + kHandJoints) {
    for (int c = 0; c < 3; ++c) aa[c] += T(model.hands_mean_right(3 * (j - kRightHandBegin) + c));
  }
}

// Posed frames of joints 0..n-1 (parents precede children in SMPL-X order, so any prefix is a
// tree: n = 22 is the body without jaw, eyes and fingers). rest: shaped rest joints (3 per
// joint, at least n). Writes global rotations rot (9 per joint) and positions pos (3 per joint,
// without the root translation); local (9 per joint) if non-null.
//
// Each joint keeps a_j = pos_j - Rg_j J_j, the translation of its rest-removed transform
// G_j [I | -J_j]; the posed joint is Rg_parent J_j + a_parent, which is G_parent [R_j | J_j -
// J_parent] rearranged so that in the rest pose every a_j is exactly 0 and every joint comes
// back bit for bit.
template <typename T>
void pose_joint_frames(const BodyModel& model, const T* rest, const T* pose, int n, T* rot, T* pos,
                       T* local = nullptr) {
  T a[3 * motion::kNumJoints];
  for (int j = 0; j < n; ++j) {
    T aa[3], R[9];
    model_axis_angle(model, pose, j, aa);
    axis_angle_rotation(aa, R);
    if (local) {
      for (int k = 0; k < 9; ++k) local[9 * j + k] = R[k];
    }
    const T* Jj = rest + 3 * j;
    const int p = model.parents[static_cast<size_t>(j)];
    T* Rg = rot + 9 * j;
    T* x = pos + 3 * j;
    if (p < 0) {
      for (int k = 0; k < 9; ++k) Rg[k] = R[k];
      for (int c = 0; c < 3; ++c) x[c] = Jj[c];
    } else {
      mat3_mul(rot + 9 * p, R, Rg);
      mat3_vec(rot + 9 * p, Jj, x);
      for (int c = 0; c < 3; ++c) x[c] += a[3 * p + c];
    }
    T RJ[3];
    mat3_vec(Rg, Jj, RJ);
    for (int c = 0; c < 3; ++c) a[3 * j + c] = x[c] - RJ[c];
  }
}

}  // namespace sh::body
