#include "fft.h"

#include <fftw3.h>

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace sh::audio::detail {
namespace {

struct PlanDeleter {
  void operator()(fftw_plan_s* p) const { fftw_destroy_plan(p); }
};

std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

// One r2c plan per size for the life of the program (a few KB each).
fftw_plan shared_plan(int n) {
  static std::map<int, std::unique_ptr<fftw_plan_s, PlanDeleter>> plans;
  std::lock_guard<std::mutex> lock(planner_mutex());
  auto it = plans.find(n);
  if (it != plans.end()) return it->second.get();
  // Plan on scratch buffers from fftw_malloc: every RealFft buffer comes from fftw_malloc too,
  // so it has the alignment the plan assumes (required by fftw_execute_dft_r2c).
  double* in = fftw_alloc_real(static_cast<size_t>(n));
  fftw_complex* out = fftw_alloc_complex(static_cast<size_t>(n / 2 + 1));
  fftw_plan p = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
  fftw_free(in);
  fftw_free(out);
  if (!p) throw std::runtime_error("FFTW could not plan a real FFT of size " + std::to_string(n));
  plans.emplace(n, std::unique_ptr<fftw_plan_s, PlanDeleter>(p));
  return p;
}

}  // namespace

RealFft::RealFft(int n) : n_(n) {
  if (n < 1) throw std::invalid_argument("RealFft: size must be positive, got " + std::to_string(n));
  plan_ = shared_plan(n);
  in_ = fftw_alloc_real(static_cast<size_t>(n));
  // std::complex<double> and fftw_complex (double[2]) have the same layout (FFTW manual 4.1.1).
  out_ = reinterpret_cast<std::complex<double>*>(fftw_alloc_complex(static_cast<size_t>(n / 2 + 1)));
  if (!in_ || !out_) {
    fftw_free(in_);
    fftw_free(out_);
    throw std::bad_alloc();
  }
}

RealFft::~RealFft() {
  fftw_free(in_);
  fftw_free(out_);
}

void RealFft::execute() {
  fftw_execute_dft_r2c(static_cast<fftw_plan>(plan_), in_, reinterpret_cast<fftw_complex*>(out_));
}

}  // namespace sh::audio::detail
