// FK / Jacobians / integrate / CoM of the built-in model on their own (no shared data): the
// Jacobians equal central differences of FK along integrate(), the all-body pass equals the
// per-body one, nothing allocates after make_data, and bad sizes are refused.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include <Eigen/Geometry>

#include "robot_test_util.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

// Counting allocations while `g_counting` is set (this test binary only).
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace sh::robot {
namespace {

using testing::Config;

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

// FK after moving cfg along qvel for dt (integrate), returning data.
void fk_moved(const RobotModel& m, const Config& cfg, const Eigen::VectorXd& qvel, double dt,
              RobotData* d) {
  Eigen::Vector3d p = cfg.base_pos;
  Quat q = cfg.base_quat;
  Eigen::VectorXd qj = cfg.q;
  integrate(m, qvel, dt, &p, &q, &qj);
  forward_kinematics(m, p, q, qj, d);
}

TEST(robot_kinematics, JacobiansEqualCentralDifferencesOfForwardKinematics) {
  const RobotModel& m = g1_model();
  std::mt19937 rng(7);
  RobotData d = make_data(m), dp = make_data(m), dm = make_data(m);
  Eigen::MatrixXd J(6, m.nv()), Jpt(6, m.nv()), Js(6, m.nv());
  const double h = 1e-5;
  const Eigen::Vector3d offset(0.03, -0.05, 0.1);
  double err = 0;
  for (int it = 0; it < 20; ++it) {
    const Config cfg = testing::random_config(m, &rng);
    forward_kinematics(m, cfg.base_pos, cfg.base_quat, cfg.q, &d);
    for (int k = 0; k < m.nv(); ++k) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(m.nv());
      e[k] = 1.0;
      fk_moved(m, cfg, e, h, &dp);
      fk_moved(m, cfg, e, -h, &dm);
      for (int b = 0; b < m.nbody(); ++b) {
        body_jacobian(m, d, b, J);
        const Eigen::Vector3d v = (dp.xpos[b] - dm.xpos[b]) / (2 * h);
        const Eigen::Vector3d w = rotation_log(dp.xmat[b] * dm.xmat[b].transpose()) / (2 * h);
        const double ev = (J.col(k).head<3>() - v).cwiseAbs().maxCoeff();
        const double ew = (J.col(k).tail<3>() - w).cwiseAbs().maxCoeff();
        if (std::max(ev, ew) > 1e-6 && err <= 1e-6) {
          std::printf("first mismatch: body %d column %d: v %g w %g\n", b, k, ev, ew);
        }
        err = std::max(err, std::max(ev, ew));
        frame_jacobian(m, d, b, offset, Jpt);
        const Eigen::Vector3d vp = ((dp.xpos[b] + dp.xmat[b] * offset) -
                                    (dm.xpos[b] + dm.xmat[b] * offset)) / (2 * h);
        err = std::max(err, (Jpt.col(k).head<3>() - vp).cwiseAbs().maxCoeff());
      }
      for (int s = 0; s < static_cast<int>(m.sites.size()); ++s) {
        site_jacobian(m, d, s, Js);
        const Eigen::Vector3d v = (dp.site_xpos[s] - dm.site_xpos[s]) / (2 * h);
        err = std::max(err, (Js.col(k).head<3>() - v).cwiseAbs().maxCoeff());
      }
    }
  }
  std::printf("max |J - central difference| = %.3g\n", err);
  EXPECT_LT(err, 1e-7);
}

TEST(robot_kinematics, AllBodyPassEqualsPerBodyAndPointJacobians) {
  const RobotModel& m = g1_model();
  std::mt19937 rng(8);
  RobotData d = make_data(m);
  Eigen::MatrixXd J(6, m.nv()), Jp(3, m.nv()), Jr(3, m.nv());
  for (int it = 0; it < 50; ++it) {
    const Config cfg = testing::random_config(m, &rng);
    forward_kinematics(m, cfg.base_pos, cfg.base_quat, cfg.q, &d);
    body_jacobians(m, &d);
    for (int b = 0; b < m.nbody(); ++b) {
      body_jacobian(m, d, b, J);
      EXPECT_LT((J - Eigen::MatrixXd(d.body_jac[b])).cwiseAbs().maxCoeff(), 1e-13);
      jacobian(m, d, b, d.xpos[b], Jp, Jr);
      EXPECT_LT((J.topRows(3) - Jp).cwiseAbs().maxCoeff(), 1e-15);
      EXPECT_LT((J.bottomRows(3) - Jr).cwiseAbs().maxCoeff(), 1e-15);
      // Columns of joints that do not move body b are zero.
      for (int j = 0; j < m.nq(); ++j) {
        bool ancestor = false;
        for (int a = b; a >= 0; a = m.bodies[a].parent) ancestor |= m.bodies[a].joint == j;
        if (!ancestor) {
          EXPECT_EQ(J.col(6 + j).norm(), 0.0);
        }
      }
    }
  }
  // Blocks of a bigger matrix are accepted (Eigen::Ref).
  Eigen::MatrixXd big = Eigen::MatrixXd::Constant(12, m.nv(), 7.0);
  body_jacobian(m, d, 5, big.middleRows(3, 6));
  body_jacobian(m, d, 5, J);
  EXPECT_EQ(big.middleRows(3, 6), J);
  EXPECT_EQ(big.topRows(3), Eigen::MatrixXd::Constant(3, m.nv(), 7.0));
}

TEST(robot_kinematics, NothingAllocatesAfterMakeData) {
  const RobotModel& m = g1_model();
  std::mt19937 rng(9);
  const Config cfg = testing::random_config(m, &rng);
  Eigen::VectorXd qpos(7 + m.nq());
  qpos << cfg.base_pos, cfg.base_quat, cfg.q;
  RobotData d = make_data(m);
  Eigen::MatrixXd J(6, m.nv()), Jp(3, m.nv()), Jr(3, m.nv());
  Eigen::VectorXd qvel = Eigen::VectorXd::Ones(m.nv()), q = cfg.q;
  Eigen::Vector3d bp = cfg.base_pos;
  Quat bq = cfg.base_quat;
  Eigen::Vector3d com;
  g_allocations = 0;
  g_counting = true;
  forward_kinematics(m, cfg.base_pos, cfg.base_quat, cfg.q, &d);
  forward_kinematics(m, qpos, &d);
  body_jacobians(m, &d);
  body_jacobian(m, d, 10, J);
  frame_jacobian(m, d, 10, Eigen::Vector3d(0.1, 0, 0), J);
  site_jacobian(m, d, 1, J);
  jacobian(m, d, 20, Eigen::Vector3d(1, 2, 3), Jp, Jr);
  integrate(m, qvel, 0.01, &bp, &bq, &q);
  com = center_of_mass(m, d);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(com.allFinite());
}

TEST(robot_kinematics, QposOverloadAndQuaternionNormalisation) {
  const RobotModel& m = g1_model();
  std::mt19937 rng(10);
  const Config cfg = testing::random_config(m, &rng);
  RobotData a = make_data(m), b = make_data(m);
  forward_kinematics(m, cfg.base_pos, cfg.base_quat, cfg.q, &a);
  Eigen::VectorXd qpos(7 + m.nq());
  qpos << cfg.base_pos, 3.0 * cfg.base_quat, cfg.q;  // not unit: normalised as MuJoCo does
  forward_kinematics(m, qpos, &b);
  for (int i = 0; i < m.nbody(); ++i) {
    EXPECT_LT((a.xpos[i] - b.xpos[i]).norm(), 1e-14);
    EXPECT_LT((a.xmat[i] - b.xmat[i]).norm(), 1e-14);
    EXPECT_NEAR(b.xquat[i].norm(), 1.0, 1e-14);
    // xquat and xmat agree.
    const Eigen::Quaterniond q(b.xquat[i][0], b.xquat[i][1], b.xquat[i][2], b.xquat[i][3]);
    EXPECT_LT((q.toRotationMatrix() - b.xmat[i]).norm(), 1e-14);
  }
  EXPECT_EQ(a.xpos[0], cfg.base_pos);
  // A zero quaternion is the identity (mju_normalize4).
  forward_kinematics(m, Eigen::Vector3d::Zero(), Quat::Zero(), cfg.q, &b);
  EXPECT_EQ(b.xmat[0], Eigen::Matrix3d::Identity());
}

TEST(robot_kinematics, IntegrateMovesAlongTheVelocity) {
  const RobotModel& m = g1_model();
  Eigen::Vector3d p(1, 2, 3);
  Quat q(1, 0, 0, 0);
  Eigen::VectorXd qj = Eigen::VectorXd::Zero(m.nq());
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v.head<3>() << 0.5, 0, -1;
  v[5] = M_PI;  // yaw rate in the base frame
  v[6 + 3] = 2.0;
  integrate(m, v, 0.5, &p, &q, &qj);
  EXPECT_LT((p - Eigen::Vector3d(1.25, 2, 2.5)).norm(), 1e-15);
  EXPECT_LT((q - Quat(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4))).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(qj[3], 1.0);
  // The angular velocity is in the base frame: after the yaw of 90 deg, a roll rate about the
  // base x turns about world y.
  Eigen::VectorXd r = Eigen::VectorXd::Zero(m.nv());
  r[3] = 1.0;
  integrate(m, r, 0.1, &p, &q, &qj);
  const Eigen::Quaterniond qe(q[0], q[1], q[2], q[3]);
  const Eigen::Quaterniond want = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())) *
                                  Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(std::abs(std::abs(qe.dot(want)) - 1.0), 1e-14);
  EXPECT_THROW(integrate(m, Eigen::VectorXd::Zero(m.nq()), 0.1, &p, &q, &qj), std::invalid_argument);
}

