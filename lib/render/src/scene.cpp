// Meshes, primitives and cameras (scene.h).
#include "sh/render/scene.h"

#include <cmath>
#include <stdexcept>

namespace sh::render {
namespace {

constexpr float kPi = 3.14159265358979f;

void push3(std::vector<float>* v, float a, float b, float c) {
  v->push_back(a);
  v->push_back(b);
  v->push_back(c);
}
void tri(Mesh* m, uint32_t a, uint32_t b, uint32_t c) {
  m->indices.push_back(a);
  m->indices.push_back(b);
  m->indices.push_back(c);
}

Mesh make_sphere(int stacks, int slices) {
  Mesh m;
  for (int i = 0; i <= stacks; ++i) {
    const float th = kPi * i / stacks;  // from +z down to -z
    for (int j = 0; j <= slices; ++j) {
      const float ph = 2 * kPi * j / slices;
      const float x = std::sin(th) * std::cos(ph), y = std::sin(th) * std::sin(ph), z = std::cos(th);
      push3(&m.positions, x, y, z);
      push3(&m.normals, x, y, z);
    }
  }
  const int row = slices + 1;
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = i * row + j, b = a + 1, c = a + row, d = c + 1;
      if (i > 0) tri(&m, a, c, b);
      if (i < stacks - 1) tri(&m, b, c, d);
    }
  }
  return m;
}

Mesh make_cylinder(int slices) {
  Mesh m;
  // Side: separate vertices from the caps so the normals stay sharp at the rims.
  for (int j = 0; j <= slices; ++j) {
    const float ph = 2 * kPi * j / slices, x = std::cos(ph), y = std::sin(ph);
    push3(&m.positions, x, y, -1);
    push3(&m.normals, x, y, 0);
    push3(&m.positions, x, y, 1);
    push3(&m.normals, x, y, 0);
  }
  for (int j = 0; j < slices; ++j) {
    const uint32_t a = 2 * j, b = a + 1, c = a + 2, d = a + 3;
    tri(&m, a, c, b);
    tri(&m, b, c, d);
  }
  for (int cap = 0; cap < 2; ++cap) {
    const float z = cap ? 1.0f : -1.0f;
    const uint32_t centre = m.vertices();
    push3(&m.positions, 0, 0, z);
    push3(&m.normals, 0, 0, z);
    for (int j = 0; j < slices; ++j) {
      const float ph = 2 * kPi * j / slices;
      push3(&m.positions, std::cos(ph), std::sin(ph), z);
      push3(&m.normals, 0, 0, z);
    }
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = centre + 1 + j, b = centre + 1 + (j + 1) % slices;
      if (cap) tri(&m, centre, a, b); else tri(&m, centre, b, a);
    }
  }
  return m;
}

Mesh make_box() {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      const Eigen::Vector3f u = Eigen::Vector3f::Unit((axis + 1) % 3), v = n.cross(u);
      const uint32_t base = m.vertices();
      for (int k = 0; k < 4; ++k) {
        const float su = (k == 1 || k == 2) ? 1.f : -1.f, sv = (k >= 2) ? 1.f : -1.f;
        const Eigen::Vector3f p = n + su * u + sv * v;
        push3(&m.positions, p.x(), p.y(), p.z());
        push3(&m.normals, n.x(), n.y(), n.z());
      }
      tri(&m, base, base + 1, base + 2);
      tri(&m, base, base + 2, base + 3);
    }
  }
  return m;
}

}  // namespace

Mesh capsule_mesh(float radius, float half_length, int slices, int rings) {
  Mesh m;
  // Rings from the top pole to the bottom pole: rings per hemisphere, the two equators are the
  // ends of the tube.
  std::vector<std::pair<float, float>> profile;  // (z of the centre offset, polar angle)
  for (int i = 0; i <= rings; ++i) profile.push_back({half_length, 0.5f * kPi * i / rings});
  for (int i = 0; i <= rings; ++i) profile.push_back({-half_length, 0.5f * kPi + 0.5f * kPi * i / rings});
  const int row = slices + 1;
  for (const auto& [zc, th] : profile) {
    for (int j = 0; j <= slices; ++j) {
      const float ph = 2 * kPi * j / slices;
      const float nx = std::sin(th) * std::cos(ph), ny = std::sin(th) * std::sin(ph), nz = std::cos(th);
      push3(&m.positions, radius * nx, radius * ny, zc + radius * nz);
      push3(&m.normals, nx, ny, nz);
    }
  }
  const int n = static_cast<int>(profile.size());
  for (int i = 0; i + 1 < n; ++i) {
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = i * row + j, b = a + 1, c = a + row, d = c + 1;
      if (i != 0) tri(&m, a, c, b);
      if (i + 2 != n) tri(&m, b, c, d);
    }
  }
  return m;
}

