#pragma once
// Deterministic randomness for the synthetic world: a SplitMix64 generator (same numbers on
// every platform, unlike std:: distributions) and stateless hashes for per-pixel / per-ray
// noise, so results never depend on thread scheduling.
#include <cmath>
#include <cstdint>

namespace riw::synth {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
/// Hash of several integers.
inline uint64_t hashCombine(uint64_t a, uint64_t b) { return splitmix64(a ^ (splitmix64(b) + 0x632BE59BD9B4E019ull)); }
inline uint64_t hash3(uint64_t a, uint64_t b, uint64_t c) { return hashCombine(hashCombine(a, b), c); }
/// Uniform in [0, 1) from a hash.
inline double hashToUnit(uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }
/// Standard normal from two hashes (Box-Muller).
inline double hashToNormal(uint64_t h) {
  const double u1 = (static_cast<double>(h >> 40) + 0.5) * (1.0 / 16777216.0);
  const double u2 = static_cast<double>((h >> 16) & 0xFFFFFFull) * (1.0 / 16777216.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

/// Approximately standard normal from one hash: the sum of four 16-bit uniforms (Irwin-Hall),
/// rescaled to unit variance. Much cheaper than Box-Muller; tails end at +-3.46 sigma.
inline float hashToNormalFast(uint64_t h) {
  const float s = static_cast<float>(h & 0xFFFFu) + static_cast<float>((h >> 16) & 0xFFFFu) +
                  static_cast<float>((h >> 32) & 0xFFFFu) + static_cast<float>(h >> 48);
  return (s * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
}

/// Sequential generator for the scene layout.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(splitmix64(seed ^ 0xA5A5A5A5DEADBEEFull)) {}
  uint64_t next() { return splitmix64(state_++); }
  double uniform() { return hashToUnit(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Integer in [lo, hi].
  int uniformInt(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1) - 1e-12); }
  double normal(double mean = 0, double sigma = 1) { return mean + sigma * hashToNormal(next()); }
  bool chance(double p) { return uniform() < p; }

 private:
  uint64_t state_;
};

}  // namespace riw::synth
