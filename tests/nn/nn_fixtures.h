// Small BEAT2-layout folders for the training tests: smooth synthetic motion (each joint on
// its own sine), so a tiny model learns it in a few dozen steps.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "sh/datasets/beat2.h"
#include "sh/testing/testing.h"

namespace sh::testing::nn {

inline motion::Clip wave_clip(int frames, double phase) {
  motion::Clip c;
  c.poses = motion::RowMatrixXd::Zero(frames, 165);
  c.trans = motion::RowMatrixXd::Zero(frames, 3);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < 165; ++k) c.poses(t, k) = 0.4 * std::sin(0.07 * t * (1 + k % 5) + phase + 0.3 * k);
    c.trans.row(t) << 0.005 * t, 1.0 + 0.03 * std::sin(0.1 * t + phase), 0.002 * t;
  }
  c.betas = Eigen::VectorXd::Zero(300);
  return c;
}

// 4 train clips and 1 test clip of 96 frames.
inline std::filesystem::path wave_folder(const std::string& name) {
  const std::filesystem::path root = sh::testing::temp_dir(name);
  std::string csv = "id,type\n";
  for (int i = 0; i < 5; ++i) {
    const std::string id = "2_scott_0_" + std::to_string(20 + i) + "_" + std::to_string(20 + i);
    datasets::write_beat2_npz(root / "smplxflame_30" / (id + ".npz"), wave_clip(96, 0.7 * i));
    csv += id + (i == 4 ? ",test\n" : ",train\n");
  }
  std::ofstream(root / "train_test_split.csv") << csv;
  return root;
}

}  // namespace sh::testing::nn
