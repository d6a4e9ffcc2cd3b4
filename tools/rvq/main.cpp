// socialhumanoid rvq: use a trained RVQ-VAE checkpoint.
//   encode  BEAT2 npz -> tokens npz (per part latents T/4 x 128 and codes T/4 x 6) + report
//   decode  tokens npz -> BEAT2 npz (from codes, or from latents as the generator's output)
//   eval    a dataset split: reconstruction errors vs the mean-pose baseline, codebook usage
#include <cstdio>
#include <set>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/datasets/clips.h"
#include "sh/io/npy.h"
#include "sh/motion/frame333.h"
#include "sh/nn/tokenizer.h"

namespace {

using sh::motion::RowMatrixXd;

struct Options {
  std::string ckpt, motion, tokens, out, report, data, body, device = "cpu";
  std::vector<std::string> splits = {"test"};
  bool from_latents = false;
  int threads = 2;
};

// Columns of the 333-d frame that belong to no part (jaw, eyes): stored beside the tokens so
// decode gives back the clip's face, as GestureLSM's decode takes the jaw from the input.
std::vector<int> other_columns() {
  std::set<int> used;
  for (auto p : sh::motion::kParts) {
    for (int c : sh::motion::part_columns(p)) used.insert(c);
  }
  std::vector<int> out;
  for (int c = 0; c < sh::motion::kFrameDims; ++c) {
    if (!used.count(c)) out.push_back(c);
  }
  return out;
}

void print_errors(const char* label, const nlohmann::json& e) {
  std::printf("%-10s", label);
  for (const char* p : {"upper", "hands", "lower", "all"}) {
    if (e.contains(p)) {
      std::printf("  %s %.2f deg %.1f mm (%.1f root-rel)", p, e[p]["rot_deg"].get<double>(), e[p]["joint_mm"].get<double>(),
                  e[p]["joint_mm_root_relative"].get<double>());
    }
  }
  std::printf("\n");
}

int run_encode(const Options& o) {
  sh::Report report("rvq encode");
  const auto tok = sh::nn::RvqTokenizer::load(o.ckpt, o.device);
  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(o.motion);
  const RowMatrixXd frames = sh::motion::encode_frames(clip.poses, clip.trans);
  sh::nn::Encoded enc;
  {
    sh::ScopedTimer timer(report, "encode");
    enc = tok.encode(frames);
  }
  RowMatrixXd recon;
  {
    sh::ScopedTimer timer(report, "decode");
    recon = tok.decode(enc, false, &frames);
  }
  sh::io::NpzMembers out;
  for (const auto& p : enc.parts) {
    const std::string name(sh::motion::part_name(p.part));
    out[name + "_latent"] = sh::io::make_array(p.latent.cast<double>(), sh::io::DType::kF4);
    out[name + "_codes"] = sh::io::make_array(p.codes.cast<double>(), sh::io::DType::kI4);
  }
  const std::vector<int> other = other_columns();
  RowMatrixXd rest(frames.rows(), other.size());
  for (size_t j = 0; j < other.size(); ++j) rest.col(j) = frames.col(other[j]);
  out["other_frames"] = sh::io::make_array(rest, sh::io::DType::kF4);
  out["frames"] = sh::io::make_scalar(enc.frames, sh::io::DType::kI4);
  out["fps"] = sh::io::make_scalar(clip.fps, sh::io::DType::kF8);
  out["origin_xz"] = sh::io::make_vector({clip.trans(0, 0), clip.trans(0, 2)}, sh::io::DType::kF8);
  out["betas"] = sh::io::make_vector(std::vector<double>(clip.betas.data(), clip.betas.data() + clip.betas.size()));
  out["latent_scale"] = sh::io::make_scalar(tok.config().model.latent_scale, sh::io::DType::kF8);
  sh::io::write_npz(o.out, out);
  const sh::body::BodyModel body = sh::body::load_body(o.body);
  const nlohmann::json errors = sh::nn::reconstruction_errors(frames, recon, clip.betas, {clip.trans(0, 0), clip.trans(0, 2)}, body);
  std::printf("%s: %d frames -> %zu parts x %lld tokens -> %s\n", o.motion.c_str(), enc.frames, enc.parts.size(),
              enc.parts.empty() ? 0LL : static_cast<long long>(enc.parts[0].codes.rows()), o.out.c_str());
  print_errors("recon", errors);
  report.inputs()["motion"] = o.motion;
  report.inputs()["checkpoint"] = o.ckpt;
  report.inputs()["body"] = body.name;
  report.outputs()["tokens"] = o.out;
  report.config() = nlohmann::json{{"step", tok.step()}, {"model", sh::nn::to_json(tok.config())}};
  report.metrics()["frames"] = enc.frames;
  report.metrics()["reconstruction"] = errors;
  report.metrics()["codebooks"] = sh::nn::codebook_stats(enc, tok.config().model.codebook_size);
  report.doc()["machine"] = sh::machine_summary();
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

int run_decode(const Options& o) {
  const auto tok = sh::nn::RvqTokenizer::load(o.ckpt, o.device);
  const sh::io::NpzFile in = sh::io::read_npz(o.tokens);
  sh::nn::Encoded enc;
  enc.frames = static_cast<int>(in.at("frames").to_scalar());
  const int cols = tok.config().model.num_quantizers, dim = tok.config().model.code_dim;
  const int tokens = (enc.frames + tok.config().model.downsample() - 1) / tok.config().model.downsample();
  for (auto part : tok.parts()) {
    const std::string name(sh::motion::part_name(part));
    sh::nn::PartTokens p;
    p.part = part;
    const std::string key = name + (o.from_latents ? "_latent" : "_codes");
    if (!in.has(key)) throw sh::Error(o.tokens, "missing array '" + key + "' for the checkpoint's part " + name);
    sh::io::require_shape(in.at(key), {tokens, o.from_latents ? dim : cols}, o.tokens, key);
    if (o.from_latents) {
      p.latent = in.at(key).to_matrix().cast<float>();
    } else {
      p.codes = in.at(key).to_matrix().cast<int32_t>();
      const int k = tok.config().model.codebook_size;
      if (p.codes.minCoeff() < -1 || p.codes.maxCoeff() >= k) {
        throw sh::Error(o.tokens, "array '" + key + "' holds codes outside 0.." + std::to_string(k - 1));
      }
    }
    enc.parts.push_back(std::move(p));
  }
  // The base: jaw and eyes from the file if present, the rest the train mean (overwritten).
  RowMatrixXd base = tok.stats().mean.transpose().replicate(enc.frames, 1);
  if (in.has("other_frames")) {
    const std::vector<int> other = other_columns();
    sh::io::require_shape(in.at("other_frames"), {enc.frames, static_cast<int64_t>(other.size())}, o.tokens, "other_frames");
    const RowMatrixXd rest = in.at("other_frames").to_matrix();
    for (size_t j = 0; j < other.size(); ++j) base.col(other[j]) = rest.col(j);
  }
  const RowMatrixXd frames = tok.decode(enc, o.from_latents, &base);
  Eigen::Vector2d origin(0, 0);
  if (in.has("origin_xz")) {
    const auto v = in.at("origin_xz").to_doubles();
    if (v.size() == 2) origin = {v[0], v[1]};
  }
  const auto decoded = sh::motion::decode_frames(frames, origin);
  sh::motion::Clip clip;
  clip.poses = decoded.poses;
  clip.trans = decoded.trans;
  clip.fps = in.has("fps") ? in.at("fps").to_scalar() : 30.0;
  if (in.has("betas")) {
    const auto b = in.at("betas").to_doubles();
    clip.betas = Eigen::Map<const Eigen::VectorXd>(b.data(), b.size());
  }
  sh::datasets::write_beat2_npz(o.out, clip);
  std::printf("%s: %d frames from %s -> %s\n", o.tokens.c_str(), clip.frames(), o.from_latents ? "latents" : "codes",
              o.out.c_str());
  return 0;
}

int run_eval(const Options& o) {
  sh::Report report("rvq eval");
  const auto tok = sh::nn::RvqTokenizer::load(o.ckpt, o.device);
  sh::datasets::ClipSetOptions co;
  co.splits = o.splits;
  co.threads = o.threads;
  const sh::datasets::ClipSet set = sh::datasets::load_clip_set(o.data, co);
  const sh::body::BodyModel body = sh::body::load_body(o.body);
  nlohmann::json e;
  {
    sh::ScopedTimer timer(report, "eval");
    e = sh::nn::evaluate_reconstruction(tok, set, body);
  }
  std::printf("%s: %zu clips, %.0f frames (step %lld)\n", o.data.c_str(), set.clips.size(), e["frames"].get<double>(),
              static_cast<long long>(tok.step()));
  print_errors("model", e["model"]);
  print_errors("mean-pose", e["mean_pose"]);
  std::printf("baseline / model joint error: all %.1fx, root-relative %.1fx\n",
              e["baseline_over_model_joint_mm"]["all"].get<double>(),
              e["baseline_over_model_joint_mm_root_relative"]["all"].get<double>());
  report.inputs()["data"] = o.data;
  report.inputs()["splits"] = o.splits;
  report.inputs()["checkpoint"] = o.ckpt;
  report.inputs()["body"] = body.name;
  report.config() = nlohmann::json{{"step", tok.step()}, {"model", sh::nn::to_json(tok.config())}};
  report.metrics() = e;
  for (const auto& w : set.warnings) report.add_warning(w);
  report.doc()["machine"] = sh::machine_summary();
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Encode and decode motion with a trained RVQ-VAE; measure reconstruction"};
  app.require_subcommand(1);
  Options o;
  auto common = [&](CLI::App* c) {
    c->add_option("--ckpt", o.ckpt, "checkpoint.pt of a train-rvq run")->required();
    c->add_option("--device", o.device, "cpu, cuda or cuda:N");
    c->add_option("--threads", o.threads, "torch threads");
  };
  auto* encode = app.add_subcommand("encode", "BEAT2 npz -> tokens npz (latents and codes per part)");
  common(encode);
  encode->add_option("--motion", o.motion, "BEAT2 npz")->required();
  encode->add_option("--out", o.out, "tokens npz")->required();
  encode->add_option("--body", o.body, "SMPL-X npz for the FK errors (default: the stand-in)");
  encode->add_option("--report", o.report, "JSON report with the reconstruction errors and codebook usage");
  auto* decode = app.add_subcommand("decode", "tokens npz -> BEAT2 npz");
  common(decode);
  decode->add_option("--tokens", o.tokens, "tokens npz from encode")->required();
  decode->add_option("--out", o.out, "BEAT2 npz")->required();
  decode->add_flag("--from-latents", o.from_latents, "decode the latents (re-quantised) instead of the codes");
  auto* eval = app.add_subcommand("eval", "reconstruction of a dataset split vs the mean-pose baseline");
  common(eval);
  eval->add_option("--data", o.data, "BEAT2-layout folder")->required();
  eval->add_option("--split", o.splits, "splits (train, val, test, additional, all)");
  eval->add_option("--body", o.body, "SMPL-X npz for the FK errors (default: the stand-in)");
  eval->add_option("--report", o.report, "JSON report");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-rvq", [&] {
    sh::init_process(o.threads);
    sh::nn::set_torch_threads(o.threads);
    if (encode->parsed()) return run_encode(o);
    if (decode->parsed()) return run_decode(o);
    return run_eval(o);
  });
}
