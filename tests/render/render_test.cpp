// Where the figures' pixels land: known poses through the OSMesa renderer, shadows, the robot in
// capsules and in its official meshes, side-by-side and grid layouts.
#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>

#include <gtest/gtest.h>

#include "fixtures.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/files.h"
#include "sh/render/figures.h"
#include "sh/render/renderer.h"
#include "sh/render/video.h"
#include "sh/robot/g1.h"
#include "sh/robot/load.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using namespace sh::render;

constexpr double kPi = 3.14159265358979323846;

struct Box {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  long count = 0;
  bool empty() const { return count == 0; }
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};

// The background colour as the renderer writes it (gamma 2 of the linear scene colour).
std::array<int, 3> background_bgr(const Scene& s) {
  auto g = [](float c) { return static_cast<int>(std::lround(255 * std::sqrt(c))); };
  return {g(s.background.z()), g(s.background.y()), g(s.background.x())};
}

bool is_background(const Image& im, int x, int y, const std::array<int, 3>& bg) {
  const uint8_t* p = im.pixel(x, y);
  for (int c = 0; c < 3; ++c) {
    if (std::abs(int(p[c]) - bg[c]) > 6) return false;
  }
  return true;
}

Box figure_box(const Image& im, const std::array<int, 3>& bg) {
  Box b;
  for (int y = 0; y < im.height; ++y) {
    for (int x = 0; x < im.width; ++x) {
      if (is_background(im, x, y, bg)) continue;
      b.x0 = std::min(b.x0, x);
      b.x1 = std::max(b.x1, x);
      b.y0 = std::min(b.y0, y);
      b.y1 = std::max(b.y1, y);
      ++b.count;
    }
  }
  return b;
}

Scene plain_scene() {
  Scene s;
  s.floor.visible = false;
  s.shadows = false;
  return s;
}

Camera test_camera(float aspect) {
  return frame_camera(View::kFront, Eigen::AlignedBox3f(Vec3f(-1.0f, 0, -0.3f), Vec3f(1.0f, 2.2f, 0.3f)), aspect);
}

Eigen::VectorXd rest_pose() { return Eigen::VectorXd::Zero(165); }
Eigen::VectorXd arms_raised() {
  Eigen::VectorXd p = rest_pose();
  p[3 * 16 + 2] = kPi / 2;   // left arm (+X) turned about +Z: points up
  p[3 * 17 + 2] = -kPi / 2;  // right arm (-X) about -Z: up
  return p;
}

const Image& render_human(Renderer& r, const HumanFigure& fig, const Eigen::VectorXd& pose, const Scene& base,
                          const Camera& cam) {
  Scene s = base;
  HumanState st;
  add_human(fig, Eigen::VectorXd(), Eigen::VectorXd(), pose, Eigen::Vector3d(0, 1.3, 0), Eigen::Affine3d::Identity(), &st, &s);
  r.draw(s, cam);
  return r.finish();
}

TEST(Renderer, MakesACoreProfileContextOnLlvmpipe) {
  Renderer r(64, 48);
  const std::string info = r.info();
  EXPECT_NE(info.find("Core Profile"), std::string::npos) << info;
  EXPECT_EQ(r.width(), 64);
  EXPECT_EQ(r.height(), 48);
}

TEST(Renderer, EmptySceneIsTheBackground) {
  Renderer r(80, 60);
  const Scene s = plain_scene();
  r.draw(s, Camera{});
  const Image& im = r.finish();
  EXPECT_TRUE(figure_box(im, background_bgr(s)).empty());
}

