// socialhumanoid generate: speech (+ emotion, speaker) to full-body motion as a BEAT2 npz,
// window by window through a trained generator (sh/generate/generator.h).
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/body/model.h"
#include "sh/generate/continuity.h"
#include "sh/generate/generator.h"
#include "sh/io/config.h"
#include "sh/io/wav.h"
#include "sh/motion/clip.h"
#include "sh/motion/frame333.h"

int main(int argc, char** argv) {
  CLI::App app{"Generate full-body co-speech motion from speech and an emotion"};
  std::string model, audio, out, report, device = "cpu", precision = "fp32", betas_from, method;
  sh::generate::GenerateOptions g;
  double emotion_guidance = 0;
  int nfe = 1, threads = 2;
  long long seed = 0;
  app.add_option("--model", model, "a train-gen run folder")->required();
  app.add_option("--audio", audio, "speech wav (any rate; resampled to 16 kHz mono)")->required();
  app.add_option("--emotion", g.emotion, "neutral, happiness, anger, sadness, contempt, surprise, fear, disgust");
  app.add_option("--speaker", g.speaker, "BEAT2 speaker id 1-30 (-1: unknown)");
  app.add_option("--cfg", g.cfg, "guidance scale (default 1.8)");
  app.add_option("--emotion-guidance", emotion_guidance,
                 "steer by the emotion label against the speech's own emotion: u + g (u - u_unknown-emotion); "
                 "default 1 for a model with the affective condition (one more network branch per step), 0 off");
  app.add_option("--seam-blend", g.seam_blend_tokens,
                 "new tokens after each window's seed cross-faded from the seed's last token (0: none; default 2)");
  app.add_option("--nfe", nfe, "network evaluations per window: 1 = one step; N > 1 = N MeanFlow steps");
  app.add_option("--method", method, "onestep, meanflow_steps, shortcut, euler or arkode (default from --nfe)");
  app.add_option("--seed", seed, "noise seed");
  app.add_option("--betas-from", betas_from, "copy the body shape (betas) from this BEAT2 npz");
  app.add_option("--threads", threads, "torch threads");
  app.add_option("--device", device, "cpu, cuda or cuda:N");
  app.add_option("--precision", precision, "fp32 (default); bf16 (AVX-512 CPUs) or int8 (the fastest on AVX2): faster at the paper "
                 "size; socialhumanoid doctor lists what this CPU runs")
      ->check(CLI::IsMember({"fp32", "bf16", "int8"}));
  app.add_option("--out", out, "BEAT2 npz to write")->required();
  app.add_option("--report", report, "JSON report");
  CLI11_PARSE(app, argc, argv);
  if (app.count("--emotion-guidance")) g.emotion_guidance = emotion_guidance;
  return sh::run_tool("socialhumanoid-generate", [&] {
    sh::init_process(threads);
    g.seed = static_cast<uint64_t>(seed);
    g.steps = nfe;
    g.method = !method.empty() ? method : nfe <= 1 ? "onestep" : "meanflow_steps";
    const auto t_load = std::chrono::steady_clock::now();
    const sh::generate::Generator gen = sh::generate::Generator::load(model, device, precision);
    gen.check(g);
    const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();
    const sh::io::Audio speech = sh::io::read_wav_16k(audio);
    if (speech.samples.empty()) throw sh::Error(audio, "no samples");
    const sh::generate::ClipResult r = sh::generate::generate_clip(gen, speech.samples, g);
    const auto decoded = sh::motion::decode_frames(r.frames);
    sh::motion::Clip clip;
    clip.poses = decoded.poses;
    clip.trans = decoded.trans;
    clip.fps = 30.0;
    clip.emotion = sh::motion::emotion_from_name(g.emotion);
    clip.speaker = g.speaker;
    clip.betas = Eigen::VectorXd::Zero(300);
    if (!betas_from.empty()) clip.betas = sh::datasets::read_beat2_npz(betas_from).betas;
    sh::datasets::write_beat2_npz(out, clip);
    const double speech_s = speech.duration_s();
    std::printf("%s: %d frames (%.2f s of speech), %d windows, %.3f s (%.1fx real time) -> %s\n", audio.c_str(),
                clip.frames(), speech_s, r.stats.windows, r.seconds, speech_s / std::max(1e-9, r.seconds), out.c_str());
    if (!report.empty()) {
      sh::Report rep("generate");
      rep.inputs()["model"] = model;
      rep.inputs()["audio"] = audio;
      rep.config() = {{"emotion", g.emotion}, {"speaker", g.speaker}, {"cfg", g.cfg}, {"emotion_guidance", g.emotion_guidance ? nlohmann::json(*g.emotion_guidance) : nlohmann::json("default")}, {"method", g.method},
                      {"steps", g.steps},     {"seed", g.seed},       {"threads", threads},
                      {"seam_blend_tokens", g.seam_blend_tokens}};
      rep.outputs()["motion"] = out;
      rep.metrics()["frames"] = clip.frames();
      rep.metrics()["speech_s"] = speech_s;
      rep.metrics()["windows"] = r.stats.windows;
      rep.metrics()["nfe"] = r.stats.nfe;
      rep.metrics()["real_time_factor"] = speech_s / std::max(1e-9, r.seconds);
      rep.metrics()["model"] = gen.describe();
      // Continuity at the window joins (the stand-in body's FK, poses only): the peak joint
      // speed of each step onto a window's first new frame against the other steps.
      const int hop = g.hop_frames > 0 ? g.hop_frames : gen.window_frames() - gen.seed_frames();
      sh::generate::ContinuityMeter meter(sh::body::standin_body(), hop, gen.seed_frames());
      sh::generate::MotionWindow all;
      all.frames = r.frames;
      meter.add(all);
      const sh::generate::ContinuityResult c = meter.result();
      rep.metrics()["continuity"] = {{"joins", c.joins},
                                     {"worst_join_speed_m_s", c.worst_join_speed},
                                     {"worst_join_frame", c.worst_join_frame},
                                     {"mean_join_speed_m_s", c.mean_join_speed},
                                     {"joins_above_p99", c.joins_above_p99},
                                     {"p99_other_steps_m_s", c.p99_inside},
                                     {"max_other_steps_m_s", c.max_inside},
                                     {"mean_other_steps_m_s", c.mean_inside}};
      rep.add_timing("load", load_s);
      rep.add_timing("generate", r.seconds);
      rep.add_timing("features", r.stats.features_s);
      rep.add_timing("denoise", r.stats.denoise_s);
      rep.add_timing("decode", r.stats.decode_s);
      rep.doc()["machine"] = sh::machine_summary();
      rep.write(report);
    }
    return 0;
  });
}
