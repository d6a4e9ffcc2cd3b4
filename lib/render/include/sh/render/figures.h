// The two figures as draw items: the human (skinned mesh of the stand-in or the user's SMPL-X,
// or a capsule skeleton) and the robot (its STL / OBJ visual meshes through assimp, or capsules,
// boxes and spheres from its collision geometry).
//
// A figure is read-only after it is made and is shared by many frames; what changes per frame
// (the skinned mesh, FK results) lives in the *State structs the caller owns, as BodyModel /
// BodyState and RobotModel / RobotData do.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/render/scene.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"

namespace sh::render {

// Robot frame (Z up, X forward, Y left) -> render frame (Y up, facing +Z, +X left):
// render x = robot y, render y = robot z, render z = robot x.
Eigen::Matrix3d robot_to_render();

enum class HumanStyle { kMesh, kSkeleton };
// "mesh" or "skeleton"; throws std::invalid_argument otherwise.
HumanStyle parse_human_style(const std::string& name);

struct HumanFigure {
  const body::BodyModel* model = nullptr;  // not owned; must outlive the figure
  HumanStyle style = HumanStyle::kMesh;
  Material skin{Vec3f(0.80f, 0.62f, 0.50f), 0.15f, 24.0f};
  Material bones{Vec3f(0.36f, 0.52f, 0.78f), 0.3f, 32.0f};
  Material joints{Vec3f(0.92f, 0.92f, 0.92f), 0.3f, 32.0f};
  float bone_radius = 0.022f;  // skeleton style
  // The mesh's faces (uint32) once, so skinning a frame only rewrites vertices.
  std::vector<uint32_t> indices;
};

// kMesh needs a model with a mesh (the stand-in has one; an SMPL-X npz has one): a model
// without one is drawn as a skeleton.
HumanFigure make_human_figure(const body::BodyModel& model, HumanStyle style = HumanStyle::kMesh);

// Per-figure working state: FK/skinning results and the mesh rewritten every frame.
struct HumanState {
  body::BodyState body;
  std::shared_ptr<Mesh> mesh;
};

// One human pose (SMPL-X order, 165 axis-angle values, root translation in metres) added to
// the scene; `place` maps the body's world (Y up) into the render world (a side-by-side slot).
void add_human(const HumanFigure& figure, const Eigen::VectorXd& betas, const Eigen::VectorXd& expressions,
               const Eigen::VectorXd& pose, const Eigen::Vector3d& trans, const Eigen::Affine3d& place,
               HumanState* state, Scene* scene);

struct RobotPart {
  int body = 0;
  std::shared_ptr<const Mesh> mesh;
  Eigen::Affine3d local = Eigen::Affine3d::Identity();  // mesh -> body frame (scale included)
  Material material;
};

struct RobotFigure {
  const robot::RobotModel* model = nullptr;  // not owned
  std::vector<RobotPart> parts;
  bool meshes = false;  // true: visual meshes; false: collision primitives
  int triangles = 0;    // over all parts
  std::string source;   // "meshes from <folder>" or "collision geometry"
};

// Visual meshes when every visual's file is found (as given for a loaded MJCF / URDF; for the
// built-in model relative to `mesh_dir` or the model's mesh_dir), collision primitives otherwise.
// A mesh file that exists but does not load is an sh::Error naming it.
// The G1's CAD meshes have 393k triangles, far more than a 720p frame shows and the main cost
// of drawing them on the CPU: they are simplified by vertex clustering on a grid of
// `mesh_cell_m` (0: as loaded), which keeps the outline to about a pixel at 1280 x 720.
RobotFigure make_robot_figure(const robot::RobotModel& model, const std::filesystem::path& mesh_dir = {},
                              double mesh_cell_m = 0.004);

// Vertex clustering: vertices in one grid cell whose normals face the same way (one of six
// axis directions) merge into their mean; triangles that collapse are dropped.
Mesh simplify_mesh(const Mesh& mesh, double cell_m);

// The robot at a base pose (robot world: Z up) and joint angles (hardware order), FK into
// `data` (made with robot::make_data), parts added to the scene through `place` after
// robot_to_render().
void add_robot(const RobotFigure& figure, const Eigen::Vector3d& base_pos, const robot::Quat& base_quat,
               const Eigen::VectorXd& q, const Eigen::Affine3d& place, robot::RobotData* data, Scene* scene);

}  // namespace sh::render
