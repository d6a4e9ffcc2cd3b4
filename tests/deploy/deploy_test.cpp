// The deploy tool against the sim bridge over loopback, as two processes, the way a user runs
// them: the retargeted BEAT2 clip and a live spoken response track as in the in-process
// simulation; faults on the bridge (no more states, corrupt CRCs, a NaN joint) and the operator's
// stop end in damping within one writer period, a clean exit and a complete recording.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/tsid.h"
#include "sh/deploy/deploy.h"
#include "sh/deploy/record.h"
#include "sh/io/npy.h"
#include "sh/live/response.h"
#include "sh/retarget/config.h"
#include "sh/body/model.h"
#include "sh/robot/g1.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::deploy {
namespace {

namespace fs = std::filesystem;

// A tool running in the background; killed if still running when destroyed.
class Process {
 public:
  Process(const std::string& tool, const std::vector<std::string>& args, const fs::path& log) {
    const char* bin = std::getenv("SH_BIN_DIR");
    const std::string exe = std::string(bin ? bin : "build/bin") + "/" + tool;
    std::vector<std::string> argv_s = {exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Process() {
    if (pid_ > 0 && code_ == kRunning) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int sig) { kill(pid_, sig); }
  // The exit code, or -1 after `seconds` (then killed).
  int wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (code_ == kRunning) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() > end) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        code_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return code_;
  }

 private:
  static constexpr int kRunning = -1000;
  pid_t pid_ = -1;
  int code_ = kRunning;
};

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in.good()) << p;
  return nlohmann::json::parse(in, nullptr, false);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// `seconds` of the tests' arm motion (test_refs.h) as dir/arms.npz.
fs::path write_arm_motion(const fs::path& dir, double seconds) {
  const robot::RobotModel& model = robot::g1_model();
  control::testing::write_reference(dir / "arms.npz", control::testing::arm_motion(control::g1_gains(model), seconds),
                                    model);
  return dir / "arms.npz";
}

// The in-process closed loop on the realistic bench, as `socialhumanoid sim` runs it.
control::RunResult in_process(const control::ReferenceMotion& refs) {
  sim::Simulator sim(sim::SimOptions::realistic());
  const control::JointGains gains = control::g1_gains(sim.robot());
  control::TsidController tsid(sim.robot(), gains);
  return control::run_closed_loop(sim, tsid, gains, refs, control::RunOptions{});
}

struct PairRun {
  int deploy_code = -1, bridge_code = -1;
  nlohmann::json deploy, bridge;
  std::string deploy_log, bridge_log;
};

// The bridge in lockstep on `domain`, then the deploy tool with `args` against it.
PairRun deploy_against_bridge(const fs::path& dir, int domain, const std::vector<std::string>& deploy_args,
                          const std::vector<std::string>& bridge_args = {}, double timeout_s = 240,
                          double sigint_after_s = -1) {
  std::vector<std::string> b = {"--domain", std::to_string(domain), "--iface", "lo", "--lockstep", "--idle-exit", "1.5",
                                "--report", (dir / "bridge.json").string()};
  b.insert(b.end(), bridge_args.begin(), bridge_args.end());
  Process bridge("socialhumanoid-sim-bridge", b, dir / "bridge.log");
  std::vector<std::string> d = {"--domain", std::to_string(domain), "--iface", "lo", "--autostart", "--quiet",
                                "--report", (dir / "deploy.json").string(), "--record", (dir / "rec.npz").string()};
  d.insert(d.end(), deploy_args.begin(), deploy_args.end());
  Process deploy("socialhumanoid-deploy", d, dir / "deploy.log");
  PairRun r;
  if (sigint_after_s > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(sigint_after_s));
    deploy.signal(SIGINT);
  }
  r.deploy_code = deploy.wait(timeout_s);
  r.bridge_code = bridge.wait(30);
  r.deploy_log = slurp(dir / "deploy.log");
  r.bridge_log = slurp(dir / "bridge.log");
  if (fs::exists(dir / "deploy.json")) r.deploy = read_json(dir / "deploy.json");
  if (fs::exists(dir / "bridge.json")) r.bridge = read_json(dir / "bridge.json");
  return r;
}

