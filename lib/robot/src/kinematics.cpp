// Forward kinematics and world-aligned Jacobians, computed as MuJoCo does (mj_kinematics,
// mj_jac): each hinge turns its body about the world axis R_parent * axis through the anchor,
// and a Jacobian column of a hinge is [axis x (point - anchor); axis]. The free base's
// rotational columns are the base frame's axes, so qvel[3:6] is the angular velocity in the
// base frame, as in MuJoCo. Nothing here allocates once RobotData is sized by make_data.
#include "sh/robot/kinematics.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace sh::robot {
namespace {

Eigen::Quaterniond to_eigen(const Quat& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]); }
Quat from_eigen(const Eigen::Quaterniond& q) { return Quat(q.w(), q.x(), q.y(), q.z()); }

// MuJoCo's mju_normalize4: a (near) zero quaternion becomes the identity.
Eigen::Quaterniond normalized_or_identity(const Quat& q) {
  const double n = q.norm();
  if (!(n > 1e-15)) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n);
}

void require_jac(const RobotModel& model, Eigen::Index rows, Eigen::Index cols, int want_rows,
                 const char* what) {
  if (rows != want_rows || cols != model.nv()) {
    throw std::invalid_argument(std::string(what) + ": expected a " + std::to_string(want_rows) +
                                " x " + std::to_string(model.nv()) + " matrix, got " +
                                std::to_string(rows) + " x " + std::to_string(cols));
  }
}

void require_body(const RobotModel& model, int body, const char* what) {
  if (body < 0 || body >= model.nbody()) {
    throw std::invalid_argument(std::string(what) + ": body index " + std::to_string(body) +
                                " out of range [0, " + std::to_string(model.nbody()) + ")");
  }
}

// Shared by all the Jacobians: walks from `body` to the root, calling put(column, linear,
// angular) for the columns that move the point; the caller has zeroed the rest.
template <typename Put>
void walk_chain(const RobotModel& model, const RobotData& data, int body,
                const Eigen::Vector3d& point, Put&& put) {
  for (int b = body; b >= 0; b = model.bodies[b].parent) {
    const int j = model.bodies[b].joint;
    if (model.bodies[b].parent < 0) {
      const Eigen::Matrix3d& Rb = data.xmat[b];
      const Eigen::Vector3d d = point - data.xpos[b];
      for (int k = 0; k < 3; ++k) {
        put(k, Eigen::Vector3d::Unit(k), Eigen::Vector3d::Zero());
        put(3 + k, Rb.col(k).cross(d), Rb.col(k));
      }
    } else if (j >= 0) {
      const Eigen::Vector3d& axis = data.xaxis[j];
      put(6 + j, axis.cross(point - data.xanchor[j]), axis);
    }
  }
}

// 6 x nv [jacp; jacr] of a point moving with `body`.
template <typename M>
void jacobian6_into(const RobotModel& model, const RobotData& data, int body,
                    const Eigen::Vector3d& point, M& J) {
  J.setZero();
  walk_chain(model, data, body, point,
             [&J](int c, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
               J.col(c).template head<3>() = lin;
               J.col(c).template tail<3>() = ang;
             });
}

// A contiguous 6-row output (the common case) is written through a fixed-row map, which Eigen
// vectorises; a strided block goes the generic way.
void jacobian6(const RobotModel& model, const RobotData& data, int body,
               const Eigen::Vector3d& point, Eigen::Ref<Eigen::MatrixXd> J) {
  if (J.outerStride() == 6) {
    Eigen::Map<Matrix6Xd> M(J.data(), 6, J.cols());
    jacobian6_into(model, data, body, point, M);
  } else {
    jacobian6_into(model, data, body, point, J);
  }
}

}  // namespace

