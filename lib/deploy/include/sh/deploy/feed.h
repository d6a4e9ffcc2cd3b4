// The references a deploy streams, handed from the threads that make them (a file reader, the
// live speech -> generation -> retargeting pipeline) to the 50 Hz control thread.
//
// Producers append whole utterances or chunks as they come; the control thread moves frames into
// its ReferenceQueue just in time (when less than lead_s is buffered there, chunk_s at a time), as
// the simulated closed loop streams a clip, so a producer running ahead of real time does not
// look like a late generator to the queue (whose jump logic is for one that falls behind).
// end_utterance() marks a speech boundary: the queue drains, blends to the standing pose and
// the next utterance starts after gap_s. close() says nothing more will come.
#pragma once

#include <deque>
#include <mutex>

#include "sh/control/reference.h"

namespace sh::deploy {

class ReferenceFeed {
 public:
  ReferenceFeed(double fps = 50.0, double chunk_s = 2.0, double lead_s = 0.3, double gap_s = 1.0);

  // Producer side (any thread). Frames must be at the feed's fps (std::invalid_argument).
  void push(const control::ReferenceMotion& chunk);
  void end_utterance();
  void close();

  // Control thread, once per tick at time `now` [s]: moves frames into the queue when due.
  // Returns the frames moved.
  int feed(control::ReferenceQueue* queue, double now);
  // Closed, everything handed over, and the queue back at the standing pose.
  bool finished(const control::ReferenceQueue& queue) const;
  double pending_s() const;  // frames waiting here [s]
  long frames_in() const;    // frames ever pushed
  double first_fed_host_s() const;  // host_now() when frames first moved to the queue; -1 before

 private:
  struct Item {
    control::RefFrame frame;
    bool utterance_end = false;  // a boundary after this frame
  };
  mutable std::mutex mutex_;
  std::deque<Item> items_;
  double fps_, chunk_s_, lead_s_, gap_s_;
  bool closed_ = false;
  double hold_until_ = -1;  // no frames before this time (the gap after an utterance)
  long frames_in_ = 0;
  double first_fed_host_ = -1;
};

}  // namespace sh::deploy
