// Human and robot figures as draw items (figures.h).
#include "sh/render/figures.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <map>
#include <unordered_map>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"

namespace sh::render {
namespace fs = std::filesystem;
namespace {

Mat4f to_mat4f(const Eigen::Affine3d& a) { return a.matrix().cast<float>(); }

Eigen::Quaterniond to_quat(const robot::Quat& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }

// Unit cylinder (z in [-1, 1]) stretched from a to b with radius r.
Eigen::Affine3d segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  const Eigen::Vector3d d = b - a;
  const double len = d.norm();
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translate(0.5 * (a + b));
  if (len > 1e-9) T.rotate(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / len));
  T.scale(Eigen::Vector3d(r, r, std::max(0.5 * len, 1e-6)));
  return T;
}

Eigen::Affine3d ball(const Eigen::Vector3d& c, double r) {
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translate(c);
  T.scale(r);
  return T;
}

// Every mesh of an assimp scene merged into one, node transforms applied.
void append_node(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, Mesh* out) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  aiMatrix3x3 N(T);
  N.Inverse().Transpose();
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[i]];
    const uint32_t base = static_cast<uint32_t>(out->vertices());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = T * m->mVertices[v];
      aiVector3D n = m->HasNormals() ? N * m->mNormals[v] : aiVector3D(0, 0, 1);
      n.Normalize();
      out->positions.insert(out->positions.end(), {p.x, p.y, p.z});
      out->normals.insert(out->normals.end(), {n.x, n.y, n.z});
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      if (m->mFaces[f].mNumIndices != 3) continue;  // points and lines left by triangulation
      for (int k = 0; k < 3; ++k) out->indices.push_back(base + m->mFaces[f].mIndices[k]);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) append_node(scene, node->mChildren[c], T, out);
}

std::shared_ptr<const Mesh> load_mesh_file(const fs::path& file) {
  Assimp::Importer importer;
  // STL is triangles with facet normals already: joining vertices and smoothing normals would
  // take 10x the parse time (3.8 s against 0.4 s for the G1's 35 files), and the clustering of
  // simplify_mesh merges vertices anyway. Polygon formats (OBJ, DAE) are triangulated.
  const aiScene* scene = importer.ReadFile(file.string(), aiProcess_Triangulate);
  if (!scene || !scene->mRootNode) throw Error(file.string(), std::string("cannot read the mesh: ") + importer.GetErrorString());
  auto mesh = std::make_shared<Mesh>();
  bool normals = true;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) normals = normals && scene->mMeshes[i]->HasNormals();
  append_node(scene, scene->mRootNode, aiMatrix4x4(), mesh.get());
  if (mesh->triangles() == 0) throw Error(file.string(), "the mesh has no triangles");
  if (!normals) compute_normals(mesh.get());
  return mesh;
}

// Dark for feet, hands, head and the logo; light grey elsewhere (the G1's two tones).
Material robot_material(const std::string& name, bool mesh) {
  const bool dark = name.find("rubber_hand") != std::string::npos || name.find("ankle_roll") != std::string::npos ||
                    name.find("head") != std::string::npos || name.find("logo") != std::string::npos ||
                    name.find("contour") != std::string::npos || name.find("toe") != std::string::npos;
  Material m;
  m.color = dark ? Vec3f(0.12f, 0.13f, 0.15f) : (mesh ? Vec3f(0.66f, 0.68f, 0.72f) : Vec3f(0.60f, 0.63f, 0.68f));
  m.specular = 0.35f;
  m.shininess = 40.0f;
  return m;
}

}  // namespace

Eigen::Matrix3d robot_to_render() {
  Eigen::Matrix3d R;
  R << 0, 1, 0,
       0, 0, 1,
       1, 0, 0;
  return R;
}

HumanStyle parse_human_style(const std::string& name) {
  if (name == "mesh") return HumanStyle::kMesh;
  if (name == "skeleton") return HumanStyle::kSkeleton;
  throw std::invalid_argument("unknown human style '" + name + "' (mesh, skeleton)");
}

HumanFigure make_human_figure(const body::BodyModel& model, HumanStyle style) {
  HumanFigure f;
  f.model = &model;
  f.style = model.has_mesh() ? style : HumanStyle::kSkeleton;
  if (f.style == HumanStyle::kMesh) {
    f.indices.resize(static_cast<size_t>(model.faces.rows()) * 3);
    for (Eigen::Index i = 0; i < model.faces.rows(); ++i) {
      for (int k = 0; k < 3; ++k) f.indices[3 * i + k] = static_cast<uint32_t>(model.faces(i, k));
    }
  }
  return f;
}