RobotData make_data(const RobotModel& model) {
  RobotData d;
  const size_t nb = model.bodies.size();
  d.xpos.assign(nb, Eigen::Vector3d::Zero());
  d.xquat.assign(nb, Quat(1, 0, 0, 0));
  d.xmat.assign(nb, Eigen::Matrix3d::Identity());
  d.xaxis.assign(model.joints.size(), Eigen::Vector3d::UnitZ());
  d.xanchor.assign(model.joints.size(), Eigen::Vector3d::Zero());
  d.site_xpos.assign(model.sites.size(), Eigen::Vector3d::Zero());
  d.site_xmat.assign(model.sites.size(), Eigen::Matrix3d::Identity());
  d.body_jac.assign(nb, Matrix6Xd::Zero(6, model.nv()));
  return d;
}

void forward_kinematics(const RobotModel& model, const Eigen::Vector3d& base_pos,
                        const Quat& base_quat, const Eigen::Ref<const Eigen::VectorXd>& q,
                        RobotData* data) {
  if (q.size() != model.nq()) {
    throw std::invalid_argument("forward_kinematics: expected " + std::to_string(model.nq()) +
                                " joint angles, got " + std::to_string(q.size()));
  }
  if (static_cast<int>(data->xpos.size()) != model.nbody() ||
      static_cast<int>(data->xaxis.size()) != model.nq() ||
      data->site_xpos.size() != model.sites.size()) {
    throw std::invalid_argument("forward_kinematics: RobotData was not made for this model");
  }
  RobotData& d = *data;
  for (int i = 0; i < model.nbody(); ++i) {
    const Body& b = model.bodies[i];
    Eigen::Vector3d pos;
    Eigen::Quaterniond rot;
    if (b.parent < 0) {
      pos = base_pos;
      rot = normalized_or_identity(base_quat);
    } else {
      pos = d.xpos[b.parent] + d.xmat[b.parent] * b.pos;
      rot = to_eigen(d.xquat[b.parent]) * to_eigen(b.quat);
    }
    if (b.joint >= 0 && b.parent >= 0) {
      const Joint& jt = model.joints[b.joint];
      const double half = 0.5 * q[b.joint];
      const double s = std::sin(half);
      const Eigen::Quaterniond turn(std::cos(half), s * jt.axis.x(), s * jt.axis.y(),
                                    s * jt.axis.z());
      if (jt.anchor.isZero(0.0)) {  // the usual case: the hinge at the body origin
        rot = rot * turn;
        rot.normalize();
        d.xmat[i] = rot.toRotationMatrix();
        d.xanchor[b.joint] = pos;
        d.xaxis[b.joint] = d.xmat[i] * jt.axis;  // the turn leaves its own axis in place
      } else {
        rot.normalize();
        const Eigen::Matrix3d R0 = rot.toRotationMatrix();
        const Eigen::Vector3d anchor = pos + R0 * jt.anchor;
        d.xanchor[b.joint] = anchor;
        d.xaxis[b.joint] = R0 * jt.axis;
        rot = rot * turn;
        rot.normalize();
        d.xmat[i] = rot.toRotationMatrix();
        pos = anchor - d.xmat[i] * jt.anchor;
      }
    } else {
      rot.normalize();
      d.xmat[i] = rot.toRotationMatrix();
    }
    d.xpos[i] = pos;
    d.xquat[i] = from_eigen(rot);
  }
  for (size_t s = 0; s < model.sites.size(); ++s) {
    const Site& site = model.sites[s];
    d.site_xpos[s] = d.xpos[site.body] + d.xmat[site.body] * site.pos;
    d.site_xmat[s] = d.xmat[site.body] * to_eigen(site.quat).normalized().toRotationMatrix();
  }
}

void forward_kinematics(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& qpos,
                        RobotData* data) {
  if (qpos.size() != 7 + model.nq()) {
    throw std::invalid_argument("forward_kinematics: expected qpos of " +
                                std::to_string(7 + model.nq()) + " values, got " +
                                std::to_string(qpos.size()));
  }
  forward_kinematics(model, Eigen::Vector3d(qpos.head<3>()), Quat(qpos.segment<4>(3)),
                     qpos.tail(model.nq()), data);
}