// The Must-show check: the rest pose (T) and both arms raised, same camera, same place.
TEST(Renderer, KnownPosesPutThePixelsWhereTheLimbsAre) {
  const int W = 320, H = 240;
  Renderer r(W, H);
  const sh::body::BodyModel& body = sh::body::standin_body();
  const HumanFigure fig = make_human_figure(body, HumanStyle::kMesh);
  const Scene base = plain_scene();
  const auto bg = background_bgr(base);
  const Camera cam = test_camera(float(W) / H);

  const Box rest = figure_box(render_human(r, fig, rest_pose(), base, cam), bg);
  const Image raised_img = render_human(r, fig, arms_raised(), base, cam);
  const Box raised = figure_box(raised_img, bg);
  ASSERT_FALSE(rest.empty());
  ASSERT_FALSE(raised.empty());

  // The rendered figure covers exactly where its vertices project with the same camera.
  sh::body::BodyState st;
  sh::body::skin(body, {}, {}, rest_pose(), Eigen::Vector3d(0, 1.3, 0), &st);
  Eigen::AlignedBox2f projected;
  for (Eigen::Index v = 0; v < st.vertices.rows(); ++v) {
    Eigen::Vector2f px;
    ASSERT_TRUE(project(cam, W, H, st.vertices.row(v).transpose().cast<float>(), &px));
    projected.extend(px);
  }
  EXPECT_NEAR(rest.y0, projected.min().y(), 2.0);
  EXPECT_NEAR(rest.y1, projected.max().y(), 2.0);
  EXPECT_NEAR(rest.x0, projected.min().x(), 2.0);
  EXPECT_NEAR(rest.x1, projected.max().x(), 2.0);
  Eigen::Vector2f top_px;  // the head top
  const double head_top = st.vertices.col(1).maxCoeff();
  ASSERT_TRUE(project(cam, W, H, Vec3f(0, float(head_top), 0), &top_px));
  // T-pose: arm span about the height; raised: much narrower than tall, and the hands above the head.
  EXPECT_GT(double(rest.width()) / rest.height(), 0.8);
  EXPECT_LT(double(raised.width()) / raised.height(), 0.5);
  EXPECT_LT(raised.y0, rest.y0 - 0.12 * rest.height()) << "the raised hands must be above the head";
  EXPECT_NEAR(raised.y1, rest.y1, 2.0) << "the feet do not move";
  // Pixels above the head top: two hands, one on each side of the body's centre line.
  long left = 0, right = 0;
  const int cx = static_cast<int>(std::lround(top_px.x()));
  for (int y = 0; y < static_cast<int>(top_px.y()) - 3; ++y) {
    for (int x = 0; x < W; ++x) {
      if (!is_background(raised_img, x, y, bg)) (x < cx ? left : right)++;
    }
  }
  EXPECT_GT(left, 30);
  EXPECT_GT(right, 30);
  // Centred where the camera looks (x = 0 in the world).
  EXPECT_NEAR(0.5 * (rest.x0 + rest.x1), W / 2.0, 0.03 * W);
  EXPECT_NEAR(0.5 * (raised.x0 + raised.x1), W / 2.0, 0.03 * W);
}

TEST(Renderer, SkeletonStyleCoversTheSameFigure) {
  const int W = 240, H = 180;
  Renderer r(W, H);
  const HumanFigure mesh = make_human_figure(sh::body::standin_body(), HumanStyle::kMesh);
  const HumanFigure skel = make_human_figure(sh::body::standin_body(), HumanStyle::kSkeleton);
  const Scene base = plain_scene();
  const auto bg = background_bgr(base);
  const Camera cam = test_camera(float(W) / H);
  const Box a = figure_box(render_human(r, mesh, rest_pose(), base, cam), bg);
  const Box b = figure_box(render_human(r, skel, rest_pose(), base, cam), bg);
  ASSERT_FALSE(b.empty());
  EXPECT_NEAR(b.width(), a.width(), 0.1 * a.width());
  EXPECT_NEAR(b.height(), a.height(), 0.1 * a.height());
  EXPECT_LT(b.count, a.count) << "thin bones cover fewer pixels than the body";
}

TEST(Renderer, ShadowsDarkenTheFloorOnTheFarSideOfTheLight) {
  const int W = 320, H = 240;
  Renderer r(W, H);
  const HumanFigure fig = make_human_figure(sh::body::standin_body());
  Scene lit;
  lit.shadows = true;
  Scene unlit = lit;
  unlit.shadows = false;
  const Camera cam = test_camera(float(W) / H);
  const Image with = render_human(r, fig, rest_pose(), lit, cam);
  const Image without = render_human(r, fig, rest_pose(), unlit, cam);
  long darker = 0, brighter = 0;
  double darker_x = 0;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const int d = int(without.pixel(x, y)[1]) - int(with.pixel(x, y)[1]);
      if (d > 20) {
        ++darker;
        darker_x += x;
      }
      if (d < -2) ++brighter;
    }
  }
  EXPECT_GT(darker, 0.01 * W * H) << "a shadow is drawn";
  EXPECT_EQ(brighter, 0) << "shadows only darken";
  // The light comes from +X (and above, in front): the shadow falls to -X, the image's left.
  EXPECT_LT(darker_x / std::max(1L, darker), W / 2.0);
}

