// libespeak-ng in synchronous mode, one utterance per child process (run_isolated): samples and
// events come through the synthesis callback
// while espeak_ng_Synthesize runs.
#include "sh/speech/tts.h"

#include <espeak-ng/espeak_ng.h>
#include <espeak-ng/speak_lib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "sh/core/error.h"

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

namespace sh::speech {
namespace {

constexpr const char* kWhere = "espeak-ng";

std::mutex& espeak_mutex() {
  static std::mutex m;
  return m;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string status_text(espeak_ng_STATUS status) {
  char buf[512] = {0};
  espeak_ng_GetStatusCodeMessage(status, buf, sizeof buf);
  return buf;
}

// Everything espeak-ng tells about its voices, read once (under the mutex, after init).
struct VoiceTable {
  std::vector<VoiceInfo> voices, variants;
  std::string version, data_path;
  int native_rate = 0;
};

// The first language of espeak's "languages" field: a priority byte, then a NUL-terminated
// code, repeated; an empty code ends the list.
std::string first_language(const char* languages) {
  if (!languages || !languages[0]) return "";
  return std::string(languages + 1);
}

VoiceInfo to_info(const espeak_VOICE* v) {
  VoiceInfo info;
  info.name = v->name ? v->name : "";
  info.language = first_language(v->languages);
  info.identifier = v->identifier ? v->identifier : "";
  info.gender = v->gender;
  info.age = v->age;
  return info;
}

// Must be called with the mutex held. Initialisation failures are not retried: the data
// folder does not appear while the process runs.
const VoiceTable& table_locked() {
  static VoiceTable table;
  static bool done = false;
  static std::string failure;
  if (done) {
    if (!failure.empty()) throw Error(kWhere, failure);
    return table;
  }
  done = true;
  espeak_ng_InitializePath(nullptr);
  espeak_ng_ERROR_CONTEXT context = nullptr;
  espeak_ng_STATUS status = espeak_ng_Initialize(&context);
  if (status != ENS_OK) {
    espeak_ng_ClearErrorContext(&context);
    failure = "cannot initialise (is espeak-ng-data installed?): " + status_text(status);
    throw Error(kWhere, failure);
  }
  status = espeak_ng_InitializeOutput(ENOUTPUT_MODE_SYNCHRONOUS, 0, nullptr);
  if (status != ENS_OK) {
    failure = "cannot set up in-memory output: " + status_text(status);
    throw Error(kWhere, failure);
  }
  table.native_rate = espeak_ng_GetSampleRate();
  const char* data = nullptr;
  table.version = espeak_Info(&data);
  table.data_path = data ? data : "";

  std::map<std::string, VoiceInfo> by_key;
  for (const espeak_VOICE** v = espeak_ListVoices(nullptr); v && *v; ++v) {
    VoiceInfo info = to_info(*v);
    // MBROLA voices need the mbrola program; variants are listed separately below.
    if (info.identifier.rfind("mb/", 0) == 0 || info.language == "variant" || info.language.empty()) continue;
    info.key = lower(info.language);
    by_key.emplace(info.key, info);  // espeak lists the preferred voice of a language first
  }
  for (auto& kv : by_key) table.voices.push_back(kv.second);

  espeak_VOICE spec{};
  spec.languages = "variant";
  std::map<std::string, VoiceInfo> variants;
  for (const espeak_VOICE** v = espeak_ListVoices(&spec); v && *v; ++v) {
    VoiceInfo info = to_info(*v);
    const std::string prefix = "!v/";
    if (info.identifier.rfind(prefix, 0) != 0) continue;
    info.key = info.identifier.substr(prefix.size());
    // espeak splits a voice name at spaces; such a variant cannot be named after '+'.
    if (info.key.find(' ') != std::string::npos || info.key.empty()) continue;
    info.language = "variant";
    variants.emplace(lower(info.key), info);
  }
  for (auto& kv : variants) table.variants.push_back(kv.second);
  return table;
}

struct ParsedVoice {
  std::string language_key;
  std::string identifier;  // the voice file espeak loads (SetVoiceByName takes file names)
  std::string variant_key;  // empty: none
};

// Resolves "lang[+variant]" against the table (case-insensitive; a language may also be
// given by its espeak name or voice file); throws for anything unknown.
ParsedVoice parse_voice_locked(const std::string& voice) {
  const VoiceTable& t = table_locked();
  const size_t plus = voice.find('+');
  const std::string lang = lower(voice.substr(0, plus));
  const std::string variant = plus == std::string::npos ? "" : lower(voice.substr(plus + 1));
  ParsedVoice parsed;
  for (const VoiceInfo& v : t.voices) {
    if (v.key == lang || lower(v.name) == lang || lower(v.identifier) == lang) {
      parsed.language_key = v.key;
      parsed.identifier = v.identifier;
      break;
    }
  }
  if (parsed.language_key.empty()) {
    throw Error(kWhere, "unknown voice '" + voice.substr(0, plus) + "' (" + std::to_string(t.voices.size()) +
                            " voices installed, e.g. en-us, en-gb, de, fr-fr, es; see list_voices)");
  }
  if (plus != std::string::npos) {
    for (const VoiceInfo& v : t.variants) {
      if (lower(v.key) == variant || lower(v.name) == variant) {
        parsed.variant_key = v.key;
        break;
      }
    }
    if (parsed.variant_key.empty()) {
      throw Error(kWhere, "unknown voice variant '" + voice.substr(plus + 1) +
                              "' (e.g. m1..m7, f1..f5; see list_variants)");
    }
  }
  return parsed;
}

void check_range(const char* what, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    throw Error(kWhere, std::string(what) + " " + std::to_string(value) + " is outside " +
                            std::to_string(lo) + " .. " + std::to_string(hi));
  }
}

struct Collector {
  std::vector<short> samples;
  struct RawWord {
    int text_position, length, audio_ms;
  };
  std::vector<RawWord> words;
  std::string failure;
};

// Where the callback puts what espeak gives. Set only under the mutex, for the duration of one
// synthesis: espeak does not always attach the caller's user_data to the last block of audio,
// so the block would be lost (or mixed into the next call) if the collector were found that way.
Collector* g_collector = nullptr;

int synth_callback(short* wav, int num_samples, espeak_EVENT* events) {
  Collector* c = g_collector;
  if (!c) return 0;
  for (espeak_EVENT* e = events; e && e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    if (e->type == espeakEVENT_WORD) c->words.push_back({e->text_position, e->length, e->audio_position});
  }
  if (wav && num_samples > 0) c->samples.insert(c->samples.end(), wav, wav + num_samples);
  return 0;  // 0: continue
}

// Byte offsets of each UTF-8 code point (plus the end), for espeak's character positions.
std::vector<size_t> code_point_offsets(const std::string& s) {
  std::vector<size_t> offsets;
  for (size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) offsets.push_back(i);
  }
  offsets.push_back(s.size());
  return offsets;
}

// espeak-ng carries state from one utterance to the next (its pitch "flutter" runs on across
// calls), so the same call gives slightly different samples depending on what was said before:
// no corpus would be reproducible. Each utterance is therefore made in a child process forked
// from this one, whose espeak state is the state right after initialisation (this process
// initialises espeak and lists voices, but never synthesises). The child synthesises, writes the
// samples and word events into a pipe and exits; the fork is taken under the mutex, the rest
// runs outside it, so threads synthesise in parallel. glibc's fork keeps malloc usable in the
// child of a threaded process; the child touches nothing else but espeak and the pipe.
bool write_all(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t k = ::write(fd, p, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    p += k;
    n -= static_cast<size_t>(k);
  }
  return true;
}

[[noreturn]] void child_synthesize(int fd, const std::string& text, const std::string& file, const Prosody& p) {
  Collector collector;
  std::string failure;
  espeak_ng_STATUS status = espeak_ng_SetVoiceByName(file.c_str());
  if (status != ENS_OK) failure = "cannot set voice '" + file + "': " + status_text(status);
  const std::pair<espeak_PARAMETER, int> params[] = {
      {espeakRATE, p.rate_wpm}, {espeakPITCH, p.pitch}, {espeakRANGE, p.pitch_range}, {espeakVOLUME, p.volume}};
  for (const auto& [param, value] : params) {  // after the voice: loading a voice resets them
    if (failure.empty() && espeak_ng_SetParameter(param, value, 0) != ENS_OK) failure = "cannot set a parameter";
  }
  if (failure.empty()) {
    espeak_SetSynthCallback(synth_callback);
    std::srand(0x5EEDu);  // espeak's noise sources use rand()
    g_collector = &collector;
    status = espeak_ng_Synthesize(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr,
                                  nullptr);
    if (status == ENS_OK) status = espeak_ng_Synchronize();
    if (status != ENS_OK) failure = "synthesis failed: " + status_text(status);
  }
  const uint64_t nf = failure.size(), ns = collector.samples.size(), nw = collector.words.size();
  bool ok = write_all(fd, &nf, sizeof nf) && write_all(fd, failure.data(), nf) && write_all(fd, &ns, sizeof ns) &&
            write_all(fd, collector.samples.data(), ns * sizeof(short)) && write_all(fd, &nw, sizeof nw) &&
            write_all(fd, collector.words.data(), nw * sizeof(Collector::RawWord));
  ::_exit(ok ? 0 : 3);
}

void run_isolated(const std::string& text, const std::string& file, const Prosody& p, Collector* out) {
  int fds[2];
  if (::pipe(fds) != 0) throw Error(kWhere, std::string("cannot create a pipe: ") + std::strerror(errno));
  pid_t pid;
  {
    std::lock_guard<std::mutex> lock(espeak_mutex());
    pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      child_synthesize(fds[1], text, file, p);
    }
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    throw Error(kWhere, std::string("cannot fork: ") + std::strerror(errno));
  }
  std::string bytes;
  char buf[65536];
  for (;;) {
    const ssize_t k = ::read(fds[0], buf, sizeof buf);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) break;
    bytes.append(buf, static_cast<size_t>(k));
  }
  ::close(fds[0]);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  size_t pos = 0;
  auto take = [&](void* dst, size_t n) {
    if (pos + n > bytes.size()) throw Error(kWhere, "synthesis process ended early (status " + std::to_string(wstatus) + ")");
    std::memcpy(dst, bytes.data() + pos, n);
    pos += n;
  };
  uint64_t nf = 0, ns = 0, nw = 0;
  take(&nf, sizeof nf);
  out->failure.resize(nf);
  take(out->failure.data(), nf);
  take(&ns, sizeof ns);
  out->samples.resize(ns);
  take(out->samples.data(), ns * sizeof(short));
  take(&nw, sizeof nw);
  out->words.resize(nw);
  take(out->words.data(), nw * sizeof(Collector::RawWord));
}

}  // namespace

