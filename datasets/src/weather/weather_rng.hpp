#pragma once
// Private: a small portable PRNG (SplitMix64), so seeded weather is bit-identical on every
// platform (std:: distributions are not specified bit-exactly across standard libraries).
#include <cstdint>

namespace riw::weather::detail {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0) : state_(splitmix64(seed ^ splitmix64(stream + 0x5EEDull))) {}
  uint64_t next() { return splitmix64(state_ += 0x9E3779B97F4A7C15ull); }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  uint64_t state_;
};

/// Hash of an integer lattice point to [0, 1) (value noise).
inline double latticeValue(int64_t x, int64_t y, uint64_t seed) {
  const uint64_t h = splitmix64(seed ^ (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^
                                (static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

}  // namespace riw::weather::detail
