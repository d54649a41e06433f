#include "lib/placement.h"

#include "sigmad/error.h"

namespace sigmad::client {

std::uint64_t Fnv1a64(std::string_view bytes, std::uint64_t state) {
  for (const char c : bytes) {
    state ^= static_cast<unsigned char>(c);
    state *= kFnvPrime;
  }
  return state;
}

std::uint64_t MixBits(std::uint64_t x) {
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t PlacementScore(std::string_view replica, std::string_view key) {
  std::uint64_t h = Fnv1a64(key);
  h = Fnv1a64(std::string_view("\0", 1), h);
  return MixBits(Fnv1a64(replica, h));
}

std::size_t PlaceKey(const std::vector<std::string>& replicas,
                     std::string_view key) {
  if (replicas.empty()) {
    throw InvalidArgumentError("no replica to place '" + std::string(key) +
                               "' on");
  }
  std::size_t best = 0;
  std::uint64_t best_score = PlacementScore(replicas[0], key);
  for (std::size_t i = 1; i < replicas.size(); ++i) {
    const std::uint64_t score = PlacementScore(replicas[i], key);
    if (score > best_score ||
        (score == best_score && replicas[i] < replicas[best])) {
      best = i;
      best_score = score;
    }
  }
  return best;
}

}  // namespace sigmad::client
