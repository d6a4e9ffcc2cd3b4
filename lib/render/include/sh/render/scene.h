// What a frame shows, as plain data: meshes, placed draw items, a floor, a light, a camera.
// Nothing here touches OpenGL; renderer.h turns a Scene and a Camera into pixels.
//
// The render world is Y up (as SMPL-X): the figures stand on the floor y = 0 and face +Z, the
// front camera looks at them from +Z, so +X (the body's left) is the image's right, as when
// facing a person. Robot poses (Z up, X forward) are turned into this frame by
// robot_to_render() (figures.h) and nowhere else.
#pragma once

#include <cstdint>
#include <string>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sh::render {

using Vec3f = Eigen::Vector3f;
using Mat4f = Eigen::Matrix4f;

// A triangle mesh on the CPU. The renderer transforms every item's mesh into one batch per
// frame (renderer.h), so a mesh may change between frames (a skinned body) freely.
struct Mesh {
  std::vector<float> positions;   // 3 per vertex
  std::vector<float> normals;     // 3 per vertex, unit
  std::vector<uint32_t> indices;  // 3 per triangle, counter-clockwise seen from outside
  int vertices() const { return static_cast<int>(positions.size() / 3); }
  int triangles() const { return static_cast<int>(indices.size() / 3); }
};

// Area-weighted vertex normals from the triangles (positions and indices must be set).
void compute_normals(Mesh* mesh);

// Unit primitives, built once and shared: a sphere of radius 1, a cylinder of radius 1 along z
// from -1 to 1 (with caps), a box [-1, 1]^3. Scale them with the draw item's transform.
std::shared_ptr<const Mesh> unit_sphere();
std::shared_ptr<const Mesh> unit_cylinder();
std::shared_ptr<const Mesh> unit_box();
// A capsule along z: a tube of half length `half_length` between two hemispheres of `radius`
// (slices around the axis, rings per hemisphere). Triangles are the renderer's main cost on
// llvmpipe, so primitives are tessellated just enough for a 720p frame.
Mesh capsule_mesh(float radius, float half_length, int slices = 16, int rings = 4);

struct Material {
  Vec3f color = Vec3f(0.7f, 0.7f, 0.7f);  // linear RGB in [0, 1]
  float specular = 0.25f;
  float shininess = 32.0f;
};

struct DrawItem {
  std::shared_ptr<const Mesh> mesh;
  Mat4f transform = Mat4f::Identity();  // model -> world (may scale non-uniformly)
  Material material;
  bool casts_shadow = true;
};

struct Floor {
  bool visible = true;
  float y = 0.0f;                          // height of the floor plane
  float half_size = 25.0f;                 // the floor is a square of 2 * half_size metres
  float spacing = 0.5f;                    // grid line spacing [m]; every other line is darker
  Vec3f color = Vec3f(0.78f, 0.78f, 0.76f);
  Vec3f line_color = Vec3f(0.52f, 0.53f, 0.55f);
};

struct Light {
  Vec3f to_light = Vec3f(0.35f, 1.0f, 0.6f).normalized();  // directional light, towards it
  float ambient = 0.32f;
  float intensity = 0.78f;
};

struct Scene {
  std::vector<DrawItem> items;
  Floor floor;
  Light light;
  // Planar projected shadows of every item with casts_shadow onto the floor (each floor pixel
  // darkened once however many shadows overlap it, through the stencil buffer).
  bool shadows = true;
  float shadow_darkness = 0.45f;            // fraction of light removed under a shadow
  Vec3f background = Vec3f(0.93f, 0.94f, 0.96f);
};

struct Camera {
  Vec3f eye = Vec3f(0, 1.2f, 4);
  Vec3f target = Vec3f(0, 0.9f, 0);
  Vec3f up = Vec3f(0, 1, 0);
  float fov_y_deg = 30.0f;
  float near_m = 0.05f, far_m = 100.0f;
};

enum class View { kFront, kThreeQuarter };
// "front" or "three-quarter" (also "3q"); throws std::invalid_argument otherwise.
View parse_view(const std::string& name);
const char* view_name(View view);

// A camera that frames `content` (an axis-aligned box in the render world) in an image of the
// given aspect (width / height) with ~8% margin: kFront looks along -Z from slightly above,
// kThreeQuarter from 45 degrees to the figures' front-right (the -X side, so the left slot
// is nearer), above.
Camera frame_camera(View view, const Eigen::AlignedBox3f& content, float aspect);

Mat4f look_at(const Camera& camera);
Mat4f perspective(const Camera& camera, float aspect);

// World point -> pixel (x right, y down, origin at the image's top-left) for an image of
// width x height; false when the point is behind the camera.
bool project(const Camera& camera, int width, int height, const Vec3f& world, Eigen::Vector2f* pixel);

}  // namespace sh::render
