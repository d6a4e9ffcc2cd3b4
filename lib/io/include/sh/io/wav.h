// Audio files through libsndfile, resampling through soxr.
//
// read_wav accepts WAV (RIFF, RF64, WAVE_FORMAT_EXTENSIBLE) with any sample format libsndfile
// decodes (int16, int24, int32, float32, float64) at any rate, and mixes channels to mono.
// Anything else - an MP3 or FLAC renamed .wav, a truncated header - is an sh::Error. A data
// chunk cut short (an interrupted copy) reads as the samples that are present, as libsndfile
// and most tools read it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sh::io {

struct Audio {
  int sample_rate = 16000;
  std::vector<float> samples;  // mono, nominally in [-1, 1]
  double duration_s() const { return sample_rate > 0 ? double(samples.size()) / sample_rate : 0.0; }
};

enum class WavEncoding { kPcm16, kPcm32, kFloat32 };

struct WavInfo {
  int sample_rate = 0;
  int channels = 0;
  long long frames = 0;
  std::string encoding;  // "pcm16", "pcm24", "pcm32", "float32", "float64", ...
  double duration_s() const { return sample_rate > 0 ? double(frames) / sample_rate : 0.0; }
};

WavInfo probe_wav(const std::filesystem::path& path);
Audio read_wav(const std::filesystem::path& path);
// Atomic. Samples outside [-1, 1] are clipped for the PCM encodings.
void write_wav(const std::filesystem::path& path, const Audio& audio,
               WavEncoding encoding = WavEncoding::kPcm16);

// soxr, high quality. Returns the input unchanged if the rates match. The output has
// ceil(n * dst_rate / src_rate) samples (librosa's length), aligned with the input (soxr
// removes its filter delay). std::invalid_argument for a rate <= 0.
Audio resample(const Audio& audio, int dst_rate);
// read_wav, then resample to 16 kHz mono: the toolkit's audio convention.
Audio read_wav_16k(const std::filesystem::path& path);

}  // namespace sh::io