TEST(Renderer, CapsuleG1IsAsTallAsTheRobot) {
  const int W = 240, H = 180;
  Renderer r(W, H);
  const auto& model = sh::robot::g1_model();
  const RobotFigure fig = make_robot_figure(model);
  EXPECT_FALSE(fig.meshes);
  EXPECT_GT(fig.parts.size(), 20u);
  const Scene base = plain_scene();
  const Camera cam = test_camera(float(W) / H);
  Scene s = base;
  sh::robot::RobotData data = sh::robot::make_data(model);
  add_robot(fig, model.base_pos0, model.base_quat0, Eigen::VectorXd::Zero(model.nq()), Eigen::Affine3d::Identity(),
            &data, &s);
  r.draw(s, cam);
  const Box robot = figure_box(r.finish(), background_bgr(base));
  const HumanFigure human = make_human_figure(sh::body::standin_body());
  const Box person = figure_box(render_human(r, human, rest_pose(), base, cam), background_bgr(base));
  ASSERT_FALSE(robot.empty());
  // The G1 stands about 1.32 m, the stand-in 1.67 m; both on the floor.
  EXPECT_NEAR(double(robot.height()) / person.height(), 1.32 / 1.67, 0.1);
  EXPECT_NEAR(robot.y1, person.y1, 0.03 * H);
}

