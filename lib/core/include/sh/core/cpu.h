// The x86-64 instruction-set features that decide which kernels libtorch's backends (oneDNN,
// OpenBLAS, ATen) can run here. They are read from /proc/cpuinfo's flags (what the kernel has
// enabled, so AVX-512 without OS support reads as absent), then capped by ONEDNN_MAX_CPU_ISA
// where it is set: oneDNN then uses nothing above that level, as on a CPU that lacks the rest,
// and the toolkit treats the features above it as absent too. That is how an AVX-512 machine
// stands in for an AVX2 one (with OPENBLAS_CORETYPE=Haswell for OpenBLAS).
#pragma once

#include <string>
#include <vector>

namespace sh {

struct CpuFeatures {
  bool avx2 = false, fma = false;
  bool avx512f = false, avx512bw = false, avx512vl = false, avx512dq = false;
  bool avx512_vnni = false, avx512_bf16 = false, avx_vnni = false;
  bool amx_tile = false, amx_bf16 = false, amx_int8 = false;
  std::string isa_cap;  // ONEDNN_MAX_CPU_ISA as set (upper case), empty when unset
};

// This machine's features (read once).
const CpuFeatures& cpu_features();

// The features in a /proc/cpuinfo "flags" line (space-separated Linux names), capped at a
// ONEDNN_MAX_CPU_ISA value (empty or "ALL": no cap). An unknown cap is std::invalid_argument.
CpuFeatures parse_cpu_flags(const std::string& flags, const std::string& isa_cap = "");

// Names of the present features, in the order of the struct (AVX2, FMA, AVX512F, ...).
std::vector<std::string> feature_names(const CpuFeatures& f);

// The features in one line for people: "AVX2 FMA (capped by ONEDNN_MAX_CPU_ISA=AVX2)", or
// "none of the AVX2/AVX-512 features".
std::string describe(const CpuFeatures& f);

}  // namespace sh
