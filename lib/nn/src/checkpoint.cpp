#include "sh/nn/checkpoint.h"

#include <set>
#include <sstream>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/nn/rvq.h"

namespace sh::nn {
namespace fs = std::filesystem;

std::string shape_string(const torch::Tensor& t) {
  std::ostringstream s;
  s << '(';
  for (int64_t i = 0; i < t.dim(); ++i) s << (i ? ", " : "") << t.size(i);
  if (t.dim() == 1) s << ',';
  s << ')';
  return s.str();
}

void save_checkpoint(const fs::path& path, const Checkpoint& checkpoint) {
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  dict.insert("__meta__", checkpoint.meta.dump());
  for (const auto& [name, t] : checkpoint.tensors) dict.insert(name, t.detach().to(torch::kCPU).contiguous());
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  write_file_atomic(path, std::string_view(bytes.data(), bytes.size()));
}

Checkpoint load_checkpoint(const fs::path& path, const std::string& format) {
  const std::string bytes = read_file(path);
  if (bytes.empty()) throw Error(path.string(), "empty file, not a checkpoint");
  c10::IValue value;
  try {
    value = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw Error(path.string(), "not a readable checkpoint (truncated, or not a torch.save archive of a plain dict): " + what);
  }
  if (!value.isGenericDict()) throw Error(path.string(), "not a checkpoint: the archive holds no dict");
  Checkpoint c;
  bool has_meta = false;
  for (const auto& item : value.toGenericDict()) {
    if (!item.key().isString()) throw Error(path.string(), "not a checkpoint: a key is not a string");
    const std::string key = item.key().toStringRef();
    if (key == "__meta__") {
      if (!item.value().isString()) throw Error(path.string(), "'__meta__' is not a string");
      try {
        c.meta = nlohmann::json::parse(item.value().toStringRef());
      } catch (const nlohmann::json::exception& e) {
        throw Error(path.string(), std::string("'__meta__' is not JSON: ") + e.what());
      }
      has_meta = true;
    } else if (item.value().isTensor()) {
      c.tensors[key] = item.value().toTensor();
    } else {
      throw Error(path.string(), "entry '" + key + "' is not a tensor");
    }
  }
  if (!has_meta) throw Error(path.string(), "not a SocialHumanoid checkpoint: no '__meta__' entry");
  if (c.meta.value("format", "") != format) {
    throw Error(path.string(), "format is '" + c.meta.value("format", "") + "', expected '" + format + "'");
  }
  if (c.meta.value("version", 0) > kCheckpointVersion) {
    throw Error(path.string(), "checkpoint version " + std::to_string(c.meta.value("version", 0)) +
                                   " is newer than this build reads (" + std::to_string(kCheckpointVersion) + ")");
  }
  return c;
}

void load_module_state(torch::nn::Module& module, const Checkpoint& checkpoint, const std::string& prefix,
                       const fs::path& path) {
  torch::NoGradGuard no_grad;
  std::set<std::string> used;
  for (auto& [name, t] : state_tensors(module)) {
    const std::string key = prefix + name;
    auto it = checkpoint.tensors.find(key);
    if (it == checkpoint.tensors.end()) throw Error(path.string(), "missing tensor '" + key + "'");
    if (it->second.sizes() != t.sizes()) {
      throw Error(path.string(), "tensor '" + key + "' has shape " + shape_string(it->second) + ", expected " +
                                     shape_string(t) + " (a checkpoint of another model size or part?)");
    }
    t.copy_(it->second.to(t.dtype()));
    used.insert(key);
  }
  for (const auto& [key, t] : checkpoint.tensors) {
    if (key.rfind(prefix, 0) == 0 && !used.count(key)) {
      throw Error(path.string(), "unexpected tensor '" + key + "' (a checkpoint of another model?)");
    }
  }
}

void add_module_state(const torch::nn::Module& module, const std::string& prefix, Checkpoint* checkpoint) {
  for (const auto& [name, t] : state_tensors(module)) {
    checkpoint->tensors[prefix + name] = t.detach().to(torch::kCPU).clone();
  }
}

}  // namespace sh::nn