TEST(Renderer, OfficialG1MeshesLoadAndStandLikeTheCapsules) {
  SH_REQUIRE_SHARED(xml, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  const sh::robot::RobotModel model = sh::robot::load_mjcf(xml);
  const RobotFigure meshes = make_robot_figure(model);
  ASSERT_TRUE(meshes.meshes) << meshes.source;
  EXPECT_GT(meshes.triangles, 10000);
  const RobotFigure capsules = make_robot_figure(sh::robot::g1_model());
  const int W = 240, H = 180;
  Renderer r(W, H);
  const Scene base = plain_scene();
  const Camera cam = test_camera(float(W) / H);
  auto box_of = [&](const RobotFigure& f, const sh::robot::RobotModel& m) {
    Scene s = base;
    sh::robot::RobotData data = sh::robot::make_data(m);
    add_robot(f, m.base_pos0, m.base_quat0, Eigen::VectorXd::Zero(m.nq()), Eigen::Affine3d::Identity(), &data, &s);
    r.draw(s, cam);
    return figure_box(r.finish(), background_bgr(base));
  };
  const Box a = box_of(meshes, model), b = box_of(capsules, sh::robot::g1_model());
  ASSERT_FALSE(a.empty());
  EXPECT_NEAR(a.height(), b.height(), 0.08 * b.height());
  EXPECT_NEAR(a.y1, b.y1, 4);
}

TEST(Compositor, HumanLeftRobotRightWithAGapBetween) {
  const auto clip = sh::testing::render::standing_clip(10);
  const auto& model = sh::robot::g1_model();
  const auto robot = sh::testing::render::standing_robot(model, 10);
  const HumanFigure hf = make_human_figure(sh::body::standin_body());
  const RobotFigure rf = make_robot_figure(model);
  FrameOptions fo;
  fo.width = 320;
  fo.height = 180;
  fo.floor = false;
  fo.time_code = false;
  Compositor comp(hf, rf, {Cell{"", &clip, &robot}}, fo);
  EXPECT_EQ(comp.frames(), 10);
  const Image& im = comp.render(0);
  const auto bg = background_bgr(Scene{});
  long left = 0, right = 0, middle = 0;
  for (int y = 0; y < im.height; ++y) {
    for (int x = 0; x < im.width; ++x) {
      if (is_background(im, x, y, bg)) continue;
      if (x < im.width / 2) ++left; else ++right;
      if (std::abs(x - im.width / 2) < im.width / 50) ++middle;
    }
  }
  EXPECT_GT(left, 500);
  EXPECT_GT(right, 300);
  EXPECT_EQ(middle, 0) << "the figures stand apart";
  // The PNG of it.
  const fs::path png = sh::testing::temp_dir("render_png") / "frame.png";
  write_image(png, im);
  const std::string bytes = sh::read_file(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

TEST(Compositor, GridCellsTileTheFrameAndCarryLabels) {
  const auto a = sh::testing::render::standing_clip(6), b = sh::testing::render::standing_clip(12),
             c = sh::testing::render::standing_clip(9);
  const HumanFigure hf = make_human_figure(sh::body::standin_body(), HumanStyle::kSkeleton);
  const RobotFigure rf = make_robot_figure(sh::robot::g1_model());
  FrameOptions fo;
  fo.width = 300;
  fo.height = 120;
  fo.floor = false;
  fo.time_code = false;
  Compositor labelled(hf, rf, {Cell{"GT", &a, nullptr}, Cell{"B", &b, nullptr}, Cell{"C", &c, nullptr}}, fo);
  Compositor plain(hf, rf, {Cell{"", &a, nullptr}, Cell{"", &b, nullptr}, Cell{"", &c, nullptr}}, fo);
  EXPECT_EQ(labelled.frames(), 12) << "the longest cell";
  long area = 0;
  for (int i = 0; i < 3; ++i) {
    const Viewport v = labelled.cell_viewport(i);
    area += long(v.width) * v.height;
    EXPECT_EQ(v.y, 0);
    EXPECT_EQ(v.height, 120);
  }
  EXPECT_EQ(area, 300L * 120);
  const Image with = labelled.render(11), without = plain.render(11);
  // Labels change pixels near the top of each cell only.
  for (int i = 0; i < 3; ++i) {
    const Viewport v = labelled.cell_viewport(i);
    long changed = 0;
    for (int y = 0; y < 40; ++y) {
      for (int x = v.x; x < v.x + v.width; ++x) {
        if (std::memcmp(with.pixel(x, y), without.pixel(x, y), 3) != 0) ++changed;
      }
    }
    EXPECT_GT(changed, 20) << "cell " << i;
  }
}

TEST(Compositor, GridColumnsLayEightCellsOutFourByTwo) {
  const auto a = sh::testing::render::standing_clip(3);
  const HumanFigure hf = make_human_figure(sh::body::standin_body(), HumanStyle::kSkeleton);
  const RobotFigure rf = make_robot_figure(sh::robot::g1_model());
  FrameOptions fo;
  fo.width = 400;
  fo.height = 200;
  fo.grid_cols = 4;
  std::vector<Cell> cells(8, Cell{"", &a, nullptr});
  Compositor grid(hf, rf, cells, fo);
  for (int i = 0; i < 8; ++i) {
    const Viewport v = grid.cell_viewport(i);
    EXPECT_EQ(v.x, (i % 4) * 100) << "cell " << i;
    EXPECT_EQ(v.width, 100) << "cell " << i;
    EXPECT_EQ(v.height, 100) << "cell " << i;
  }
  // Rows from the top: cells 0-3 above 4-7 (the viewport's y counts from the bottom or the top,
  // either way the two rows differ).
  EXPECT_NE(grid.cell_viewport(0).y, grid.cell_viewport(4).y);
  EXPECT_EQ(grid.cell_viewport(0).y, grid.cell_viewport(3).y);
  fo.grid_cols = 0;  // the default for 8 cells: 3 per row
  EXPECT_EQ(Compositor(hf, rf, cells, fo).cell_viewport(3).x, 0);
}

TEST(Compositor, RejectsEmptyAndMismatchedCells) {
  const HumanFigure hf = make_human_figure(sh::body::standin_body());
  const RobotFigure rf = make_robot_figure(sh::robot::g1_model());
  EXPECT_SH_ERROR(Compositor(hf, rf, {}), "cells");
  EXPECT_SH_ERROR(Compositor(hf, rf, {Cell{"x", nullptr, nullptr}}), "cell 0 (x)", "neither");
  auto robot = sh::testing::render::standing_robot(sh::robot::g1_model(), 3);
  robot.frames[1].dof_pos.resize(12);
  EXPECT_SH_ERROR(Compositor(hf, rf, {Cell{"", nullptr, &robot}}), "12 joints");
}

}  // namespace