void compute_normals(Mesh* mesh) {
  const int nv = mesh->vertices();
  mesh->normals.assign(static_cast<size_t>(nv) * 3, 0.0f);
  const float* p = mesh->positions.data();
  float* n = mesh->normals.data();
  for (size_t t = 0; t + 2 < mesh->indices.size(); t += 3) {
    const uint32_t a = mesh->indices[t], b = mesh->indices[t + 1], c = mesh->indices[t + 2];
    const Eigen::Map<const Eigen::Vector3f> pa(p + 3 * a), pb(p + 3 * b), pc(p + 3 * c);
    const Eigen::Vector3f f = (pb - pa).cross(pc - pa);  // length = 2 x area: area weighting
    for (uint32_t i : {a, b, c}) Eigen::Map<Eigen::Vector3f>(n + 3 * i) += f;
  }
  for (int i = 0; i < nv; ++i) {
    Eigen::Map<Eigen::Vector3f> v(n + 3 * i);
    const float len = v.norm();
    if (len > 0) v /= len; else v = Eigen::Vector3f::UnitY();
  }
}

std::shared_ptr<const Mesh> unit_sphere() {
  static const auto mesh = std::make_shared<const Mesh>(make_sphere(10, 16));
  return mesh;
}
std::shared_ptr<const Mesh> unit_cylinder() {
  static const auto mesh = std::make_shared<const Mesh>(make_cylinder(16));
  return mesh;
}
std::shared_ptr<const Mesh> unit_box() {
  static const auto mesh = std::make_shared<const Mesh>(make_box());
  return mesh;
}

View parse_view(const std::string& name) {
  if (name == "front") return View::kFront;
  if (name == "three-quarter" || name == "3q" || name == "three_quarter") return View::kThreeQuarter;
  throw std::invalid_argument("unknown view '" + name + "' (front, three-quarter)");
}
const char* view_name(View view) { return view == View::kFront ? "front" : "three-quarter"; }

Camera frame_camera(View view, const Eigen::AlignedBox3f& content, float aspect) {
  Camera cam;
  const Vec3f centre = content.center();
  const Vec3f half = content.sizes() / 2;
  cam.target = centre;
  // Viewing direction (from the target to the eye), slightly from above.
  const float elevation = 8.0f * kPi / 180.0f;
  const float azimuth = view == View::kFront ? 0.0f : -45.0f * kPi / 180.0f;  // negative: from -X+Z
  const Vec3f dir(std::sin(azimuth) * std::cos(elevation), std::sin(elevation),
                  std::cos(azimuth) * std::cos(elevation));
  // Fit every corner of the box in the view: distance so the box's projected extent, in the
  // camera's right / up axes, fits the half field of view with a margin.
  const float tan_v = std::tan(cam.fov_y_deg * kPi / 360.0f), tan_h = tan_v * aspect;
  const Vec3f fwd = -dir, right = fwd.cross(Vec3f::UnitY()).normalized(), up = right.cross(fwd);
  float dist = 0.5f;
  for (int c = 0; c < 8; ++c) {
    const Vec3f corner = centre + Vec3f((c & 1 ? 1 : -1) * half.x(), (c & 2 ? 1 : -1) * half.y(),
                                        (c & 4 ? 1 : -1) * half.z());
    const Vec3f d = corner - centre;
    const float depth = d.dot(dir);  // towards the eye: nearer the camera
    const float margin = 1.08f;
    dist = std::max(dist, std::abs(d.dot(right)) * margin / tan_h + depth);
    dist = std::max(dist, std::abs(d.dot(up)) * margin / tan_v + depth);
  }
  cam.eye = centre + dir * dist;
  cam.far_m = std::max(100.0f, 4 * dist);
  return cam;
}

Mat4f look_at(const Camera& c) {
  const Vec3f f = (c.target - c.eye).normalized();
  const Vec3f s = f.cross(c.up).normalized();
  const Vec3f u = s.cross(f);
  Mat4f m = Mat4f::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(c.eye);
  m(1, 3) = -u.dot(c.eye);
  m(2, 3) = f.dot(c.eye);
  return m;
}

Mat4f perspective(const Camera& c, float aspect) {
  const float t = 1.0f / std::tan(c.fov_y_deg * kPi / 360.0f);
  Mat4f m = Mat4f::Zero();
  m(0, 0) = t / aspect;
  m(1, 1) = t;
  m(2, 2) = (c.far_m + c.near_m) / (c.near_m - c.far_m);
  m(2, 3) = 2 * c.far_m * c.near_m / (c.near_m - c.far_m);
  m(3, 2) = -1;
  return m;
}

bool project(const Camera& camera, int width, int height, const Vec3f& world, Eigen::Vector2f* pixel) {
  const Eigen::Vector4f clip =
      perspective(camera, float(width) / float(height)) * look_at(camera) * world.homogeneous();
  if (clip.w() <= 0) return false;
  const float x = clip.x() / clip.w(), y = clip.y() / clip.w();
  *pixel = Eigen::Vector2f((x + 1) * 0.5f * width, (1 - y) * 0.5f * height);
  return true;
}

}  // namespace sh::render