TEST(robot_kinematics, CenterOfMass) {
  const RobotModel& m = g1_model();
  RobotData d = make_data(m);
  forward_kinematics(m, m.base_pos0, m.base_quat0, Eigen::VectorXd::Zero(29), &d);
  const Eigen::Vector3d c = center_of_mass(m, d);
  // Standing: the CoM is over the feet, near the pelvis height, and symmetric in y.
  EXPECT_NEAR(c.y(), 0.0, 2e-3);
  EXPECT_GT(c.z(), 0.6);
  EXPECT_LT(c.z(), 0.9);
  EXPECT_LT(std::abs(c.x()), 0.05);
  // Moving the base moves the CoM rigidly.
  const Eigen::Vector3d shift(0.3, -1, 2);
  forward_kinematics(m, m.base_pos0 + shift, m.base_quat0, Eigen::VectorXd::Zero(29), &d);
  EXPECT_LT((center_of_mass(m, d) - c - shift).norm(), 1e-14);
  RobotModel massless = m;
  for (Body& b : massless.bodies) b.mass = 0;
  EXPECT_THROW(center_of_mass(massless, d), std::invalid_argument);
}

TEST(robot_kinematics, BadSizesAreRefused) {
  const RobotModel& m = g1_model();
  RobotData d = make_data(m);
  EXPECT_THROW(forward_kinematics(m, Eigen::Vector3d::Zero(), Quat(1, 0, 0, 0),
                                  Eigen::VectorXd::Zero(28), &d),
               std::invalid_argument);
  EXPECT_THROW(forward_kinematics(m, Eigen::VectorXd::Zero(35), &d), std::invalid_argument);
  forward_kinematics(m, Eigen::Vector3d::Zero(), Quat(1, 0, 0, 0), Eigen::VectorXd::Zero(29), &d);
  Eigen::MatrixXd bad(6, 34), J(6, 35), Jp(3, 35);
  EXPECT_THROW(body_jacobian(m, d, 0, bad), std::invalid_argument);
  EXPECT_THROW(body_jacobian(m, d, 32, J), std::invalid_argument);
  EXPECT_THROW(body_jacobian(m, d, -1, J), std::invalid_argument);
  EXPECT_THROW(site_jacobian(m, d, 2, J), std::invalid_argument);
  EXPECT_THROW(jacobian(m, d, 0, Eigen::Vector3d::Zero(), J, Jp), std::invalid_argument);
  RobotModel other = m;
  other.bodies.pop_back();
  EXPECT_THROW(forward_kinematics(other, Eigen::Vector3d::Zero(), Quat(1, 0, 0, 0),
                                  Eigen::VectorXd::Zero(29), &d),
               std::invalid_argument);
}

}  // namespace
}  // namespace sh::robot