void add_human(const HumanFigure& figure, const Eigen::VectorXd& betas, const Eigen::VectorXd& expressions,
               const Eigen::VectorXd& pose, const Eigen::Vector3d& trans, const Eigen::Affine3d& place,
               HumanState* state, Scene* scene) {
  const body::BodyModel& model = *figure.model;
  if (figure.style == HumanStyle::kMesh) {
    body::skin(model, betas, expressions, pose, trans, &state->body);
    if (!state->mesh) state->mesh = std::make_shared<Mesh>();
    Mesh& m = *state->mesh;
    const auto& V = state->body.vertices;
    m.positions.resize(static_cast<size_t>(V.rows()) * 3);
    for (Eigen::Index i = 0; i < V.size(); ++i) m.positions[i] = static_cast<float>(V.data()[i]);
    if (m.indices.size() != figure.indices.size()) m.indices = figure.indices;
    compute_normals(&m);
    DrawItem item;
    item.mesh = state->mesh;
    item.transform = to_mat4f(place);
    item.material = figure.skin;
    scene->items.push_back(std::move(item));
    return;
  }
  body::forward_kinematics(model, betas, pose, trans, &state->body);
  const auto& J = state->body.joints;
  auto joint = [&](int j) { return place * Eigen::Vector3d(J.row(j).transpose()); };
  const double r = figure.bone_radius;
  for (int j = 1; j < motion::kNumJoints; ++j) {
    if (j >= 22 && j <= 24) continue;  // jaw and eyes: inside the head sphere
    const int p = model.parents[j];
    const double rj = j >= 25 ? 0.35 * r : r;  // fingers
    DrawItem bone;
    bone.mesh = unit_cylinder();
    bone.transform = to_mat4f(segment(joint(p), joint(j), rj));
    bone.material = figure.bones;
    scene->items.push_back(bone);
    DrawItem ball_item;
    ball_item.mesh = unit_sphere();
    ball_item.transform = to_mat4f(ball(joint(j), 1.35 * rj));
    ball_item.material = figure.joints;
    scene->items.push_back(ball_item);
  }
  // The head: a sphere above the head joint along the head's own up axis.
  const Eigen::Vector3d head = joint(15) + place.linear() * (state->body.global_rot[15] * Eigen::Vector3d(0, 0.09, 0.02));
  DrawItem h;
  h.mesh = unit_sphere();
  h.transform = to_mat4f(ball(head, 0.1));
  h.material = figure.bones;
  scene->items.push_back(h);
  DrawItem pelvis;
  pelvis.mesh = unit_sphere();
  pelvis.transform = to_mat4f(ball(joint(0), 1.8 * r));
  pelvis.material = figure.joints;
  scene->items.push_back(pelvis);
}

Mesh simplify_mesh(const Mesh& mesh, double cell_m) {
  if (!(cell_m > 0)) return mesh;
  struct Cluster {
    Eigen::Vector3d pos = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
    int count = 0;
    uint32_t index = 0;
  };
  std::unordered_map<uint64_t, uint32_t> key_to_cluster;
  std::vector<Cluster> clusters;
  std::vector<uint32_t> remap(mesh.vertices());
  const double inv = 1.0 / cell_m;
  for (int v = 0; v < mesh.vertices(); ++v) {
    const Eigen::Map<const Eigen::Vector3f> p(&mesh.positions[3 * v]);
    const Eigen::Map<const Eigen::Vector3f> n(&mesh.normals[3 * v]);
    Eigen::Index axis;
    n.cwiseAbs().maxCoeff(&axis);
    const uint64_t dir = static_cast<uint64_t>(2 * axis + (n[axis] < 0));
    auto q = [&](float x) { return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x * inv)) + (1 << 19)) & 0xFFFFF; };
    const uint64_t key = (q(p.x()) << 43) | (q(p.y()) << 23) | (q(p.z()) << 3) | dir;
    const auto [it, added] = key_to_cluster.emplace(key, static_cast<uint32_t>(clusters.size()));
    if (added) clusters.emplace_back();
    Cluster& c = clusters[it->second];
    c.pos += p.cast<double>();
    c.normal += n.cast<double>();
    ++c.count;
    remap[v] = it->second;
  }
  Mesh out;
  out.positions.reserve(clusters.size() * 3);
  out.normals.reserve(clusters.size() * 3);
  for (const Cluster& c : clusters) {
    const Eigen::Vector3d p = c.pos / c.count;
    Eigen::Vector3d n = c.normal;
    n = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
    out.positions.insert(out.positions.end(), {float(p.x()), float(p.y()), float(p.z())});
    out.normals.insert(out.normals.end(), {float(n.x()), float(n.y()), float(n.z())});
  }
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t a = remap[mesh.indices[t]], b = remap[mesh.indices[t + 1]], c = remap[mesh.indices[t + 2]];
    if (a == b || b == c || a == c) continue;
    out.indices.insert(out.indices.end(), {a, b, c});
  }
  return out;
}

