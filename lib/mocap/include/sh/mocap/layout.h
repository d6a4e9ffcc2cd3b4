// Marker layouts: which body joint each marker rides on and where it sits.
//
// A layout is written body-independently: a marker rides rigidly on `joint` and sits at the
// rest position of joint `at` (default: `joint` itself) plus `offset` (metres, SMPL-X rest
// frame: Y up, +Z forward, +X the body's left). With the user's SMPL-X model a marker may name a
// `vertex` instead: it then rides on the vertex's heaviest-weighted joint at the vertex's rest
// position pushed `skin_distance` out along the vertex normal (rigid attachment, not MoSh's full
// skinning of the latent marker). resolve_layout turns either form into per-marker offsets from
// the joint for one body and shape; that is all fitting needs.
//
// File form (YAML or JSON):
//   name: my-suit
//   skin_distance: 0.0095
//   markers:
//     - {name: LElbowOut, joint: left_shoulder, at: left_elbow, offset: [0.045, 0, 0]}
//     - {name: C7, vertex: 3832}
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/body/model.h"

namespace sh::mocap {

struct MarkerSpec {
  std::string name;
  int joint = -1;  // SMPL-X joint index the marker rides on (-1: from the vertex)
  int at = -1;     // joint whose rest position the offset starts from (-1: `joint`)
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  int vertex = -1;  // SMPL-X vertex id, used when the body has a mesh
};

struct MarkerLayout {
  std::string name;
  double skin_distance = 0.0095;  // MoSh++'s distance_from_skin for ball markers
  std::vector<MarkerSpec> markers;

  int size() const { return static_cast<int>(markers.size()); }
  int find(const std::string& marker_name) const;  // -1 if absent
};

// "motive-baseline" (39 markers, Motive's Baseline + toe labels), "motive-baseline-fingers"
// (the same plus five fingertip markers per hand), "mosh" (the 67-marker SOMA/MoSh test
// layout's names), "opensim-gait" (44: OpenSim's walking gait set, Plug-in-Gait trunk and pelvis
// with thigh and shank clusters and joint centres). Throws std::invalid_argument for another name.
MarkerLayout builtin_layout(const std::string& name);
std::vector<std::string> builtin_layout_names();

// A built-in name or a YAML/JSON file; sh::Error names the file and the marker at fault.
MarkerLayout load_layout(const std::string& name_or_path);
void write_layout(const std::filesystem::path& path, const MarkerLayout& layout);  // atomic YAML

// A layout resolved for one body and shape: each marker's joint and its offset from that
// joint in the rest pose (the joint frames of SMPL-X are world-aligned at rest, so this is
// also the offset in the joint's own frame).
struct ResolvedLayout {
  std::vector<std::string> names;
  std::vector<int> joint;
  std::vector<Eigen::Vector3d> offset;  // from the joint, for the betas it was resolved with
  // The same offset in the shape-independent form that stage one fits: offset(betas) =
  // J_at(betas) + local - J_joint(betas).
  std::vector<int> at;
  std::vector<Eigen::Vector3d> local;

  int size() const { return static_cast<int>(names.size()); }
};
// Throws sh::Error (layout name as the path) for a vertex marker on a body without a mesh or a
// vertex id out of range.
ResolvedLayout resolve_layout(const MarkerLayout& layout, const body::BodyModel& model,
                              const Eigen::VectorXd& betas = {});

// Marker positions for poses (T x 165) and translations (T x 3): T x 3M, the synthesis that
// the tests and residual reports use. The same forward kinematics as fitting.
motion::RowMatrixXd marker_positions(const body::BodyModel& model, const Eigen::VectorXd& betas,
                                     const ResolvedLayout& layout, const motion::RowMatrixXd& poses,
                                     const motion::RowMatrixXd& trans);

}  // namespace sh::mocap
