// The front door: `socialhumanoid <job> [args...]` runs the executable `socialhumanoid-<job>`
// found beside this one (then on PATH), git style, so every job is an independent program.
#include <limits.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr const char* kPrefix = "socialhumanoid-";

// One line per job for --help; jobs found on disk but not listed here are shown too.
const std::map<std::string, std::string>& job_summaries() {
  static const std::map<std::string, std::string> summaries = {
      {"data", "datasets: data check DIR (validate a BEAT2 or flat folder), data synth (the synthetic corpus)"},
      {"eval", "the BEAT2 evaluation: BC, Diversity, emotion match of prediction folders (Table II)"},
      {"mocap", "marker captures to SMPL-X: mocap inspect|clean|fit|import (C3D, Motive CSV, BVH, AMASS)"},
      {"retarget", "SMPL-X motion to Unitree G1 references (GMR-style IK, 50 Hz)"},
      {"render", "videos and frames of human and robot (OSMesa, H.264 + speech), BVH/GLB/CSV export, plots"},
      {"sim", "run G1 references in MuJoCo with the whole-body controller"},
      {"deploy", "stream references or a live spoken response to the Unitree G1 over DDS (full or arm mode)"},
      {"sim-bridge", "the G1 in MuJoCo on the robot's DDS topics, for deploy and unitree_sdk2 programs"},
      {"train-rvq", "train the part-wise RVQ-VAE motion tokenizer (libtorch, CPU)"},
      {"rvq", "encode motion to RVQ latents and codes, decode back, with a reconstruction report"},
      {"train-fgd", "train the FGD feature extractor (the motion autoencoder the BEAT2 FGD uses)"},
      {"train-gen", "train the speech-to-motion generator (improved MeanFlow and baselines) on RVQ latents"},
      {"generate", "speech + emotion to full-body motion (BEAT2 npz), one step per window"},
      {"motion", "motion files: FK to joint positions, 333-d encode/decode, frame-rate resampling"},
      {"doctor", "check this machine: BLAS, threads, packages, shared data"},
      {"demo", "the main job end to end on the built-in defaults"},
  };
  return summaries;
}

fs::path self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  buf[n] = '\0';
  return fs::path(buf).parent_path();
}

std::vector<std::string> installed_jobs(const fs::path& dir) {
  std::vector<std::string> jobs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kPrefix, 0) == 0 && access(entry.path().c_str(), X_OK) == 0) {
      jobs.push_back(name.substr(std::strlen(kPrefix)));
    }
  }
  std::sort(jobs.begin(), jobs.end());
  return jobs;
}

void print_help(const fs::path& dir) {
  std::printf(
      "SocialHumanoid: speech + emotion -> full-body motion -> Unitree G1.\n\n"
      "usage: socialhumanoid <job> [args...]    (each job has --help)\n\n"
      "jobs:\n");
  for (const auto& job : installed_jobs(dir)) {
    const auto it = job_summaries().find(job);
    std::printf("  %-14s %s\n", job.c_str(), it != job_summaries().end() ? it->second.c_str() : "");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path dir = self_dir();
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    print_help(dir);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("socialhumanoid 0.1.0\n");
    return 0;
  }
  const std::string job = argv[1];
  if (job.empty() || job[0] == '-' || job.find('/') != std::string::npos) {
    std::fprintf(stderr, "socialhumanoid: error: '%s' is not a job (see socialhumanoid --help)\n",
                 job.c_str());
    return 2;
  }
  const std::string exe_name = kPrefix + job;
  std::vector<char*> args;
  args.push_back(const_cast<char*>(exe_name.c_str()));
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);

  const fs::path beside = dir / exe_name;
  if (!dir.empty() && access(beside.c_str(), X_OK) == 0) {
    execv(beside.c_str(), args.data());
  } else {
    execvp(exe_name.c_str(), args.data());
  }
  if (errno == ENOENT) {
    std::fprintf(stderr, "socialhumanoid: error: unknown job '%s' (no %s); see socialhumanoid --help\n",
                 job.c_str(), exe_name.c_str());
  } else {
    std::fprintf(stderr, "socialhumanoid: error: cannot run %s: %s\n", exe_name.c_str(),
                 std::strerror(errno));
  }
  return 127;
}
