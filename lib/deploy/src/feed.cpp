// Just-in-time hand-over of reference frames to the control thread (feed.h).
#include "sh/deploy/feed.h"

#include "sh/deploy/dds.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sh::deploy {

ReferenceFeed::ReferenceFeed(double fps, double chunk_s, double lead_s, double gap_s)
    : fps_(fps), chunk_s_(chunk_s), lead_s_(lead_s), gap_s_(gap_s) {}

void ReferenceFeed::push(const control::ReferenceMotion& m) {
  if (std::abs(m.fps - fps_) > 1e-9) throw std::invalid_argument("ReferenceFeed: frames must be at the control rate");
  std::lock_guard<std::mutex> lock(mutex_);
  for (int i = 0; i < m.frames(); ++i) {
    Item it;
    it.frame.q = m.dof_pos.row(i).transpose();
    it.frame.dq = m.dof_vel.row(i).transpose();
    it.frame.root_pos = m.root_pos.row(i).transpose();
    it.frame.root_rot = m.root_rot.row(i).transpose();
    items_.push_back(std::move(it));
  }
  frames_in_ += m.frames();
}

void ReferenceFeed::end_utterance() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!items_.empty()) items_.back().utterance_end = true;
}

void ReferenceFeed::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
}

int ReferenceFeed::feed(control::ReferenceQueue* queue, double now) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (now < hold_until_ || items_.empty()) return 0;
  const int lead = std::max(1, static_cast<int>(std::lround(lead_s_ * fps_)));
  if (queue->buffered() >= lead) return 0;
  // A boundary waits until the queue has played what it holds and left to the standing pose.
  const int chunk = std::max(1, static_cast<int>(std::lround(chunk_s_ * fps_)));
  control::ReferenceMotion m;
  m.fps = fps_;
  int k = 0;
  while (k < chunk && k < static_cast<int>(items_.size())) {
    if (items_[k++].utterance_end) break;
  }
  const int n = static_cast<int>(items_.front().frame.q.size());
  m.dof_pos.resize(k, n);
  m.dof_vel.resize(k, n);
  m.root_pos.resize(k, 3);
  m.root_rot.resize(k, 4);
  bool boundary = false;
  for (int i = 0; i < k; ++i) {
    const Item& it = items_.front();
    m.dof_pos.row(i) = it.frame.q.transpose();
    m.dof_vel.row(i) = it.frame.dq.transpose();
    m.root_pos.row(i) = it.frame.root_pos.transpose();
    m.root_rot.row(i) = it.frame.root_rot.transpose();
    boundary = it.utterance_end;
    items_.pop_front();
  }
  queue->push(m);
  if (first_fed_host_ < 0) first_fed_host_ = host_now();
  if (boundary) hold_until_ = now + (queue->buffered() / fps_) + gap_s_;
  return k;
}

bool ReferenceFeed::finished(const control::ReferenceQueue& queue) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_ && items_.empty() && queue.buffered() == 0 && queue.mode() == control::QueueMode::kIdle;
}

double ReferenceFeed::pending_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return items_.size() / fps_;
}

double ReferenceFeed::first_fed_host_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_fed_host_;
}

long ReferenceFeed::frames_in() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_in_;
}

}  // namespace sh::deploy
