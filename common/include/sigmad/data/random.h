// A small deterministic random number generator for the dataset generators
// and the samplers: xoshiro256** (Blackman & Vigna, 2018) seeded through
// splitmix64. Every number it returns comes from integer arithmetic and
// IEEE-754 basic operations (plus std::log in Normal()), never from the
// standard library's distributions, whose output differs between standard
// libraries: a seed means the same data on every platform.
#pragma once

#include <array>
#include <cstdint>

namespace sigmad {

class Rng {
 public:
  // The state is four outputs of splitmix64 started at `seed`, as the
  // xoshiro authors recommend; any seed (0 included) gives a valid state.
  explicit Rng(std::uint64_t seed);

  // An independent stream for (seed, stream, substream), e.g. trajectory k's
  // path (k, 0) and its measurement noise (k, 1). The three numbers are
  // hashed into one splitmix64 seed, so streams of neighbouring indices are
  // unrelated and a stream does not depend on how many others are used.
  static Rng ForStream(std::uint64_t seed, std::uint64_t stream,
                       std::uint64_t substream);

  // The next 64 uniformly distributed bits.
  std::uint64_t Next();
  // Uniform in [0, 1), a multiple of 2⁻⁵³.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal N(0, 1) by Marsaglia's polar method; it makes two values
  // at a time and returns the cached second one on the next call.
  double Normal();

 private:
  std::array<std::uint64_t, 4> s_;
  double cached_normal_ = 0.0;
  bool has_cached_normal_ = false;
};

}  // namespace sigmad