std::vector<VoiceInfo> list_voices() {
  std::lock_guard<std::mutex> lock(espeak_mutex());
  return table_locked().voices;
}

std::vector<VoiceInfo> list_variants() {
  std::lock_guard<std::mutex> lock(espeak_mutex());
  return table_locked().variants;
}

bool has_voice(const std::string& voice) {
  std::lock_guard<std::mutex> lock(espeak_mutex());
  try {
    parse_voice_locked(voice);
    return true;
  } catch (const Error&) {
    return false;
  }
}

std::string espeak_version() {
  std::lock_guard<std::mutex> lock(espeak_mutex());
  const VoiceTable& t = table_locked();
  return t.version + " (" + t.data_path + ")";
}

Speech synthesize(const std::string& text, const SpeechOptions& options) {
  const Prosody& p = options.prosody;
  check_range("rate", p.rate_wpm, espeakRATE_MINIMUM, espeakRATE_MAXIMUM);
  check_range("pitch", p.pitch, 0, 100);
  check_range("pitch range", p.pitch_range, 0, 100);
  check_range("volume", p.volume, 0, 200);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error(kWhere, "empty text");

  Collector collector;
  Speech speech;
  std::string name, file;
  {
    std::lock_guard<std::mutex> lock(espeak_mutex());
    const VoiceTable& t = table_locked();
    const ParsedVoice v = parse_voice_locked(options.voice);
    name = v.variant_key.empty() ? v.language_key : v.language_key + "+" + v.variant_key;
    // By voice file: espeak's name lookup matches names ("English_(Great_Britain)") and files,
    // not language codes such as "en-gb".
    file = v.variant_key.empty() ? v.identifier : v.identifier + "+" + v.variant_key;
    speech.native_sample_rate = t.native_rate;
    speech.voice = name;
  }
  run_isolated(text, file, p, &collector);
  if (!collector.failure.empty()) throw Error(kWhere, collector.failure);
  if (collector.samples.empty()) throw Error(kWhere, "espeak produced no audio for '" + text + "'");

  io::Audio native;
  native.sample_rate = speech.native_sample_rate;
  native.samples.resize(collector.samples.size());
  for (size_t i = 0; i < collector.samples.size(); ++i) native.samples[i] = collector.samples[i] / 32768.0f;
  const int out_rate = options.sample_rate > 0 ? options.sample_rate : native.sample_rate;
  speech.audio = io::resample(native, out_rate);

  // espeak counts characters from 1.
  const std::vector<size_t> offsets = code_point_offsets(text);
  const int n_chars = static_cast<int>(offsets.size()) - 1;
  for (const auto& w : collector.words) {
    WordTiming wt;
    wt.text_begin = std::clamp(w.text_position - 1, 0, n_chars);
    wt.text_length = std::clamp(w.length, 0, n_chars - wt.text_begin);
    wt.word = text.substr(offsets[wt.text_begin], offsets[wt.text_begin + wt.text_length] - offsets[wt.text_begin]);
    wt.time_s = w.audio_ms / 1000.0;
    wt.sample = std::llround(wt.time_s * out_rate);
    speech.words.push_back(wt);
  }
  std::stable_sort(speech.words.begin(), speech.words.end(),
                   [](const WordTiming& a, const WordTiming& b) { return a.sample < b.sample; });
  return speech;
}

}  // namespace sh::speech
