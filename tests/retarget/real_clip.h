// The real BEAT2 clip retargeted once per test binary (whole clip, and in 128-frame chunks),
// shared by the tests that check it. Header only (no test of its own).
#pragma once

#include <memory>

#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/retarget/config.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"

namespace sh::testing::retarget {

inline constexpr const char* kClip = "beat2-sample/2_scott_0_1_1.npz";

struct RealClip {
  motion::Clip clip;
  sh::retarget::RetargetConfig config;
  sh::retarget::ClipResult whole;
  sh::retarget::ClipResult chunked;
};

// nullptr when the shared data is absent.
inline const RealClip* real_clip() {
  static std::unique_ptr<RealClip> rc = [] {
    const std::filesystem::path p = shared_data(kClip);
    if (p.empty()) return std::unique_ptr<RealClip>();
    auto r = std::make_unique<RealClip>();
    r->clip = datasets::read_beat2_npz(p);
    r->config = sh::retarget::load_config();
    const auto& body = body::standin_body();
    const auto& model = robot::g1_model();
    r->whole = sh::retarget::retarget_clip(model, body, r->clip.betas, r->clip.poses, r->clip.trans,
                                           r->clip.fps, r->config, 0);
    r->chunked = sh::retarget::retarget_clip(model, body, r->clip.betas, r->clip.poses, r->clip.trans,
                                             r->clip.fps, r->config, 128);
    return r;
  }();
  return rc.get();
}

}  // namespace sh::testing::retarget

#define SH_REQUIRE_REAL_CLIP(var)                                                            \
  const ::sh::testing::retarget::RealClip* var = ::sh::testing::retarget::real_clip();       \
  if (!var) {                                                                                \
    GTEST_SKIP() << "needs ../shared/data/" << ::sh::testing::retarget::kClip               \
                 << " (shared data folder absent)";                                         \
  }
