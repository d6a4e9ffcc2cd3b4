#include "sh/core/cpu.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace sh {
namespace {

// oneDNN 2.6's ONEDNN_MAX_CPU_ISA levels, lowest first, and the first feature each one adds.
int cap_level(const std::string& cap) {
  static const std::vector<std::string> levels = {"SSE41",       "AVX",         "AVX2",
                                                  "AVX2_VNNI",   "AVX512_CORE", "AVX512_CORE_VNNI",
                                                  "AVX512_CORE_BF16", "AVX512_CORE_AMX"};
  if (cap.empty() || cap == "ALL") return static_cast<int>(levels.size());
  const auto it = std::find(levels.begin(), levels.end(), cap);
  if (it == levels.end()) throw std::invalid_argument("ONEDNN_MAX_CPU_ISA: unknown level '" + cap + "'");
  return static_cast<int>(it - levels.begin());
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
  const int level = cap_level(f.isa_cap);
  const auto take = [&](const char* name, int needs_level) { return has.count(name) > 0 && level >= needs_level; };
  f.avx2 = take("avx2", 2);
  f.fma = take("fma", 2);
  f.avx_vnni = take("avx_vnni", 3);
  f.avx512f = take("avx512f", 4);
  f.avx512bw = take("avx512bw", 4);
  f.avx512vl = take("avx512vl", 4);
  f.avx512dq = take("avx512dq", 4);
  f.avx512_vnni = take("avx512_vnni", 5);
  f.avx512_bf16 = take("avx512_bf16", 6);
  f.amx_tile = take("amx_tile", 7);
  f.amx_bf16 = take("amx_bf16", 7);
  f.amx_int8 = take("amx_int8", 7);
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
