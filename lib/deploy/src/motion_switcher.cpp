// The MotionSwitcher RPC client and the bridge's service (motion_switcher.h).
#include "sh/deploy/motion_switcher.h"

#include <atomic>
#include <chrono>
#include <map>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "unitree_api.h"

namespace sh::deploy {

const char* const kMotionSwitcherRequestTopic = "rt/api/motion_switcher/request";
const char* const kMotionSwitcherResponseTopic = "rt/api/motion_switcher/response";

namespace {

using Request = unitree_api_msg_dds__Request_;
using Response = unitree_api_msg_dds__Response_;

int64_t fresh_id() {
  static std::atomic<int64_t> last{0};
  int64_t id = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  int64_t prev = last.load();
  while (id <= prev || !last.compare_exchange_weak(prev, id)) id = prev + 1;
  return id;
}

std::string json_string(const std::string& data, const char* key) {
  const nlohmann::json j = nlohmann::json::parse(data, nullptr, false);
  if (j.is_object() && j.contains(key) && j[key].is_string()) return j[key].get<std::string>();
  return {};
}

}  // namespace

struct MotionSwitcherClient::Impl {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<int64_t, RpcReply> replies;  // by request id
  Writer<Request> requests;
  RawReader responses;
  Impl(Participant& p)
      : requests(p, &unitree_api_msg_dds__Request__desc, kMotionSwitcherRequestTopic),
        responses(p, &unitree_api_msg_dds__Response__desc, kMotionSwitcherResponseTopic,
                  [this](const void* s, double) {
                    const auto* r = static_cast<const Response*>(s);
                    RpcReply reply{true, r->header.status.code, r->data ? r->data : ""};
                    std::lock_guard<std::mutex> lock(mutex);
                    replies[r->header.identity.id] = reply;
                    cv.notify_all();
                  }) {}
};

MotionSwitcherClient::MotionSwitcherClient(Participant& p) : impl_(std::make_unique<Impl>(p)) {}
MotionSwitcherClient::~MotionSwitcherClient() = default;

RpcReply MotionSwitcherClient::call(int64_t api_id, const std::string& parameter, double timeout_s) {
  Request req{};
  req.header.identity.id = fresh_id();
  req.header.identity.api_id = api_id;
  req.parameter = const_cast<char*>(parameter.c_str());
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout_s));
  // A request written before the service's reader is matched is lost: resend until answered.
  std::unique_lock<std::mutex> lock(impl_->mutex);
  while (std::chrono::steady_clock::now() < deadline) {
    lock.unlock();
    impl_->requests.write(req);
    lock.lock();
    const auto retry = std::min<std::chrono::steady_clock::time_point>(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
    if (impl_->cv.wait_until(lock, retry, [&] { return impl_->replies.count(req.header.identity.id) > 0; })) {
      RpcReply r = impl_->replies[req.header.identity.id];
      impl_->replies.erase(req.header.identity.id);
      return r;
    }
  }
  return {};
}

RpcReply MotionSwitcherClient::check_mode(double timeout_s, std::string* name) {
  RpcReply r = call(kApiCheckMode, "{}", timeout_s);
  if (name) *name = r.answered ? json_string(r.data, "name") : "";
  return r;
}

std::string MotionSwitcherClient::release(double timeout_s, int attempts, double pause_s) {
  std::string name;
  RpcReply r = check_mode(timeout_s, &name);
  if (!r.answered) return "no MotionSwitcher answered within " + std::to_string(timeout_s) + " s (a simulator, or the robot in debug mode)";
  if (name.empty()) return "no motion service active";
  const std::string first = name;
  for (int k = 0; k < attempts && !name.empty(); ++k) {
    call(kApiReleaseMode, "{}", timeout_s);
    std::this_thread::sleep_for(std::chrono::duration<double>(k == 0 ? std::min(pause_s, 0.2) : pause_s));
    check_mode(timeout_s, &name);
  }
  if (!name.empty()) throw std::runtime_error("the robot's motion service '" + name + "' stays active after " + std::to_string(attempts) + " releases");
  return "released motion service '" + first + "'";
}

struct MotionSwitcherService::Impl {
  mutable std::mutex mutex;
  std::string mode;
  std::function<void(const std::string&)> on_change;
  std::atomic<long> requests{0};
  Writer<Response> responses;
  RawReader reader;
  Impl(Participant& p, std::string m, std::function<void(const std::string&)> cb)
      : mode(std::move(m)), on_change(std::move(cb)),
        responses(p, &unitree_api_msg_dds__Response__desc, kMotionSwitcherResponseTopic),
        reader(p, &unitree_api_msg_dds__Request__desc, kMotionSwitcherRequestTopic,
               [this](const void* s, double) { answer(*static_cast<const Request*>(s)); }) {}

  void answer(const Request& req) {
    ++requests;
    std::string data = "{}", changed;
    bool change = false;
    int code = 0;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (req.header.identity.api_id == kApiCheckMode) {
        data = nlohmann::json{{"form", "0"}, {"name", mode}}.dump();
      } else if (req.header.identity.api_id == kApiReleaseMode) {
        change = !mode.empty();
        mode.clear();
      } else if (req.header.identity.api_id == kApiSelectMode) {
        const std::string name = json_string(req.parameter ? req.parameter : "", "name");
        change = name != mode;
        mode = name;
      } else {
        code = 3104;  // unknown api (any non-zero code is an error to the SDK)
      }
      changed = mode;
    }
    if (change && on_change) on_change(changed);
    Response resp{};
    resp.header.identity = req.header.identity;
    resp.header.status.code = code;
    resp.data = const_cast<char*>(data.c_str());
    responses.write(resp);
  }
};

MotionSwitcherService::MotionSwitcherService(Participant& p, std::string initial_mode,
                                             std::function<void(const std::string&)> on_change)
    : impl_(std::make_unique<Impl>(p, std::move(initial_mode), std::move(on_change))) {}
MotionSwitcherService::~MotionSwitcherService() = default;
std::string MotionSwitcherService::mode() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->mode;
}
long MotionSwitcherService::requests() const { return impl_->requests.load(); }

}  // namespace sh::deploy

