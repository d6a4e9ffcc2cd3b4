// The machine every benchmark figure was measured on, in Google Benchmark's context header: the
// CPU model, its features as sh/core/cpu.h reads them (they choose libtorch's, oneDNN's and
// OpenBLAS's kernels), and the caps that stand in for another CPU when set.
#pragma once

#include <cstdlib>
#include <string>

#include <benchmark/benchmark.h>

#include "sh/core/cpu.h"
#include "sh/core/runtime.h"

namespace sh::bench {

inline void add_machine_context() {
  benchmark::AddCustomContext("cpu", machine_summary().value("cpu", std::string("?")));
  benchmark::AddCustomContext("cpu_features", describe(cpu_features()));
  for (const char* var : {"ONEDNN_MAX_CPU_ISA", "OPENBLAS_CORETYPE", "OMP_WAIT_POLICY"}) {
    if (const char* v = std::getenv(var)) benchmark::AddCustomContext(var, v);
  }
}

}  // namespace sh::bench
