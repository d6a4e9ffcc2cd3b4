#include "sh/nn/run_state.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::nn {
namespace fs = std::filesystem;
using nlohmann::json;

double scheduled_lr(double base, int64_t step, int64_t warmup, const std::vector<int64_t>& milestones, double gamma) {
  double lr = base;
  if (warmup > 0 && step < warmup) lr *= double(step) / double(warmup);
  for (int64_t m : milestones) {
    if (step >= m) lr *= gamma;
  }
  return lr;
}

void set_lr(torch::optim::Optimizer& optim, double lr) {
  for (auto& group : optim.param_groups()) group.options().set_lr(lr);
}

torch::Tensor cpu_rng_state() {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void set_cpu_rng_state(const torch::Tensor& state) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(state);
}

namespace {
// libtorch's optimisers key their per-parameter state by the tensor's address as text.
std::string optim_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }
}  // namespace

void add_adamw_state(const torch::optim::AdamW& optim, const torch::nn::Module& module, const std::string& prefix,
                     Checkpoint* checkpoint) {
  for (const auto& param : module.named_parameters(true)) {
    const auto it = optim.state().find(optim_key(param.value()));
    if (it == optim.state().end()) continue;
    const auto& a = static_cast<const torch::optim::AdamWParamState&>(*it->second);
    const std::string key = prefix + param.key();
    checkpoint->tensors[key + ".exp_avg"] = a.exp_avg().to(torch::kCPU).clone();
    checkpoint->tensors[key + ".exp_avg_sq"] = a.exp_avg_sq().to(torch::kCPU).clone();
    checkpoint->tensors[key + ".step"] = torch::tensor(a.step(), torch::kInt64);
  }
}

void load_adamw_state(torch::optim::AdamW& optim, const torch::nn::Module& module, const std::string& prefix,
                      const Checkpoint& checkpoint, const fs::path& path, const torch::Device& device) {
  for (const auto& param : module.named_parameters(true)) {
    const std::string key = prefix + param.key();
    const auto m = checkpoint.tensors.find(key + ".exp_avg"), v = checkpoint.tensors.find(key + ".exp_avg_sq"),
               n = checkpoint.tensors.find(key + ".step");
    const auto end = checkpoint.tensors.end();
    const int found = (m != end) + (v != end) + (n != end);
    if (found == 0) continue;  // a parameter that never had a gradient has no state
    if (found != 3) throw Error(path.string(), "incomplete optimiser state for '" + key + "'");
    for (const auto& it : {m, v}) {
      if (it->second.sizes() != param.value().sizes()) {
        throw Error(path.string(), "tensor '" + it->first + "' has shape " + shape_string(it->second) + ", expected " +
                                       shape_string(param.value()));
      }
    }
    auto state = std::make_unique<torch::optim::AdamWParamState>();
    state->exp_avg(m->second.to(device).clone());
    state->exp_avg_sq(v->second.to(device).clone());
    state->step(n->second.item<int64_t>());
    optim.state()[optim_key(param.value())] = std::move(state);
  }
}

const std::vector<std::string>& run_keys() {
  static const std::vector<std::string> keys = {"max_steps", "threads",          "workers",  "prefetch",
                                                "device",    "checkpoint_every", "log_every"};
  return keys;
}

void require_same_run(const json& saved, const json& now, const std::vector<std::string>& sections,
                      const std::vector<std::string>& changeable, const fs::path& where) {
  for (const std::string& section : sections) {
    if (!saved.contains(section)) continue;
    for (auto it = saved[section].begin(); it != saved[section].end(); ++it) {
      if (section == "train" && std::find(changeable.begin(), changeable.end(), it.key()) != changeable.end()) continue;
      const json other = now.contains(section) ? now[section].value(it.key(), json()) : json();
      if (other != it.value()) {
        throw Error(where.string(), "the run was made with " + section + "." + it.key() + " = " + it.value().dump() +
                                        ", this config has " + other.dump() +
                                        " (resume with the same config, or use a new --out)");
      }
    }
  }
}

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  return out;
}
}  // namespace

ScalarLog::ScalarLog(const fs::path& path, std::vector<std::string> columns, int64_t start_step)
    : path_(path), columns_(std::move(columns)) {
  std::string header;
  for (size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  std::string kept = header + "\n";
  if (fs::exists(path_)) {
    std::istringstream in(read_file(path_));
    std::string line;
    std::getline(in, line);  // the old header: its rows are rewritten in these columns
    const std::vector<std::string> old_columns = split_csv(line);
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const int64_t s = std::stoll(line.substr(0, line.find(',')));
      if (s > start_step) continue;
      if (old_columns == columns_) {
        kept += line + "\n";
        continue;
      }
      const std::vector<std::string> cells = split_csv(line);
      std::string row;
      for (size_t i = 0; i < columns_.size(); ++i) {
        const auto it = std::find(old_columns.begin(), old_columns.end(), columns_[i]);
        const size_t j = static_cast<size_t>(it - old_columns.begin());
        row += (i ? "," : "") + (it != old_columns.end() && j < cells.size() ? cells[j] : std::string("nan"));
      }
      kept += row + "\n";
    }
  }
  write_file_atomic(path_, kept);
  out_.open(path_, std::ios::app);
  if (!out_) throw Error(path_.string(), "cannot open for writing");
}

void ScalarLog::append(const std::map<std::string, double>& s) {
  std::string row;
  char buf[64];
  for (size_t i = 0; i < columns_.size(); ++i) {
    const auto it = s.find(columns_[i]);
    const double v = it == s.end() ? std::nan("") : it->second;
    if (columns_[i] == "step") {
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    } else {
      std::snprintf(buf, sizeof buf, "%.9g", v);
    }
    row += (i ? "," : "") + std::string(buf);
  }
  out_ << row << "\n";
  out_.flush();
}

}  // namespace sh::nn
