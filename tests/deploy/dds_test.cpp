// CycloneDDS on loopback inside one process: the newest-sample reader, CRC rejection, and the
// MotionSwitcher release against the bridge's service. Every test has its own domain, so tests
// running side by side never hear each other.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "sh/deploy/dds.h"
#include "sh/deploy/motion_switcher.h"
#include "sh/deploy/wire.h"

namespace sh::deploy {
namespace {

template <class F>
bool wait_until(F done, double seconds) {
  const double end = host_now() + seconds;
  while (host_now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

LowStateMsg state_with_tick(uint32_t tick) {
  robot::LowState s;
  s.q = Eigen::VectorXd::Constant(29, 0.1);
  s.dq = Eigen::VectorXd::Zero(29);
  s.tick = tick;
  s.mode_machine = 5;
  LowStateMsg m;
  pack_low_state(s, LowStateExtras{}, &m);
  return m;
}

TEST(Dds, LatestReaderKeepsTheNewestValidSampleWithItsReceiveTime) {
  Participant p({201, "lo", 60});  // Cyclone's threads SCHED_FIFO where permitted
  Writer<LowStateMsg> w(p, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate");
  LatestReader<LowStateMsg> r(p, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate",
                              [](const LowStateMsg& m) { return crc_ok(m); });
  ASSERT_TRUE(wait_until([&] { return w.matched() > 0; }, 5.0));
  const double before = host_now();
  for (uint32_t t = 1; t <= 20; ++t) ASSERT_TRUE(w.write(state_with_tick(t)));
  ASSERT_TRUE(wait_until([&] { return r.count() == 20; }, 5.0)) << r.count();
  LowStateMsg got;
  double received = 0;
  ASSERT_TRUE(r.latest(&got, &received));
  EXPECT_EQ(got.tick, 20u);
  EXPECT_GE(received, before);
  EXPECT_LE(received, host_now());
  // A corrupt CRC is counted and not kept.
  LowStateMsg bad = state_with_tick(21);
  bad.crc ^= 1u;
  for (int k = 0; k < 3; ++k) w.write(bad);
  ASSERT_TRUE(wait_until([&] { return r.rejected() == 3; }, 5.0));
  EXPECT_EQ(r.rejected_in_a_row(), 3);
  r.latest(&got);
  EXPECT_EQ(got.tick, 20u);
  w.write(state_with_tick(22));
  ASSERT_TRUE(wait_until([&] { return r.count() == 21; }, 5.0));
  EXPECT_EQ(r.rejected_in_a_row(), 0);
}

TEST(Dds, MotionSwitcherReleaseLoopEndsWithNoActiveMode) {
  Participant p({202, "lo"});
  std::string changed = "unset";
  MotionSwitcherService service(p, "ai", [&](const std::string& m) { changed = m; });
  MotionSwitcherClient client(p);
  std::string name;
  const RpcReply reply = client.check_mode(5.0, &name);
  ASSERT_TRUE(reply.answered);
  EXPECT_EQ(reply.code, 0);
  EXPECT_EQ(name, "ai");
  EXPECT_EQ(client.release(5.0, 3, 0.05), "released motion service 'ai'");
  EXPECT_EQ(service.mode(), "");
  EXPECT_EQ(changed, "");
  EXPECT_EQ(client.release(5.0, 3, 0.05), "no motion service active");
  EXPECT_EQ(client.call(kApiSelectMode, "{\"name\": \"normal\"}", 5.0).code, 0);
  EXPECT_EQ(service.mode(), "normal");
  EXPECT_NE(client.call(4242, "{}", 5.0).code, 0);  // an unknown api is an error
  EXPECT_GE(service.requests(), 6);
}

TEST(Dds, NoMotionSwitcherIsReportedAfterTheTimeout) {
  Participant p({203, "lo"});
  MotionSwitcherClient client(p);
  const double t0 = host_now();
  const std::string what = client.release(0.3, 1, 0.0);
  EXPECT_NE(what.find("no MotionSwitcher answered"), std::string::npos) << what;
  EXPECT_LT(host_now() - t0, 2.0);
}

TEST(Dds, BadDomainOrInterfaceIsAClearError) {
  EXPECT_THROW(Participant({231, "lo"}), std::runtime_error);
  try {
    Participant p({204, "no-such-nic0"});
    FAIL() << "an unknown interface was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-nic0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sh::deploy
