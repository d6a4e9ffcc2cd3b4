// Process set-up and checks of the machine the toolkit runs on.
//
// Measured on these machines (../shared/reference/stack-feasibility.md): libtorch on the
// reference BLAS is ~20x slower than on OpenBLAS, libtorch defaults to 1 thread, and glibc's
// default mmap threshold makes large tensor allocations page-fault. init_process() fixes the
// last two; loaded_blas() tells which BLAS the dynamic linker gives this process.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace sh {

struct BlasInfo {
  std::string kind;  // "openblas", "reference", "other" or "none"
  std::string path;  // resolved path of the BLAS shared library, empty for "none"
};

// The BLAS mapped into this process, or the one libblas.so.3 resolves to if none is mapped yet.
BlasInfo loaded_blas();

// mallopt thresholds for large allocations, and the thread count for OpenMP users.
// threads <= 0 means: all cores.
void init_process(int threads = 0);

// Cores, CPU model and features (cpu.h; the ONEDNN_MAX_CPU_ISA and OPENBLAS_CORETYPE caps when
// set), memory, BLAS: what a timing in a report was measured on.
nlohmann::json machine_summary();

}  // namespace sh
