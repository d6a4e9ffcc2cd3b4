// WAV files through libsndfile.
//
// libsndfile recognises files by content, not by name, and 1.2 also decodes MP3, FLAC and Ogg;
// the toolkit's audio convention is WAV, so anything libsndfile opens as another container is
// rejected with the container named (a user who renamed an MP3 learns what it really is).
#include "sh/io/wav.h"

#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::io {
namespace {

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};
using SndfileHandle = std::unique_ptr<SNDFILE, SndfileCloser>;

constexpr sf_count_t kChunkFrames = 1 << 15;

bool is_wav_container(int format) {
  const int major = format & SF_FORMAT_TYPEMASK;
  return major == SF_FORMAT_WAV || major == SF_FORMAT_WAVEX || major == SF_FORMAT_RF64;
}

std::string container_name(int format) {
  const int major = format & SF_FORMAT_TYPEMASK;
  const int sub = format & SF_FORMAT_SUBMASK;
  switch (major) {
    case SF_FORMAT_MPEG:
      if (sub == SF_FORMAT_MPEG_LAYER_I) return "MP1";
      if (sub == SF_FORMAT_MPEG_LAYER_II) return "MP2";
      return "MP3";
    case SF_FORMAT_FLAC: return "FLAC";
    case SF_FORMAT_OGG:
      if (sub == SF_FORMAT_OPUS) return "Ogg Opus";
      if (sub == SF_FORMAT_VORBIS) return "Ogg Vorbis";
      return "Ogg";
    case SF_FORMAT_AIFF: return "AIFF";
    case SF_FORMAT_AU: return "AU";
    case SF_FORMAT_W64: return "Wave64";
    case SF_FORMAT_CAF: return "CAF";
    case SF_FORMAT_RAW: return "raw audio";
    default: break;
  }
  SF_FORMAT_INFO info;
  std::memset(&info, 0, sizeof info);
  info.format = major;
  if (sf_command(nullptr, SFC_GET_FORMAT_INFO, &info, sizeof info) == 0 && info.name) return info.name;
  return "an audio format other than WAV";
}

std::string encoding_name(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8: return "pcm8";
    case SF_FORMAT_PCM_U8: return "pcm8u";
    case SF_FORMAT_PCM_16: return "pcm16";
    case SF_FORMAT_PCM_24: return "pcm24";
    case SF_FORMAT_PCM_32: return "pcm32";
    case SF_FORMAT_FLOAT: return "float32";
    case SF_FORMAT_DOUBLE: return "float64";
    case SF_FORMAT_ULAW: return "ulaw";
    case SF_FORMAT_ALAW: return "alaw";
    case SF_FORMAT_IMA_ADPCM: return "ima_adpcm";
    case SF_FORMAT_MS_ADPCM: return "ms_adpcm";
    case SF_FORMAT_GSM610: return "gsm610";
    case SF_FORMAT_G721_32: return "g721";
    // A WAV container may hold MPEG audio (format tag 0x55); libsndfile 1.2 decodes it.
    case SF_FORMAT_MPEG_LAYER_I: return "mp1";
    case SF_FORMAT_MPEG_LAYER_II: return "mp2";
    case SF_FORMAT_MPEG_LAYER_III: return "mp3";
    default: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "subtype 0x%04x", format & SF_FORMAT_SUBMASK);
  return buf;
}

// When libsndfile cannot open a file at all, its first bytes say what the user gave us.
std::string sniff(const std::filesystem::path& path) {
  char head[12] = {0};
  std::ifstream in(path, std::ios::binary);
  in.read(head, sizeof head);
  const std::size_t n = static_cast<std::size_t>(in.gcount());
  auto is = [&](const char* magic, std::size_t len) { return n >= len && std::memcmp(head, magic, len) == 0; };
  if (is("RIFF", 4) || is("RIFX", 4) || is("RF64", 4) || is("BW64", 4)) return "";  // a damaged WAV
  if (is("ID3", 3)) return "MP3";
  if (n >= 2 && static_cast<unsigned char>(head[0]) == 0xFF && (static_cast<unsigned char>(head[1]) & 0xE0) == 0xE0) {
    return "MP3";
  }
  if (is("fLaC", 4)) return "FLAC";
  if (is("OggS", 4)) return "Ogg";
  if (is("FORM", 4)) return "AIFF";
  if (is("PK\x03\x04", 4)) return "a zip archive";
  if (is("\x93NUMPY", 6)) return "a .npy array";
  return "not audio";
}

struct OpenedWav {
  SndfileHandle file;
  SF_INFO info;
};

