// Real-input FFT of one size through FFTW (private to lib/audio).
//
// FFTW's planner is not thread-safe, its executor is: plans are made once per size under a
// mutex and shared, while each RealFft owns its own (FFTW-aligned) buffers, so any number of
// threads can transform at once. FFTW_ESTIMATE keeps the chosen algorithm, and hence the last
// bits of every result, the same from run to run.
#pragma once

#include <complex>

namespace sh::audio::detail {

class RealFft {
 public:
  explicit RealFft(int n);
  ~RealFft();
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  int size() const { return n_; }
  int bins() const { return n_ / 2 + 1; }
  double* input() { return in_; }  // n values to transform (left intact by execute)
  // After execute(): bins() values X[k] = sum_m x[m] exp(-2 pi i k m / n), unnormalised.
  const std::complex<double>* output() const { return out_; }
  void execute();

 private:
  int n_;
  void* plan_;  // fftw_plan, shared, owned by the cache
  double* in_;
  std::complex<double>* out_;
};

}  // namespace sh::audio::detail
