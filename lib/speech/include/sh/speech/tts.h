// Text-to-speech through libespeak-ng, in memory: no sound device, no temporary files.
//
// espeak-ng synthesises at its own rate (22 050 Hz) in synchronous mode into a callback; the
// samples are resampled to the toolkit's 16 kHz mono by lib/io (soxr, delay removed, so word
// times stay where espeak put them). espeak-ng is a library with global state (one voice, one
// set of parameters, one callback per process, and state carried from one utterance to the
// next), so: every use of it in this process is serialised by one process-wide mutex, and each
// utterance is synthesised in a child process forked under that mutex from a process whose
// espeak never synthesises. An utterance is then a function of (text, voice, prosody) alone -
// the same call gives the same samples whatever was said before - and threads synthesise in
// parallel. Voice and prosody are set on every call.
//
// Voices are named as espeak-ng's command line names them: a language voice ("en-us", "de",
// "fr-fr", "es", ... as list_voices() gives), optionally followed by "+variant" ("en-us+f3",
// "de+m2", "es+Alex", as list_variants() gives). MBROLA voices are left out: they need the
// separate mbrola program and its databases.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sh/io/wav.h"

namespace sh::speech {

struct VoiceInfo {
  std::string name;        // espeak's name, e.g. "English_(America)" or "female3"
  std::string language;    // the voice's main language code, e.g. "en-us"; "variant" for variants
  std::string identifier;  // file under espeak-ng-data/voices, e.g. "gmw/en-US", "!v/f3"
  std::string key;         // what to write in a voice name: "en-us", or "f3" after the '+'
  int gender = 0;          // 0 unknown, 1 male, 2 female
  int age = 0;             // 0 unknown
};

// The language voices (sorted by key, one per key) and the variants (voice qualities).
std::vector<VoiceInfo> list_voices();
std::vector<VoiceInfo> list_variants();
// True if `voice` ("lang" or "lang+variant") names an installed voice (case-insensitive).
bool has_voice(const std::string& voice);
// "1.51" etc., and espeak-ng-data's folder.
std::string espeak_version();

// Per-call prosody, in espeak's units and ranges (values outside them are an sh::Error).
struct Prosody {
  int rate_wpm = 175;     // 80 .. 450 words per minute
  int pitch = 50;         // 0 .. 100 base pitch (50 normal)
  int pitch_range = 50;   // 0 .. 100 (0 monotone, 50 normal)
  int volume = 100;       // 0 .. 200 amplitude (100 normal)
};

struct SpeechOptions {
  std::string voice = "en-us";
  Prosody prosody;
  int sample_rate = 16000;  // output rate; espeak's own rate if <= 0
};

// The start of a word as espeak reports it (espeakEVENT_WORD): its characters in the text
// (code points, counting from 0) and where it starts in the output audio.
struct WordTiming {
  int text_begin = 0;
  int text_length = 0;
  std::string word;     // the UTF-8 text of those characters
  double time_s = 0.0;  // espeak's audio_position (whole milliseconds)
  int64_t sample = 0;   // time_s at the output rate, rounded
};

struct Speech {
  io::Audio audio;                // mono at options.sample_rate
  std::vector<WordTiming> words;  // in time order
  int native_sample_rate = 0;     // espeak's rate (22050)
  std::string voice;              // as set
};

// Synthesises UTF-8 text (plain text, not SSML). sh::Error "espeak-ng: <problem>" for an unknown
// voice or variant, prosody out of range, empty text, or an espeak-ng failure.
Speech synthesize(const std::string& text, const SpeechOptions& options = {});

}  // namespace sh::speech
