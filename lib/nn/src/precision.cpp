#include "sh/nn/precision.h"

#include <ATen/Context.h>

#include <algorithm>

#include "sh/core/error.h"

namespace sh::nn {
namespace {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// The entry of `all` named `precision`, or sh::Error naming the known ones.
const PrecisionSupport& require_known_precision(const std::string& precision, const std::vector<PrecisionSupport>& all) {
  std::vector<std::string> names;
  for (const auto& p : all) {
    if (p.name == precision) return p;
    names.push_back(p.name);
  }
  throw Error("--precision", "unknown precision '" + precision + "' (" + join(names, ", ") + ")");
}

}  // namespace

bool has_onednn_int8() {
  const auto engines = at::globalContext().supportedQEngines();
  return std::find(engines.begin(), engines.end(), at::QEngine::ONEDNN) != engines.end();
}

std::vector<PrecisionSupport> precision_support(const CpuFeatures& cpu) {
  std::vector<PrecisionSupport> out;
  out.push_back({"fp32", true, "OpenBLAS and oneDNN float kernels"});

  std::vector<std::string> missing;
  if (!cpu.avx512bw) missing.emplace_back("AVX512BW");
  if (!cpu.avx512vl) missing.emplace_back("AVX512VL");
  if (!cpu.avx512dq) missing.emplace_back("AVX512DQ");
  if (!missing.empty()) {
    out.push_back({"bf16", false, "needs " + join(missing, ", ") + " (oneDNN's bfloat16 kernels in libtorch 1.13)"});
  } else if (cpu.avx512_bf16 || cpu.amx_bf16) {
    out.push_back({"bf16", true, std::string("native bfloat16 dot products (") +
                                     (cpu.amx_bf16 ? "AMX_BF16" : "AVX512_BF16") + ")"});
  } else {
    out.push_back({"bf16", true, "runs, but without AVX512_BF16 oneDNN converts to float: little faster than fp32"});
  }

  if (!has_onednn_int8()) {
    out.push_back({"int8", false, "needs libtorch's oneDNN quantized engine, which this libtorch lacks"});
  } else if (!cpu.avx2) {
    out.push_back({"int8", false, "needs AVX2 (oneDNN's fast int8 kernels)"});
  } else {
    out.push_back({"int8", true, std::string("oneDNN int8 kernels (") +
                                     (cpu.avx512_vnni ? "AVX512_VNNI" : cpu.avx_vnni ? "AVX_VNNI" : "AVX2, 7-bit activations") +
                                     ")"});
  }
  return out;
}

void require_precision(const std::string& precision, const std::string& device, const CpuFeatures& cpu) {
  if (device == "cpu") return require_precision(precision, cpu);
  // Off the CPU its features do not matter; the names still do, and int8 is the CPU's only.
  if (precision == "int8")
    throw Error("--precision", "int8 runs on the CPU only (libtorch's oneDNN engine), not on '" + device +
                                   "': use fp32 or bf16 there");
  require_known_precision(precision, precision_support(cpu));
}

void require_precision(const std::string& precision, const CpuFeatures& cpu) {
  const std::vector<PrecisionSupport> all = precision_support(cpu);
  const PrecisionSupport& it = require_known_precision(precision, all);
  if (it.usable) return;
  std::vector<std::string> usable;
  for (const auto& p : all)
    if (p.usable) usable.push_back(p.name);
  throw Error("--precision", precision + " cannot run here: it " + it.detail + "; the CPU has " + describe(cpu) +
                                 ". Use --precision " + join(usable, " or ") +
                                 " (socialhumanoid doctor lists what this machine supports)");
}

}  // namespace sh::nn
