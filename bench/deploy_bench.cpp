// The deploy stack's timing goals (issue 18), each printed as counters:
//  * SpeechToFirstReference: from a 10 s response's speech being ready to its first chunk of
//    G1 references (generator window 0, decode, online retargeting): goal <= 150 ms.
//  * WriterPeriodWhileGenerating: the 500 Hz writer's wake-to-wake period over loopback DDS
//    against the in-process sim bridge (lockstep) during 10 s of streaming, while the 10 s
//    response is generated and retargeted beside it again and again for the whole time (each
//    one streamed after the last): goal p99 within 0.2 ms of 2 ms. speech_to_streamed_ms: from
//    the first response's speech being ready to its first frame in the controller's reference
//    queue, after the producer thread's warm-up (as the deploy tool does it); first_chunk_ms is
//    the pipeline's part of it. The writer asks for SCHED_FIFO; the counter realtime says whether it got it (root or
//    CAP_SYS_NICE).
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

#include "machine_context.h"
#include "sh/body/model.h"
#include "sh/control/g1_gains.h"
#include "sh/control/tsid.h"
#include "sh/core/runtime.h"
#include "sh/deploy/bridge.h"
#include "sh/deploy/deploy.h"
#include "sh/live/response.h"
#include "sh/retarget/config.h"
#include "sh/robot/g1.h"

namespace {

using namespace sh;

// About 10 s of espeak-ng speech.
const char* kResponse =
    "Thank you so much for asking. I think the best part of the trip was the morning by the lake, "
    "when the fog lifted and we could finally see the mountains on the other side of the water, "
    "and everybody just stopped talking for a while.";

struct Shared {
  generate::Generator generator = generate::Generator::load(SH_DEMO_MODEL_DIR);
  live::Utterance speech = live::speak(kResponse, "happiness");
};
Shared& shared() {
  static Shared s;
  return s;
}

void BM_SpeechToFirstReference(benchmark::State& st) {
  Shared& s = shared();
  const live::ResponsePipeline pipeline(s.generator, robot::g1_model(), body::standin_body(), retarget::load_config());
  generate::GenerateOptions go;
  go.emotion = "happiness";
  double first = 0, total = 0;
  int frames = 0;
  for (auto _ : st) {
    const live::ResponseTiming t = pipeline.run(s.speech, go, [](const control::ReferenceMotion&) {});
    first += t.first_chunk_s;
    total += t.total_s;
    frames = t.reference_frames;
  }
  st.counters["speech_s"] = s.speech.duration_s;
  st.counters["first_reference_ms"] = 1e3 * first / st.iterations();
  st.counters["whole_response_s"] = total / st.iterations();
  st.counters["reference_frames"] = frames;
}
BENCHMARK(BM_SpeechToFirstReference)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_WriterPeriodWhileGenerating(benchmark::State& st) {
  Shared& s = shared();
  const robot::RobotModel& model = robot::g1_model();
  const control::JointGains gains = control::g1_gains(model);
  for (auto _ : st) {
    deploy::BridgeOptions bo;
    bo.dds.domain = 205;
    bo.dds.iface = "lo";
    bo.lockstep = true;
    deploy::SimBridge bridge(bo);
    std::atomic<bool> stop_bridge{false};
    std::thread bridge_thread([&] { bridge.run(&stop_bridge); });

    control::TsidController tsid(model, gains);
    deploy::ReferenceFeed feed;
    deploy::DeployOptions d;
    d.dds = {205, "lo"};
    d.autostart = true;
    d.ramp_s = 1.0;
    d.print_status = false;
    d.writer_priority = static_cast<int>(st.range(0));  // 0: no SCHED_FIFO (a user without CAP_SYS_NICE)
    d.max_run_s = 10.0;
    deploy::Deployment deployment(model, tsid, gains, feed, d);
    std::atomic<bool> done{false};
    double speech_ready = -1, first_chunk_ms = -1;
    int responses = 0;
    std::thread producer([&] {
      const live::ResponsePipeline pipeline(s.generator, model, body::standin_body(), retarget::load_config());
      generate::GenerateOptions go;
      go.emotion = "happiness";
      pipeline.warm_up(go);  // as the deploy tool does while it finds and ramps the robot
      while (deployment.phase() != deploy::Phase::kStream && !done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      speech_ready = deploy::host_now();
      while (!done) {  // generation beside the writer for the whole run
        go.seed = static_cast<uint64_t>(responses++);
        const live::ResponseTiming t = pipeline.run(s.speech, go, [&](const control::ReferenceMotion& c) { feed.push(c); });
        if (responses == 1) first_chunk_ms = 1e3 * t.first_chunk_s;
        feed.end_utterance();
      }
      feed.close();
    });
    const deploy::DeployResult r = deployment.run();
    done = true;
    producer.join();
    stop_bridge = true;
    bridge_thread.join();
    st.counters["writer_p50_ms"] = r.writer_period.p50_ms;
    st.counters["writer_p99_ms"] = r.writer_period.p99_ms;
    st.counters["writer_max_ms"] = r.writer_period.max_ms;
    st.counters["p99_minus_2ms"] = r.writer_period.p99_ms - 2.0;
    st.counters["periods"] = r.writer_period.samples;
    st.counters["state_age_p99_ms"] = r.state_age.p99_ms;
    st.counters["realtime"] = r.realtime_scheduling ? 1 : 0;
    st.counters["streamed_s"] = r.streamed_s;
    st.counters["speech_to_streamed_ms"] = 1e3 * (feed.first_fed_host_s() - speech_ready);
    st.counters["responses_generated"] = responses;
    st.counters["first_chunk_ms"] = first_chunk_ms;  // of those, the pipeline's own part
  }
}
BENCHMARK(BM_WriterPeriodWhileGenerating)->ArgName("fifo_priority")->Arg(0)->Arg(80)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  sh::init_process(2);
  benchmark::Initialize(&argc, argv);
  sh::bench::add_machine_context();
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