void expect_tracking_close(const nlohmann::json& deploy, const control::RunResult& local) {
  for (const char* g : {"arms", "waist", "legs"}) {
    const double over_dds = deploy["metrics"]["tracking_error_rad"][g]["rms"];
    const double here = local.tracking.at(g).rms;
    std::printf("tracking RMS %s: over DDS %.4f rad, in process %.4f rad (%+.1f %%)\n", g, over_dds, here,
                100 * (over_dds / here - 1));
    EXPECT_NEAR(over_dds, here, 0.10 * here) << g;
  }
}

TEST(DeployOverBridge, Beat2ClipTracksAsInTheInProcessSimulation) {
  SH_REQUIRE_SHARED(clip, "beat2-sample/2_scott_0_1_1.npz");
  const fs::path dir = sh::testing::temp_dir("deploy_beat2");
  const control::ReferenceMotion refs = control::testing::retargeted_beat2(clip, dir);
  const control::RunResult local = in_process(refs);
  ASSERT_FALSE(local.fell);
  const PairRun r = deploy_against_bridge(dir, 150, {"--refs", (dir / "clip.npz").string(), "--ramp", "1"});
  ASSERT_EQ(r.deploy_code, 0) << r.deploy_log;
  EXPECT_EQ(r.bridge_code, 0) << r.bridge_log;
  EXPECT_EQ(r.deploy["metrics"]["stop_reason"], "references done");
  EXPECT_EQ(r.deploy["metrics"]["fault"], "none");
  EXPECT_EQ(r.deploy["metrics"]["crc_failures"], 0);
  EXPECT_EQ(r.bridge["metrics"]["fell"], false) << r.bridge_log;
  EXPECT_EQ(r.bridge["metrics"]["commands_rejected"], 0);
  EXPECT_GT(r.deploy["metrics"]["streamed_s"].get<double>(), refs.frames() / 50.0);
  expect_tracking_close(r.deploy, local);
}

// Every chunk of a live response, joined (what the deploy tool streams, made in-process).
control::ReferenceMotion live_references(const std::string& text, const std::string& emotion) {
  const generate::Generator generator = generate::Generator::load(SH_DEMO_MODEL_DIR);
  const live::ResponsePipeline pipeline(generator, robot::g1_model(), body::standin_body(), retarget::load_config());
  generate::GenerateOptions go;
  go.emotion = emotion;
  std::vector<control::ReferenceMotion> chunks;
  pipeline.run(live::speak(text, emotion), go, [&](const control::ReferenceMotion& c) { chunks.push_back(c); });
  control::ReferenceMotion all;
  int rows = 0;
  for (const auto& c : chunks) rows += c.frames();
  const int n = robot::g1_model().nq();
  all.root_pos.resize(rows, 3);
  all.root_rot.resize(rows, 4);
  all.dof_pos.resize(rows, n);
  all.dof_vel.resize(rows, n);
  int at = 0;
  for (const auto& c : chunks) {
    all.root_pos.middleRows(at, c.frames()) = c.root_pos;
    all.root_rot.middleRows(at, c.frames()) = c.root_rot;
    all.dof_pos.middleRows(at, c.frames()) = c.dof_pos;
    all.dof_vel.middleRows(at, c.frames()) = c.dof_vel;
    at += c.frames();
  }
  return all;
}

TEST(DeployOverBridge, LiveTextResponseTracksAsInTheInProcessSimulation) {
  const fs::path dir = sh::testing::temp_dir("deploy_live");
  const std::string text = "Thank you for coming today, it is really good to see you again.";
  const control::ReferenceMotion refs = live_references(text, "happiness");
  ASSERT_GT(refs.frames(), 150);
  const control::RunResult local = in_process(refs);
  ASSERT_FALSE(local.fell);
  const PairRun r = deploy_against_bridge(dir, 152, {"--text", text, "--emotion", "happiness", "--ramp", "1"});
  ASSERT_EQ(r.deploy_code, 0) << r.deploy_log;
  EXPECT_EQ(r.deploy["metrics"]["stop_reason"], "references done");
  EXPECT_EQ(r.bridge["metrics"]["fell"], false) << r.bridge_log;
  EXPECT_EQ(r.deploy["metrics"]["live"]["reference_frames"], refs.frames());
  EXPECT_EQ(r.deploy["metrics"]["queue_jumps"], 0);
  expect_tracking_close(r.deploy, local);
}

