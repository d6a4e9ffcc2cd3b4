// Unitree's MotionSwitcher service over DDS: before low-level commands the robot's own motion
// service (locomotion, balance) must be released (unitree_sdk2 g1 low-level examples,
// review-robot.md 3.1).
//
// The RPC is a Request_ on rt/api/motion_switcher/request (header.identity.id: a fresh id,
// api_id: 1001 CheckMode, 1002 SelectMode, 1003 ReleaseMode; parameter: JSON) answered by a
// Response_ on .../response with the same identity and a JSON `data`; CheckMode's data names the
// active mode ({"name": "ai", ...}; "" = none). The client loops CheckMode / ReleaseMode until
// no mode is active, as the SDK examples do. unitree_mujoco implements no such service; the
// bridge here runs MotionSwitcherService, which answers like the robot.
#pragma once

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "sh/deploy/dds.h"

namespace sh::deploy {

constexpr int64_t kApiCheckMode = 1001, kApiSelectMode = 1002, kApiReleaseMode = 1003;
extern const char* const kMotionSwitcherRequestTopic;   // "rt/api/motion_switcher/request"
extern const char* const kMotionSwitcherResponseTopic;  // "rt/api/motion_switcher/response"

struct RpcReply {
  bool answered = false;  // false: no response within the timeout
  int code = 0;           // header.status.code (0 = success)
  std::string data;       // JSON
};

class MotionSwitcherClient {
 public:
  explicit MotionSwitcherClient(Participant& p);
  ~MotionSwitcherClient();
  RpcReply call(int64_t api_id, const std::string& parameter, double timeout_s);
  // The active mode's name ("" = released); answered = false when no service replied.
  RpcReply check_mode(double timeout_s, std::string* name);
  // CheckMode / ReleaseMode until no mode is active, at most `attempts` releases with
  // `pause_s` between them (the SDK waits 5 s). Returns what happened, in words, or throws
  // std::runtime_error when the service answers but the mode stays active.
  std::string release(double timeout_s = 5.0, int attempts = 5, double pause_s = 5.0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The service end, for the bridge: CheckMode answers the current mode name, ReleaseMode clears
// it (and calls on_release), SelectMode sets it from {"name": ...}.
class MotionSwitcherService {
 public:
  MotionSwitcherService(Participant& p, std::string initial_mode, std::function<void(const std::string&)> on_change = {});
  ~MotionSwitcherService();
  std::string mode() const;
  long requests() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::deploy
