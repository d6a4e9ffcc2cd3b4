// Deterministic random numbers for the generator: a counter-based stream per (seed, purpose,
// clip...), so a clip's content does not depend on which thread made it or in what order.
// Own code instead of <random>'s distributions, whose algorithms the standard leaves open.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace sh::synthetic {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline uint64_t hash_keys(std::initializer_list<uint64_t> keys) {
  uint64_t h = 0x243F6A8885A308D3ull;
  for (uint64_t k : keys) h = splitmix64(h ^ splitmix64(k));
  return h;
}

class Rng {
 public:
  explicit Rng(uint64_t state) : s_(state) {}
  Rng(std::initializer_list<uint64_t> keys) : s_(hash_keys(keys)) {}
  uint64_t next() {
    s_ += 0x9E3779B97F4A7C15ull;
    uint64_t z = s_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return static_cast<int>(uniform() * n); }
  bool chance(double p) { return uniform() < p; }
  double normal() {  // Box-Muller, one value per call
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t s_;
};

// Smooth band-limited noise: a sum of three sinusoids with random frequencies in [f_lo, f_hi]
// and phases, scaled to about unit standard deviation. Infinitely smooth, cheap, deterministic.
class SmoothNoise {
 public:
  SmoothNoise() = default;
  SmoothNoise(Rng& rng, double f_lo, double f_hi) {
    for (int i = 0; i < 3; ++i) {
      f_[i] = rng.uniform(f_lo, f_hi) * 6.283185307179586;
      p_[i] = rng.uniform(0.0, 6.283185307179586);
    }
  }
  double operator()(double t) const {
    return 0.8165 * (std::sin(f_[0] * t + p_[0]) + std::sin(f_[1] * t + p_[1]) + std::sin(f_[2] * t + p_[2]));
  }

 private:
  double f_[3] = {0, 0, 0}, p_[3] = {0, 0, 0};
};

// Minimum-jerk time warp: 0 -> 0, 1 -> 1, zero velocity and acceleration at both ends.
inline double min_jerk(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

// Smoothstep 3u^2 - 2u^3: zero velocity at both ends, reached linearly, so a movement that
// ends with it stops sharply (a V-shaped speed minimum at a known time, as a beat's hit).
inline double hit_warp(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  return u * u * (3.0 - 2.0 * u);
}

// A start from rest (velocity grows from 0), a peak at a fifth of the way and a long slow tail:
// s'(u) = 30 u (1-u)^4. A retraction ends like this, settling instead of stopping.
inline double settle_warp(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  const double v = 1.0 - u, v5 = v * v * v * v * v;
  return 1.0 - 6.0 * v5 + 5.0 * v5 * v;
}

}  // namespace sh::synthetic
