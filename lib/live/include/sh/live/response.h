// One spoken response to robot references, streamed: the generator makes a window as soon as its
// audio (plus the look-ahead) is in, the window's frames are decoded and retargeted at once, and
// every new chunk of 50 Hz references goes to the sink while the rest is still being made. The
// audio is fed in `audio_chunk_s` pieces so that the first window does not wait for the whole
// utterance's generation. The sink runs on the caller's thread (a ReferenceFeed's push is the
// usual one); the last chunk carries the retargeter's transition back to the standing pose.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sh/body/model.h"
#include "sh/control/reference.h"
#include "sh/generate/generator.h"
#include "sh/retarget/config.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/model.h"

namespace sh::live {

struct Utterance {
  std::vector<float> audio_16k;  // mono
  double duration_s = 0;
  double synthesis_s = 0;        // speech synthesis time (0 for a given wav)
};

// espeak-ng speech of `text` with the prosody the synthetic corpus gives `emotion` (a BEAT2
// emotion name), at 16 kHz. sh::Error("--emotion") for an unknown name.
Utterance speak(const std::string& text, const std::string& emotion, const std::string& voice = "en-us");
// A wav file (any rate, mono or stereo) at 16 kHz mono.
Utterance load_speech(const std::string& wav_path);

struct ResponseTiming {
  double first_chunk_s = -1;  // from the call (speech ready) to the first chunk handed to the sink
  double total_s = 0;         // the whole response's generation and retargeting
  double generate_s = 0, retarget_s = 0;
  int windows = 0, reference_frames = 0;
};

class ResponsePipeline {
 public:
  // Everything stays owned by the caller and outlives the pipeline.
  ResponsePipeline(const generate::Generator& generator, const robot::RobotModel& robot,
                   const body::BodyModel& body, const retarget::RetargetConfig& config);

  // Runs `seconds` of silence through the pipeline on the calling thread and drops the output:
  // the first response on a fresh thread otherwise pays its allocator arena, libtorch's and
  // oneDNN's per-thread set-up (measured: up to 244 ms to the first chunk instead of 21-74 ms).
  // Call it on the thread that will answer, before the speech is ready.
  void warm_up(const generate::GenerateOptions& options, double seconds = 5.0) const;

  // One response, on the calling thread. sink(chunk): references at 50 Hz, in order.
  ResponseTiming run(const Utterance& speech, const generate::GenerateOptions& options,
                     const std::function<void(const control::ReferenceMotion&)>& sink,
                     double audio_chunk_s = 0.5) const;

 private:
  const generate::Generator& generator_;
  const robot::RobotModel& robot_;
  const body::BodyModel& body_;
  retarget::RetargetConfig config_;
};

// Frames [begin, end) of a retargeter's output as references (fps kept).
control::ReferenceMotion to_reference(const retarget::RobotMotion& motion, int begin = 0, int end = -1);

}  // namespace sh::live
