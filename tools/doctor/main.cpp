// socialhumanoid doctor: what this machine gives the toolkit (BLAS, threads, CPU features and the
// generator precisions they allow, shared data).
// Exit 1 if the BLAS is the reference one, which makes libtorch ~20x slower.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/nn/precision.h"

int main(int argc, char** argv) {
  CLI::App app{"Check the machine: BLAS, threads, CPU features and generator precisions, shared data"};
  std::string report_path;
  app.add_option("--report", report_path, "write the findings as JSON");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-doctor", [&] {
    sh::init_process();
    sh::Report report("doctor");
    const sh::BlasInfo blas = sh::loaded_blas();
    const std::string shared = sh::shared_dir();
    std::printf("BLAS        %s (%s)\n", blas.kind.c_str(), blas.path.empty() ? "-" : blas.path.c_str());
    std::printf("machine     %s\n", report.doc()["machine"].dump().c_str());
    std::printf("shared data %s\n", shared.empty() ? "absent (tests that need it skip)" : shared.c_str());
    const sh::CpuFeatures& cpu = sh::cpu_features();
    std::printf("CPU         %s\n", sh::describe(cpu).c_str());
    nlohmann::json precisions = nlohmann::json::object();
    for (const auto& p : sh::nn::precision_support(cpu)) {
      std::printf("precision   %-5s %-8s %s\n", p.name.c_str(), p.usable ? "usable" : "NOT", p.detail.c_str());
      precisions[p.name] = {{"usable", p.usable}, {"detail", p.detail}};
    }
    report.metrics()["cpu_features"] = sh::feature_names(cpu);
    report.metrics()["precisions"] = precisions;
    report.metrics()["blas"] = blas.kind;
    report.metrics()["blas_path"] = blas.path;
    report.metrics()["shared_dir"] = shared;
    const bool ok = blas.kind == "openblas";
    if (!ok) {
      std::fprintf(stderr,
                   "socialhumanoid-doctor: warning: libblas.so.3 is '%s', not OpenBLAS; libtorch runs "
                   "about 20x slower. Run ./run.sh setup (installs libopenblas0-openmp).\n",
                   blas.kind.c_str());
      report.add_warning("BLAS is not OpenBLAS");
    }
    if (!report_path.empty()) report.write(report_path);
    return ok ? 0 : 1;
  });
}
