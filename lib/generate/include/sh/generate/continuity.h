// How continuous a generated stream is at its seams: the peak joint speed of the frame steps
// around every seam against the distribution of the other steps. Seams are where window i's new
// latent tokens join the seed it was given (frame i hop + seed frames) and where one decoded
// chunk of a Stream meets the next (each MotionWindow's first frame). A join's step is the one
// onto its first new frame; a chunk boundary's are the steps within 2 frames of it. Joints are the body's FK of the
// poses without root translation (as the BEAT2 metrics take them), at 30 fps. Windows are fed in
// order, as a Stream gives them; memory is one float per frame step.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sh/body/model.h"
#include "sh/generate/generator.h"

namespace sh::generate {

struct ContinuityResult {
  int joins = 0;                  // window seams: new tokens meeting the seed
  double worst_join_speed = 0;    // m/s, the largest peak joint speed of a step near a join
  int64_t worst_join_frame = -1;  // the frame that step ends on
  double mean_join_speed = 0;     // m/s, over the join steps
  // Joins whose step is faster than p99_inside. Steps like the others would put 1 % of the joins
  // there, and the worst of 160 such joins above the p99 4 times in 5 (0.99^160 = 0.2).
  int joins_above_p99 = 0;
  int chunks = 0;                 // decode seams: chunk boundaries after the first
  double worst_chunk_speed = 0;
  int64_t worst_chunk_frame = -1;
  double p99_inside = 0;          // m/s, 99th percentile of the peak joint speeds of the other steps
  double max_inside = 0;
  double mean_inside = 0;
};

class ContinuityMeter {
 public:
  // hop: frames between window starts; seed_frames: the history span at a window's start.
  ContinuityMeter(const body::BodyModel& body, int hop, int seed_frames, double fps = 30.0);
  void add(const MotionWindow& window);
  ContinuityResult result() const;

 private:
  bool is_join_step(int64_t frame) const;  // the step ending on `frame`
  const body::BodyModel& body_;
  int hop_, seed_frames_;
  double fps_;
  Eigen::VectorXd betas_;
  Eigen::RowVectorXd last_;  // joints of the last frame seen
  int64_t next_frame_ = 0;
  std::vector<float> inside_, join_speeds_;
  ContinuityResult seams_;
};

}  // namespace sh::generate
