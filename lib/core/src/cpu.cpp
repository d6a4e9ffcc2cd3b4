#include "sh/core/cpu.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace sh {
namespace {

// oneDNN 2.6's ONEDNN_MAX_CPU_ISA values and which of the features below each lets oneDNN use.
// They are not one ladder: AVX2_VNNI (AVX2 with VEX-encoded VNNI) is below none of the AVX-512
// levels, so avx_vnni counts only under it (or no cap).
enum Feature : unsigned {
  kAvx2 = 1, kAvx512 = 2, kAvx512Vnni = 4, kAvx512Bf16 = 8, kAmx = 16, kAvxVnni = 32, kAll = 63
};
unsigned allowed(const std::string& cap) {
  static const std::vector<std::pair<std::string, unsigned>> caps = {
      {"SSE41", 0u},
      {"AVX", 0u},
      {"AVX2", kAvx2},
      {"AVX2_VNNI", kAvx2 | kAvxVnni},
      {"AVX512_CORE", kAvx2 | kAvx512},
      {"AVX512_CORE_VNNI", kAvx2 | kAvx512 | kAvx512Vnni},
      {"AVX512_CORE_BF16", kAvx2 | kAvx512 | kAvx512Vnni | kAvx512Bf16},
      {"AVX512_CORE_AMX", kAvx2 | kAvx512 | kAvx512Vnni | kAvx512Bf16 | kAmx}};
  if (cap.empty() || cap == "ALL") return kAll;
  for (const auto& [name, mask] : caps)
    if (name == cap) return mask;
  throw std::invalid_argument("ONEDNN_MAX_CPU_ISA: unknown level '" + cap + "'");
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

CpuFeatures parse_cpu_flags(const std::string& flags, const std::string& isa_cap) {
  std::set<std::string> has;
  std::istringstream in(flags);
  for (std::string w; in >> w;) has.insert(w);
  CpuFeatures f;
  f.isa_cap = upper(isa_cap);
  const unsigned mask = allowed(f.isa_cap);
  const auto take = [&](const char* name, unsigned feature) { return has.count(name) > 0 && (mask & feature); };
  f.avx2 = take("avx2", kAvx2);
  f.fma = take("fma", kAvx2);
  f.avx_vnni = take("avx_vnni", kAvxVnni);
  f.avx512f = take("avx512f", kAvx512);
  f.avx512bw = take("avx512bw", kAvx512);
  f.avx512vl = take("avx512vl", kAvx512);
  f.avx512dq = take("avx512dq", kAvx512);
  f.avx512_vnni = take("avx512_vnni", kAvx512Vnni);
  f.avx512_bf16 = take("avx512_bf16", kAvx512Bf16);
  f.amx_tile = take("amx_tile", kAmx);
  f.amx_bf16 = take("amx_bf16", kAmx);
  f.amx_int8 = take("amx_int8", kAmx);
  return f;
}

const CpuFeatures& cpu_features() {
  static const CpuFeatures f = [] {
    std::ifstream cpu("/proc/cpuinfo");
    std::string line, flags;
    while (std::getline(cpu, line)) {
      if (line.rfind("flags", 0) == 0) {
        flags = line.substr(line.find(':') == std::string::npos ? line.size() : line.find(':') + 1);
        break;
      }
    }
    const char* cap = std::getenv("ONEDNN_MAX_CPU_ISA");
    if (!cap) cap = std::getenv("DNNL_MAX_CPU_ISA");  // oneDNN's older name for it
    try {
      return parse_cpu_flags(flags, cap ? cap : "");
    } catch (const std::invalid_argument&) {
      return parse_cpu_flags(flags, "");  // oneDNN ignores a level it does not know, and so do we
    }
  }();
  return f;
}

std::vector<std::string> feature_names(const CpuFeatures& f) {
  const std::pair<bool, const char*> all[] = {
      {f.avx2, "AVX2"},           {f.fma, "FMA"},           {f.avx512f, "AVX512F"},
      {f.avx512bw, "AVX512BW"},   {f.avx512vl, "AVX512VL"}, {f.avx512dq, "AVX512DQ"},
      {f.avx512_vnni, "AVX512_VNNI"}, {f.avx512_bf16, "AVX512_BF16"}, {f.avx_vnni, "AVX_VNNI"},
      {f.amx_tile, "AMX_TILE"},   {f.amx_bf16, "AMX_BF16"}, {f.amx_int8, "AMX_INT8"}};
  std::vector<std::string> out;
  for (const auto& [on, name] : all)
    if (on) out.emplace_back(name);
  return out;
}

}  // namespace sh