void jacobian(const RobotModel& model, const RobotData& data, int body,
              const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacp,
              Eigen::Ref<Eigen::MatrixXd> jacr) {
  require_body(model, body, "jacobian");
  require_jac(model, jacp.rows(), jacp.cols(), 3, "jacobian (jacp)");
  require_jac(model, jacr.rows(), jacr.cols(), 3, "jacobian (jacr)");
  jacp.setZero();
  jacr.setZero();
  walk_chain(model, data, body, point_world,
             [&](int c, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
               jacp.col(c) = lin;
               jacr.col(c) = ang;
             });
}

void body_jacobian(const RobotModel& model, const RobotData& data, int body,
                   Eigen::Ref<Eigen::MatrixXd> J) {
  require_body(model, body, "body_jacobian");
  require_jac(model, J.rows(), J.cols(), 6, "body_jacobian");
  jacobian6(model, data, body, data.xpos[body], J);
}

void frame_jacobian(const RobotModel& model, const RobotData& data, int body,
                    const Eigen::Vector3d& offset_in_body, Eigen::Ref<Eigen::MatrixXd> J) {
  require_body(model, body, "frame_jacobian");
  require_jac(model, J.rows(), J.cols(), 6, "frame_jacobian");
  jacobian6(model, data, body, data.xpos[body] + data.xmat[body] * offset_in_body, J);
}

void site_jacobian(const RobotModel& model, const RobotData& data, int site,
                   Eigen::Ref<Eigen::MatrixXd> J) {
  if (site < 0 || site >= static_cast<int>(model.sites.size())) {
    throw std::invalid_argument("site_jacobian: site index " + std::to_string(site) +
                                " out of range [0, " + std::to_string(model.sites.size()) + ")");
  }
  require_jac(model, J.rows(), J.cols(), 6, "site_jacobian");
  jacobian6(model, data, model.sites[site].body, data.site_xpos[site], J);
}

void body_jacobians(const RobotModel& model, RobotData* data) {
  RobotData& d = *data;
  const int nv = model.nv();
  if (static_cast<int>(d.body_jac.size()) != model.nbody()) {
    throw std::invalid_argument("body_jacobians: RobotData was not made for this model");
  }
  for (int i = 0; i < model.nbody(); ++i) {
    Matrix6Xd& J = d.body_jac[i];
    if (J.cols() != nv) throw std::invalid_argument("body_jacobians: RobotData has wrong size");
    // Per body only its chain's columns (depth <= 9 of 35) are non-zero.
    jacobian6_into(model, d, i, d.xpos[i], J);
  }
}

void integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& qvel, double dt,
               Eigen::Vector3d* base_pos, Quat* base_quat, Eigen::VectorXd* q) {
  if (qvel.size() != model.nv() || q->size() != model.nq()) {
    throw std::invalid_argument("integrate: expected qvel of " + std::to_string(model.nv()) +
                                " and q of " + std::to_string(model.nq()) + " values, got " +
                                std::to_string(qvel.size()) + " and " +
                                std::to_string(q->size()));
  }
  *base_pos += qvel.head<3>() * dt;
  const Eigen::Vector3d w = qvel.segment<3>(3);
  const double angle = w.norm() * dt;
  Eigen::Quaterniond rot = normalized_or_identity(*base_quat);
  if (angle != 0.0) rot = rot * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized()));
  rot.normalize();
  *base_quat = from_eigen(rot);
  *q += qvel.tail(model.nq()) * dt;
}

Eigen::Vector3d center_of_mass(const RobotModel& model, const RobotData& data) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (int i = 0; i < model.nbody(); ++i) {
    const Body& b = model.bodies[i];
    sum += b.mass * (data.xpos[i] + data.xmat[i] * b.com);
    mass += b.mass;
  }
  if (!(mass > 0.0)) throw std::invalid_argument("center_of_mass: the model has no mass");
  return sum / mass;
}

}  // namespace sh::robot
