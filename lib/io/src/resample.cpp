// Sample-rate conversion through soxr ("HQ" recipe: 20-bit quality, linear phase), as librosa's
// default soxr_hq resampler does.
#include <soxr.h>

#include <stdexcept>
#include <string>

#include "sh/io/wav.h"

namespace sh::io {

Audio resample(const Audio& audio, int dst_rate) {
  if (audio.sample_rate <= 0 || dst_rate <= 0) {
    throw std::invalid_argument("resample: rates must be positive (got " + std::to_string(audio.sample_rate) +
                                " -> " + std::to_string(dst_rate) + ")");
  }
  if (audio.sample_rate == dst_rate) return audio;

  Audio out;
  out.sample_rate = dst_rate;
  const std::size_t ilen = audio.samples.size();
  if (ilen == 0) return out;
  // ceil(n * dst / src), the length librosa gives: every input sample is covered.
  const unsigned long long num = static_cast<unsigned long long>(ilen) * static_cast<unsigned>(dst_rate);
  const std::size_t olen = static_cast<std::size_t>((num + audio.sample_rate - 1) / audio.sample_rate);
  out.samples.assign(olen, 0.0f);

  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  const soxr_runtime_spec_t runtime = soxr_runtime_spec(1);  // one thread: same result every run
  std::size_t idone = 0, odone = 0;
  const soxr_error_t error = soxr_oneshot(audio.sample_rate, dst_rate, 1, audio.samples.data(), ilen, &idone,
                                          out.samples.data(), olen, &odone, &io, &quality, &runtime);
  if (error) throw std::runtime_error(std::string("resample: soxr failed: ") + error);
  // soxr may stop a sample short of the rounded-up length; the tail stays zero (silence).
  return out;
}

}  // namespace sh::io
