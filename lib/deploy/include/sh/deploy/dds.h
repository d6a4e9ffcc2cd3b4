// CycloneDDS (C API, 0.10.2) as the deploy tool and the bridge use it: one participant on a
// domain and network interface, writers, and readers that keep the newest sample with the host
// time it arrived.
//
// Configuration: the robot is domain 0 on the NIC wired to 192.168.123.x; unitree_mujoco's
// simulator uses domain 1 on "lo". The interface goes into Cyclone's XML configuration
// (General/Interfaces/NetworkInterface); on "lo", which has no multicast, discovery is unicast to
// 127.0.0.1 with automatic participant indices, so any number of processes on one host find each
// other. Shared memory (iceoryx) stays off: it needs a RouDi daemon and adds nothing at 500 Hz.
// Default QoS everywhere, as Unitree's SDKs; readers keep the last sample only.
//
// Readers deliver on Cyclone's receive thread through on_data_available; the callback copies
// the sample out, so nothing DDS-owned outlives it.
#pragma once

#include <dds/dds.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>

namespace sh::deploy {

struct DdsOptions {
  int domain = 0;     // 0: the robot; 0..230
  std::string iface;  // network interface name ("eth0", "lo"); empty: Cyclone's choice
  // SCHED_FIFO priority of Cyclone's receive and delivery threads (0: the default scheduling).
  // Applied only where this process may use it (set_realtime's test); a starved receive thread
  // makes fresh states look stale.
  int realtime_priority = 0;
};

// A fixed-rate loop's clock: wait() sleeps to the next period's absolute time on CLOCK_MONOTONIC
// (clock_nanosleep TIMER_ABSTIME), so a late wake-up does not shift the periods after it.
class PeriodClock {
 public:
  explicit PeriodClock(double period_s);
  void wait();

 private:
  timespec next_{};
  long period_ns_;
};

// SCHED_FIFO at `priority` for the calling thread, pinned to `cpu` (-1: not pinned); false when
// not permitted (no CAP_SYS_NICE or RLIMIT_RTPRIO too low) or priority <= 0.
bool set_realtime(int priority, int cpu = -1);
// Whether a thread of this process may run SCHED_FIFO at `priority` (tried on a short thread).
bool realtime_permitted(int priority);

// The host clock every receive time and age is measured on [s] (steady, monotonic).
inline double host_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Cyclone's XML for these options (what CYCLONEDDS_URI would hold); the thread scheduling is in it
// only when `realtime` is true.
std::string cyclone_config(const DdsOptions& options, bool realtime = false);

class Participant {
 public:
  // Throws std::runtime_error with Cyclone's message (e.g. an unknown interface).
  explicit Participant(const DdsOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  dds_entity_t handle() const { return participant_; }
  const DdsOptions& options() const { return options_; }

 private:
  DdsOptions options_;
  dds_entity_t domain_ = 0, participant_ = 0;
};

// A topic and its writer. T is an idlc-generated struct; desc its descriptor.
class RawWriter {
 public:
  RawWriter(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;
  bool write(const void* sample);  // false when Cyclone refused it
  int matched() const;             // readers currently matched
  const std::string& topic() const { return topic_; }

 private:
  dds_entity_t topic_entity_ = 0, writer_ = 0;
  std::string topic_;
};

template <class T>
class Writer : public RawWriter {
 public:
  Writer(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic) : RawWriter(p, desc, topic) {}
  bool write(const T& sample) { return RawWriter::write(&sample); }
};

// A topic and its reader; `on_sample(sample, host_time)` for every valid sample, on Cyclone's
// thread. The sample is DDS-owned memory: copy what is needed.
class RawReader {
 public:
  using Callback = std::function<void(const void* sample, double received)>;
  RawReader(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic, Callback on_sample);
  ~RawReader();  // stops the callbacks before returning
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;
  const std::string& topic() const { return topic_; }
  void take_all();  // called by the listener

 private:
  dds_entity_t topic_entity_ = 0, reader_ = 0;
  dds_listener_t* listener_ = nullptr;
  std::string topic_;
  Callback on_sample_;
};

// A reader of a fixed-size message (no strings or sequences) that keeps the newest sample.
template <class T>
class LatestReader {
 public:
  // `accept` (may be empty) decides whether a sample is kept (e.g. its CRC); rejected ones are
  // counted. `on_sample` (may be empty) runs after a sample is kept, on Cyclone's thread.
  LatestReader(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic,
               std::function<bool(const T&)> accept = {}, std::function<void(const T&, double)> on_sample = {})
      : accept_(std::move(accept)), on_sample_(std::move(on_sample)),
        reader_(p, desc, topic, [this](const void* s, double t) { store(*static_cast<const T*>(s), t); }) {}

  // The newest kept sample and its host receive time; false before the first.
  bool latest(T* sample, double* received = nullptr) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (count_ == 0) return false;
    std::memcpy(sample, &sample_, sizeof(T));
    if (received) *received = received_;
    return true;
  }
  long count() const { return count_.load(); }        // samples kept
  long rejected() const { return rejected_.load(); }  // samples `accept` refused
  long rejected_in_a_row() const { return rejected_run_.load(); }

 private:
  void store(const T& s, double t) {
    if (accept_ && !accept_(s)) {
      ++rejected_;
      ++rejected_run_;
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::memcpy(&sample_, &s, sizeof(T));
      received_ = t;
      ++count_;
    }
    rejected_run_ = 0;
    if (on_sample_) on_sample_(s, t);
  }
  std::function<bool(const T&)> accept_;
  std::function<void(const T&, double)> on_sample_;
  mutable std::mutex mutex_;
  T sample_{};
  double received_ = 0;
  std::atomic<long> count_{0}, rejected_{0}, rejected_run_{0};
  RawReader reader_;  // last: its callbacks use the members above, and it stops them first
};

}  // namespace sh::deploy