OpenedWav open_wav(const std::filesystem::path& path) {
  const std::string name = path.string();
  require_file(path, /*non_empty=*/true);
  OpenedWav out;
  std::memset(&out.info, 0, sizeof out.info);
  out.file.reset(sf_open(name.c_str(), SFM_READ, &out.info));
  if (!out.file) {
    const std::string why = sf_strerror(nullptr);
    const std::string kind = sniff(path);
    if (kind.empty()) throw Error(name, "unreadable WAV file (libsndfile: " + why + ")");
    throw Error(name, "not a WAV file (it is " + kind + ")");
  }
  if (!is_wav_container(out.info.format)) {
    throw Error(name, "not a WAV file (it is " + container_name(out.info.format) + ")");
  }
  if (out.info.samplerate <= 0) throw Error(name, "bad sample rate " + std::to_string(out.info.samplerate));
  if (out.info.channels <= 0) throw Error(name, "bad channel count " + std::to_string(out.info.channels));
  return out;
}

int subtype_for(WavEncoding encoding) {
  switch (encoding) {
    case WavEncoding::kPcm16: return SF_FORMAT_PCM_16;
    case WavEncoding::kPcm32: return SF_FORMAT_PCM_32;
    case WavEncoding::kFloat32: return SF_FORMAT_FLOAT;
  }
  return SF_FORMAT_PCM_16;
}

}  // namespace

WavInfo probe_wav(const std::filesystem::path& path) {
  const OpenedWav wav = open_wav(path);
  WavInfo info;
  info.sample_rate = wav.info.samplerate;
  info.channels = wav.info.channels;
  info.frames = static_cast<long long>(wav.info.frames);
  info.encoding = encoding_name(wav.info.format);
  return info;
}

Audio read_wav(const std::filesystem::path& path) {
  const OpenedWav wav = open_wav(path);
  const int channels = wav.info.channels;
  Audio audio;
  audio.sample_rate = wav.info.samplerate;
  // The header's frame count is a hint, not a promise (a truncated data chunk is clamped by
  // libsndfile); read in chunks until the decoder stops.
  if (wav.info.frames > 0) {
    audio.samples.reserve(static_cast<std::size_t>(std::min<sf_count_t>(wav.info.frames, sf_count_t(1) << 28)));
  }
  std::vector<float> buffer(static_cast<std::size_t>(kChunkFrames) * channels);
  for (;;) {
    const sf_count_t got = sf_readf_float(wav.file.get(), buffer.data(), kChunkFrames);
    if (got < 0) throw Error(path.string(), std::string("read failed: ") + sf_strerror(wav.file.get()));
    if (got == 0) break;
    if (channels == 1) {
      audio.samples.insert(audio.samples.end(), buffer.begin(), buffer.begin() + got);
      continue;
    }
    for (sf_count_t f = 0; f < got; ++f) {
      double sum = 0.0;
      for (int c = 0; c < channels; ++c) sum += buffer[static_cast<std::size_t>(f) * channels + c];
      audio.samples.push_back(static_cast<float>(sum / channels));
    }
  }
  if (sf_error(wav.file.get()) != SF_ERR_NO_ERROR) {
    throw Error(path.string(), std::string("read failed: ") + sf_strerror(wav.file.get()));
  }
  return audio;
}

void write_wav(const std::filesystem::path& path, const Audio& audio, WavEncoding encoding) {
  const std::string name = path.string();
  if (audio.sample_rate <= 0) throw Error(name, "cannot write a sample rate of " + std::to_string(audio.sample_rate));

  AtomicFile out(path);
  SF_INFO info;
  std::memset(&info, 0, sizeof info);
  info.samplerate = audio.sample_rate;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | subtype_for(encoding);
  const std::string temp = out.temp_path().string();
  {
    SndfileHandle file(sf_open(temp.c_str(), SFM_WRITE, &info));
    if (!file) throw Error(name, std::string("cannot write WAV: ") + sf_strerror(nullptr));

    const bool clip = encoding != WavEncoding::kFloat32;
    // Clamping to [-1, 1] is not enough for pcm32: 1.0f * 0x7FFFFFFF rounds to 2^31 in float
    // and wraps to -1 unless libsndfile clips the scaled value itself.
    if (clip) sf_command(file.get(), SFC_SET_CLIPPING, nullptr, SF_TRUE);
    std::vector<float> chunk;
    for (std::size_t start = 0; start < audio.samples.size(); start += kChunkFrames) {
      const std::size_t n = std::min<std::size_t>(kChunkFrames, audio.samples.size() - start);
      chunk.assign(audio.samples.begin() + start, audio.samples.begin() + start + n);
      if (clip) {
        // libsndfile's float -> int conversion wraps out-of-range values unless told otherwise.
        for (float& s : chunk) s = std::isnan(s) ? 0.0f : std::clamp(s, -1.0f, 1.0f);
      }
      if (sf_writef_float(file.get(), chunk.data(), static_cast<sf_count_t>(n)) != static_cast<sf_count_t>(n)) {
        throw Error(name, std::string("write failed: ") + sf_strerror(file.get()));
      }
    }
    SNDFILE* raw = file.release();
    if (sf_close(raw) != 0) throw Error(name, "write failed while closing the WAV file");
  }
  out.commit();
}

Audio read_wav_16k(const std::filesystem::path& path) { return resample(read_wav(path), 16000); }

}  // namespace sh::io