TEST(DeployOverBridge, OperatorStopDampsWithinOneWriterPeriodAndRecordsTheEnd) {
  const fs::path dir = sh::testing::temp_dir("deploy_sigint");
  const fs::path arms = write_arm_motion(dir, 20.0);
  const PairRun r = deploy_against_bridge(dir, 151, {"--refs", arms.string(), "--ramp", "1"}, {}, 60, 4.0);
  EXPECT_EQ(r.deploy_code, 3) << r.deploy_log;
  const nlohmann::json& m = r.deploy["metrics"];
  EXPECT_EQ(m["stop_reason"], "SIGINT");
  const double asked = m["stop_request_s"], damped = m["first_damping_s"];
  EXPECT_GE(damped, asked);
  EXPECT_LE(damped - asked, 0.002 + 1e-6);
  const Recording rec = read_recording(dir / "rec.npz");
  ASSERT_GT(rec.commands.size(), 1000u);
  // The last half second: damping (kp 0, kd 8) in the stop phase.
  for (size_t t = rec.commands.size() - 200; t < rec.commands.size(); ++t) {
    EXPECT_EQ(rec.phase[t], static_cast<int>(Phase::kStop));
    EXPECT_EQ(rec.commands[t].kp.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_FLOAT_EQ(rec.commands[t].kd.minCoeff(), 8.0f);
  }
}

TEST(DeployOverBridge, ArmModeDrivesWaistAndArmsWhileTheMotionServiceBalances) {
  const fs::path dir = sh::testing::temp_dir("deploy_arm");
  const fs::path arms = write_arm_motion(dir, 6.0);
  const PairRun r = deploy_against_bridge(dir, 153, {"--refs", arms.string(), "--mode", "arm", "--ramp", "1"},
                                          {}, 60);
  ASSERT_EQ(r.deploy_code, 0) << r.deploy_log;
  const nlohmann::json& b = r.bridge["metrics"];
  EXPECT_EQ(b["motion_service"], "ai");  // arm mode releases nothing
  EXPECT_EQ(b["commands_received"], 0);  // nothing on rt/lowcmd
  EXPECT_GT(b["arm_sdk_received"].get<long>(), 3000);
  EXPECT_EQ(b["fell"], false) << r.bridge_log;
  const nlohmann::json& tr = r.deploy["metrics"]["tracking_error_rad"];
  std::printf("arm mode tracking RMS: arms %.4f rad, waist %.4f rad\n", tr["arms"]["rms"].get<double>(),
              tr["waist"]["rms"].get<double>());
  EXPECT_LT(tr["arms"]["rms"].get<double>(), 0.08) << tr.dump();
  EXPECT_LT(tr["waist"]["rms"].get<double>(), 0.10) << tr.dump();
  // The end lets go over 2 s: the weight falls from 1 to 0.
  const io::NpzFile rec = io::read_npz(dir / "rec.npz");
  const std::vector<double> w = rec.at("arm_weight").to_doubles(), phase = rec.at("phase").to_doubles();
  ASSERT_GT(w.size(), 100u);
  EXPECT_DOUBLE_EQ(w.back(), 0.0);
  double max_stream = 0;
  for (size_t t = 0; t < w.size(); ++t)
    if (phase[t] == static_cast<int>(Phase::kStream)) max_stream = std::max(max_stream, w[t]);
  EXPECT_DOUBLE_EQ(max_stream, 1.0);
}

TEST(DeployOverBridge, DryRunSendsNothing) {
  const fs::path dir = sh::testing::temp_dir("deploy_dry");
  const fs::path arms = write_arm_motion(dir, 2.0);
  Process bridge("socialhumanoid-sim-bridge", {"--domain", "154", "--iface", "lo", "--duration", "12", "--report",
                                               (dir / "bridge.json").string()}, dir / "bridge.log");
  const auto d = sh::testing::run_tool("socialhumanoid-deploy", {"--domain", "154", "--iface", "lo", "--autostart", "--quiet",
                                                                 "--dry-run", "--ramp", "1", "--refs", arms.string(),
                                                                 "--report", (dir / "deploy.json").string()});
  EXPECT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(bridge.wait(60), 0);
  const nlohmann::json dj = read_json(dir / "deploy.json"), bj = read_json(dir / "bridge.json");
  EXPECT_EQ(dj["metrics"]["commands_written"], 0);
  EXPECT_GT(dj["metrics"]["writer_periods"].get<long>(), 2000);
  EXPECT_GT(dj["metrics"]["states_received"].get<long>(), 2000);
  EXPECT_EQ(bj["metrics"]["commands_received"], 0);
  EXPECT_EQ(bj["metrics"]["motion_service"], "ai");  // a dry run releases nothing
}

TEST(DeployOverBridge, AnotherG1VariantIsRefusedBeforeAnyCommand) {
  const fs::path dir = sh::testing::temp_dir("deploy_variant");
  const fs::path arms = write_arm_motion(dir, 2.0);
  Process bridge("socialhumanoid-sim-bridge", {"--domain", "155", "--iface", "lo", "--lockstep", "--mode-machine", "6",
                                               "--duration", "1", "--report", (dir / "bridge.json").string()},
                 dir / "bridge.log");
  const auto d = sh::testing::run_tool("socialhumanoid-deploy", {"--domain", "155", "--iface", "lo", "--autostart", "--quiet",
                                                                 "--refs", arms.string(), "--record",
                                                                 (dir / "rec.npz").string()});
  EXPECT_EQ(d.exit_code, 1);
  EXPECT_NE(d.err.find("mode_machine 6"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("--any-variant"), std::string::npos) << d.err;
  EXPECT_FALSE(fs::exists(dir / "rec.npz"));
  bridge.signal(SIGINT);
  EXPECT_EQ(bridge.wait(30), 0);
  const nlohmann::json bj = read_json(dir / "bridge.json");
  EXPECT_EQ(bj["metrics"]["commands_received"], 0);
}

TEST(DeployTool, BadInputIsRefusedByName) {
  const fs::path dir = sh::testing::temp_dir("deploy_bad");
  auto r = sh::testing::run_tool("socialhumanoid-deploy", {"--refs", (dir / "missing.npz").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.npz: no such file or folder"), std::string::npos) << r.err;
  r = sh::testing::run_tool("socialhumanoid-deploy", {"--text", "hi", "--refs", (dir / "x.npz").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("exactly one source"), std::string::npos) << r.err;
  r = sh::testing::run_tool("socialhumanoid-deploy", {"--text", "hi", "--mode", "legs"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--mode"), std::string::npos) << r.err;
  r = sh::testing::run_tool("socialhumanoid-deploy", {"--text", "hi", "--emotion", "sulky"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("sulky"), std::string::npos) << r.err;
  // No robot on the domain: a clear error after --wait-state, nothing written.
  const fs::path arms = write_arm_motion(dir, 1.0);
  r = sh::testing::run_tool("socialhumanoid-deploy", {"--refs", arms.string(), "--domain", "156", "--iface", "lo",
                                                      "--wait-state", "0.5", "--record", (dir / "rec.npz").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no LowState on rt/lowstate (domain 156, interface lo)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "rec.npz"));
}

TEST(DeployOverBridge, ARecordingReplaysTheReferencesItTracked) {
  const fs::path dir = sh::testing::temp_dir("deploy_replay");
  const fs::path arms = write_arm_motion(dir, 3.0);
  const PairRun first = deploy_against_bridge(dir, 157, {"--refs", arms.string(), "--ramp", "1"}, {}, 60);
  ASSERT_EQ(first.deploy_code, 0) << first.deploy_log;
  const Recording rec = read_recording(dir / "rec.npz");
  long streamed = 0;  // writer periods (500 Hz) in the stream phase: one reference frame per 10
  for (int p : rec.phase) streamed += p == static_cast<int>(Phase::kStream);
  EXPECT_NEAR(rec.references.frames(), streamed / 10.0, 3.0);
  // Every control tick of the stream is logged, none skipped (the writer's rows can miss one).
  const std::vector<double> ticks = sh::io::read_npz(dir / "rec.npz").at("stream_tick").to_doubles();
  ASSERT_GT(ticks.size(), 100u);
  for (size_t i = 1; i < ticks.size(); ++i) ASSERT_EQ(ticks[i], ticks[i - 1] + 1) << "at stream tick " << i;
  fs::rename(dir / "rec.npz", dir / "first.npz");
  const PairRun again = deploy_against_bridge(dir, 158, {"--replay", (dir / "first.npz").string(), "--ramp", "1"}, {}, 60);
  ASSERT_EQ(again.deploy_code, 0) << again.deploy_log;
  EXPECT_EQ(again.deploy["metrics"]["stop_reason"], "references done");
  EXPECT_EQ(again.bridge["metrics"]["fell"], false);
  // The replay tracked the same references: after its own 1 s blend in, frame for frame.
  const control::ReferenceMotion& a = rec.references;
  const control::ReferenceMotion& b = read_recording(dir / "rec.npz").references;
  ASSERT_GT(a.frames(), 150);
  ASSERT_GE(b.frames(), a.frames());
  const int from = 55;
  const double diff = (a.dof_pos.middleRows(from, a.frames() - from) - b.dof_pos.middleRows(from, a.frames() - from))
                          .cwiseAbs().maxCoeff();
  EXPECT_LT(diff, 1e-5);
  const double moved = (a.dof_pos.bottomRows(a.frames() - from).rowwise() - a.dof_pos.row(from)).cwiseAbs().maxCoeff();
  EXPECT_GT(moved, 0.2);  // the comparison is over motion, not a standing pose
}

struct FaultCase {
  const char* name;
  std::vector<std::string> bridge_args;
  const char* fault;
  int domain;  // each its own: ctest runs them side by side
};

void PrintTo(const FaultCase& c, std::ostream* os) { *os << c.name; }

class BridgeFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(BridgeFault, DampingStartsInThePeriodTheFaultIsSeen) {
  const FaultCase& c = GetParam();
  const fs::path dir = sh::testing::temp_dir(std::string("deploy_fault_") + c.name);
  const fs::path arms = write_arm_motion(dir, 10.0);
  const int domain = c.domain;
  const PairRun r = deploy_against_bridge(dir, domain, {"--refs", arms.string(), "--ramp", "1"}, c.bridge_args, 60);
  EXPECT_EQ(r.deploy_code, 3) << r.deploy_log;
  const nlohmann::json& m = r.deploy["metrics"];
  EXPECT_EQ(m["fault"], c.fault) << m.dump(1);
  const double seen = m["fault_time_s"], damped = m["first_damping_s"];
  EXPECT_GE(damped, seen);
  EXPECT_LE(damped - seen, 0.002 + 1e-6);  // within one writer period
  // The fault came while streaming (after the 1 s ramp; the bridge faults at 2.5 s simulated).
  EXPECT_GT(seen, 2.0);
  const Recording rec = read_recording(dir / "rec.npz");
  ASSERT_FALSE(rec.commands.empty());
  size_t first_stop = 0;
  while (first_stop < rec.phase.size() && rec.phase[first_stop] != static_cast<int>(Phase::kStop)) ++first_stop;
  ASSERT_LT(first_stop, rec.phase.size());
  EXPECT_NEAR(rec.time_s[first_stop], damped, 1e-3);
  for (size_t t = first_stop; t < rec.commands.size(); ++t) EXPECT_EQ(rec.commands[t].kp.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GE(rec.time_s.back() - rec.time_s[first_stop], 0.5 - 0.01);  // the damping hold is recorded
}

INSTANTIATE_TEST_SUITE_P(
    Faults, BridgeFault,
    ::testing::Values(FaultCase{"stop_publishing", {"--stop-at", "2.5"}, "stale_state", 160},
                      FaultCase{"corrupt_crc", {"--corrupt-crc-at", "2.5"}, "corrupt_state", 161},
                      FaultCase{"nan_state", {"--nan-at", "2.5"}, "nonfinite_state", 162},
                      FaultCase{"remote_estop", {"--select-at", "2.5"}, "estop", 163}),
    [](const ::testing::TestParamInfo<FaultCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace sh::deploy
