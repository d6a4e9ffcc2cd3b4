#include "sh/core/runtime.h"

#include <dlfcn.h>
#include <link.h>
#include <malloc.h>
#include <omp.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "sh/core/cpu.h"

namespace sh {
namespace {

std::string classify_blas(const std::string& path) {
  if (path.find("openblas") != std::string::npos) return "openblas";
  // Debian's reference BLAS (libblas3) lives at .../blas/libblas.so.3.
  if (path.find("/blas/libblas.so") != std::string::npos) return "reference";
  return "other";
}

// The first mapped library whose name says it is a BLAS.
std::string mapped_blas_path() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string name = std::filesystem::path(path).filename().string();
    if (name.rfind("libblas.so", 0) == 0 || name.rfind("libopenblas", 0) == 0 ||
        name.rfind("libmkl_rt", 0) == 0 || name.rfind("libblis", 0) == 0) {
      return path;
    }
  }
  return "";
}

}  // namespace

BlasInfo loaded_blas() {
  std::string path = mapped_blas_path();
  if (path.empty()) {
    // Nothing mapped yet: ask the dynamic linker what libblas.so.3 would be (Debian switches it
    // with update-alternatives), then let it go again.
    if (void* handle = dlopen("libblas.so.3", RTLD_LAZY | RTLD_LOCAL)) {
      struct link_map* map = nullptr;
      if (dlinfo(handle, RTLD_DI_LINKMAP, &map) == 0 && map && map->l_name) path = map->l_name;
      dlclose(handle);
    }
  }
  if (path.empty()) return {"none", ""};
  std::error_code ec;
  const auto resolved = std::filesystem::canonical(path, ec);
  if (!ec) path = resolved.string();
  return {classify_blas(path), path};
}

void init_process(int threads) {
  // Keep large buffers on the heap instead of fresh mmaps per allocation: measured 2.7x on a
  // batch-64 forward pass (page faults 962k -> 82k).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  omp_set_num_threads(threads > 0 ? threads : (cores > 0 ? cores : 1));
}

nlohmann::json machine_summary() {
  nlohmann::json m;
  m["cores"] = std::thread::hardware_concurrency();
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) m["cpu"] = line.substr(colon + 2);
      break;
    }
  }
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page_size > 0) m["memory_gib"] = double(pages) * double(page_size) / (1ull << 30);
  const CpuFeatures& f = cpu_features();
  m["cpu_features"] = feature_names(f);
  if (!f.isa_cap.empty()) m["onednn_max_cpu_isa"] = f.isa_cap;
  if (const char* core = std::getenv("OPENBLAS_CORETYPE")) m["openblas_coretype"] = core;
  const BlasInfo blas = loaded_blas();
  m["blas"] = blas.kind;
  m["omp_threads"] = omp_get_max_threads();
  return m;
}

}  // namespace sh
