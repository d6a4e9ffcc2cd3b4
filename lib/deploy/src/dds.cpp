// CycloneDDS participant, writers and readers (dds.h).
#include "sh/deploy/dds.h"

#include <pthread.h>
#include <sched.h>

#include <cctype>
#include <cmath>
#include <thread>
#include <stdexcept>

namespace sh::deploy {

namespace {

[[noreturn]] void fail(const std::string& what, dds_return_t rc) {
  throw std::runtime_error("DDS: " + what + ": " + dds_strretcode(rc));
}

void on_data_available(dds_entity_t, void* arg) { static_cast<RawReader*>(arg)->take_all(); }

}  // namespace

PeriodClock::PeriodClock(double period_s) : period_ns_(std::lround(period_s * 1e9)) {
  clock_gettime(CLOCK_MONOTONIC, &next_);
}

void PeriodClock::wait() {
  next_.tv_nsec += period_ns_;
  while (next_.tv_nsec >= 1000000000L) {
    next_.tv_nsec -= 1000000000L;
    ++next_.tv_sec;
  }
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_, nullptr);
}

bool set_realtime(int priority, int cpu) {
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  }
  sched_param sp{};
  sp.sched_priority = priority;
  return priority > 0 && pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

bool realtime_permitted(int priority) {
  bool ok = false;
  std::thread([&] { ok = set_realtime(priority); }).join();
  return ok;
}

std::string cyclone_config(const DdsOptions& o, bool realtime) {
  std::string xml = "<CycloneDDS><Domain id=\"any\"><General>";
  if (!o.iface.empty()) xml += "<Interfaces><NetworkInterface name=\"" + o.iface + "\"/></Interfaces>";
  xml += "</General>";
  if (o.iface == "lo") {
    // No multicast on loopback: unicast discovery of the participants on this host.
    xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
           "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";
  }
  if (realtime) {
    // One receive thread ("recv"; Cyclone rejects settings for its per-socket recvUC / recvMC).
    xml += "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal><Threads>";
    for (const char* name : {"recv", "dq.user", "dq.builtins", "tev"})
      xml += std::string("<Thread name=\"") + name + "\"><Scheduling><Class>realtime</Class><Priority>" +
             std::to_string(o.realtime_priority) + "</Priority></Scheduling></Thread>";
    xml += "</Threads>";
  }
  xml += "<SharedMemory><Enable>false</Enable></SharedMemory></Domain></CycloneDDS>";
  return xml;
}

Participant::Participant(const DdsOptions& o) : options_(o) {
  if (o.domain < 0 || o.domain > 230) throw std::runtime_error("DDS: domain " + std::to_string(o.domain) + " is outside 0..230");
  for (char c : o.iface)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == ':'))
      throw std::runtime_error("DDS: '" + o.iface + "' is not a network interface name");
  const std::string xml = cyclone_config(o, o.realtime_priority > 0 && realtime_permitted(o.realtime_priority));
  domain_ = dds_create_domain(static_cast<dds_domainid_t>(o.domain), xml.c_str());
  // Another Participant of this process on the same domain shares it (Cyclone keeps one).
  if (domain_ < 0 && domain_ != DDS_RETCODE_PRECONDITION_NOT_MET)
    fail("domain " + std::to_string(o.domain) + (o.iface.empty() ? "" : " on interface '" + o.iface + "'"), domain_);
  if (domain_ < 0) domain_ = 0;
  participant_ = dds_create_participant(static_cast<dds_domainid_t>(o.domain), nullptr, nullptr);
  if (participant_ < 0)
    fail("participant on domain " + std::to_string(o.domain) + (o.iface.empty() ? "" : " (interface '" + o.iface + "')"),
         participant_);
}

Participant::~Participant() {
  dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
}

RawWriter::RawWriter(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic) : topic_(topic) {
  topic_entity_ = dds_create_topic(p.handle(), desc, topic.c_str(), nullptr, nullptr);
  if (topic_entity_ < 0) fail("topic " + topic, topic_entity_);
  writer_ = dds_create_writer(p.handle(), topic_entity_, nullptr, nullptr);
  if (writer_ < 0) fail("writer of " + topic, writer_);
}

RawWriter::~RawWriter() { dds_delete(writer_); }

bool RawWriter::write(const void* sample) { return dds_write(writer_, sample) == DDS_RETCODE_OK; }

int RawWriter::matched() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(writer_, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

RawReader::RawReader(Participant& p, const dds_topic_descriptor_t* desc, const std::string& topic, Callback cb)
    : topic_(topic), on_sample_(std::move(cb)) {
  topic_entity_ = dds_create_topic(p.handle(), desc, topic.c_str(), nullptr, nullptr);
  if (topic_entity_ < 0) fail("topic " + topic, topic_entity_);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  listener_ = dds_create_listener(this);
  dds_lset_data_available(listener_, on_data_available);
  reader_ = dds_create_reader(p.handle(), topic_entity_, qos, listener_);
  dds_delete_qos(qos);
  if (reader_ < 0) fail("reader of " + topic, reader_);
}

RawReader::~RawReader() {
  // Deleting the reader waits for a listener call in progress and stops further ones.
  dds_delete(reader_);
  dds_delete_listener(listener_);
}

void RawReader::take_all() {
  void* samples[8] = {};
  dds_sample_info_t infos[8];
  for (;;) {
    const dds_return_t n = dds_take(reader_, samples, infos, 8, 8);
    if (n <= 0) break;
    const double t = host_now();
    for (int i = 0; i < n; ++i)
      if (infos[i].valid_data && on_sample_) on_sample_(samples[i], t);
    dds_return_loan(reader_, samples, n);
    if (n < 8) break;
  }
}

}  // namespace sh::deploy