RobotFigure make_robot_figure(const robot::RobotModel& model, const fs::path& mesh_dir, double mesh_cell_m) {
  RobotFigure fig;
  fig.model = &model;
  const fs::path dir = !mesh_dir.empty() ? mesh_dir : model.mesh_dir;
  // Visual meshes only when every one is found: half a robot in meshes would mislead.
  std::vector<std::pair<int, const robot::Visual*>> visuals;
  std::vector<fs::path> files;
  bool all_found = true;
  for (int b = 0; b < model.nbody(); ++b) {
    for (const robot::Visual& v : model.bodies[b].visuals) {
      fs::path f = v.file;
      if (!fs::exists(f) && !dir.empty()) f = dir / fs::path(v.file).filename();
      if (!fs::exists(f)) all_found = false;
      visuals.emplace_back(b, &v);
      files.push_back(f);
    }
  }
  if (!visuals.empty() && all_found) {
    std::map<std::string, std::shared_ptr<const Mesh>> cache;
    for (size_t i = 0; i < visuals.size(); ++i) {
      const auto& [b, v] = visuals[i];
      auto& mesh = cache[files[i].string()];
      if (!mesh) {
        mesh = load_mesh_file(files[i]);
        if (mesh_cell_m > 0) mesh = std::make_shared<const Mesh>(simplify_mesh(*mesh, mesh_cell_m));
      }
      RobotPart part;
      part.body = b;
      part.mesh = mesh;
      part.local = Eigen::Translation3d(v->pos) * to_quat(v->quat);
      part.material = robot_material(v->mesh.empty() ? files[i].stem().string() : v->mesh, true);
      fig.triangles += mesh->triangles();
      fig.parts.push_back(std::move(part));
    }
    fig.meshes = true;
    fig.source = "meshes from " + files.front().parent_path().string();
    return fig;
  }
  std::map<std::pair<double, double>, std::shared_ptr<const Mesh>> capsules;  // by (radius, half length)
  for (int b = 0; b < model.nbody(); ++b) {
    const Material mat = robot_material(model.bodies[b].name, false);
    for (const robot::Geom& g : model.bodies[b].geoms) {
      const Eigen::Affine3d frame = Eigen::Translation3d(g.pos) * to_quat(g.quat);
      auto add = [&](std::shared_ptr<const Mesh> mesh, const Eigen::Affine3d& local) {
        fig.triangles += mesh->triangles();
        fig.parts.push_back(RobotPart{b, std::move(mesh), local, mat});
      };
      switch (g.type) {
        case robot::GeomType::kSphere:
          add(unit_sphere(), frame * Eigen::Scaling(g.size[0]));
          break;
        case robot::GeomType::kCapsule: {
          auto& mesh = capsules[{g.size[0], g.size[1]}];
          if (!mesh) mesh = std::make_shared<const Mesh>(capsule_mesh(float(g.size[0]), float(g.size[1])));
          add(mesh, frame);
          break;
        }
        case robot::GeomType::kCylinder:
          add(unit_cylinder(), frame * Eigen::Scaling(Eigen::Vector3d(g.size[0], g.size[0], g.size[1])));
          break;
        case robot::GeomType::kBox:
          add(unit_box(), frame * Eigen::Scaling(g.size));
          break;
      }
    }
  }
  if (fig.parts.empty()) throw Error(model.source, "the robot has neither visual meshes that are found nor collision geometry to draw");
  fig.source = "collision geometry";
  return fig;
}

void add_robot(const RobotFigure& figure, const Eigen::Vector3d& base_pos, const robot::Quat& base_quat,
               const Eigen::VectorXd& q, const Eigen::Affine3d& place, robot::RobotData* data, Scene* scene) {
  robot::forward_kinematics(*figure.model, base_pos, base_quat, q, data);
  Eigen::Affine3d to_render = Eigen::Affine3d::Identity();
  to_render.linear() = robot_to_render();
  const Eigen::Affine3d world = place * to_render;
  for (const RobotPart& part : figure.parts) {
    Eigen::Affine3d body = Eigen::Affine3d::Identity();
    body.linear() = data->xmat[part.body];
    body.translation() = data->xpos[part.body];
    DrawItem item;
    item.mesh = part.mesh;
    item.transform = to_mat4f(world * body * part.local);
    item.material = part.material;
    scene->items.push_back(std::move(item));
  }
}

}  // namespace sh::render
