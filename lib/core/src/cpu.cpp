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

// Each feature: its field, its /proc/cpuinfo flag, its name in reports, and the oneDNN level
// bit that lets it be used.
struct FeatureRow {
  bool CpuFeatures::*field;
  const char* flag;
  const char* name;
  unsigned level;
};
constexpr FeatureRow kFeatures[] = {
    {&CpuFeatures::avx2, "avx2", "AVX2", kAvx2},
    {&CpuFeatures::fma, "fma", "FMA", kAvx2},
    {&CpuFeatures::avx512f, "avx512f", "AVX512F", kAvx512},
    {&CpuFeatures::avx512bw, "avx512bw", "AVX512BW", kAvx512},
    {&CpuFeatures::avx512vl, "avx512vl", "AVX512VL", kAvx512},
    {&CpuFeatures::avx512dq, "avx512dq", "AVX512DQ", kAvx512},
    {&CpuFeatures::avx512_vnni, "avx512_vnni", "AVX512_VNNI", kAvx512Vnni},
    {&CpuFeatures::avx512_bf16, "avx512_bf16", "AVX512_BF16", kAvx512Bf16},
    {&CpuFeatures::avx_vnni, "avx_vnni", "AVX_VNNI", kAvxVnni},
    {&CpuFeatures::amx_tile, "amx_tile", "AMX_TILE", kAmx},
    {&CpuFeatures::amx_bf16, "amx_bf16", "AMX_BF16", kAmx},
    {&CpuFeatures::amx_int8, "amx_int8", "AMX_INT8", kAmx},
};

}  // namespace

CpuFeatures parse_cpu_flags(const std::string& flags, const std::string& isa_cap) {
  std::set<std::string> has;
  std::istringstream in(flags);
  for (std::string w; in >> w;) has.insert(w);
  CpuFeatures f;
  f.isa_cap = upper(isa_cap);
  const unsigned mask = allowed(f.isa_cap);
  for (const FeatureRow& r : kFeatures) f.*r.field = has.count(r.flag) > 0 && (mask & r.level);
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
  std::vector<std::string> out;
  for (const FeatureRow& r : kFeatures)
    if (f.*r.field) out.emplace_back(r.name);
  return out;
}

std::string describe(const CpuFeatures& f) {
  std::string s;
  for (const auto& n : feature_names(f)) s += (s.empty() ? "" : " ") + n;
  if (s.empty()) s = "none of the AVX2/AVX-512 features";
  if (!f.isa_cap.empty()) s += " (capped by ONEDNN_MAX_CPU_ISA=" + f.isa_cap + ")";
  return s;
}

}  // namespace sh
