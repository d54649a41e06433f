// Where a session lives when there are several daemons: rendezvous
// (highest-random-weight) hashing of a placement key over the replica names.
//
// Every replica scores the key, Score(replica, key), and the highest score
// wins (a tie, which needs a 64-bit collision, goes to the smaller name).
// The replica names are the canonical "host:port" of each address
// (Address::ToString()), so every client that is given the same set of
// addresses, in any order, places a key on the same replica, and adding an
// N+1th replica moves only the keys it now wins, about 1/(N+1) of them,
// all onto itself. sigmactl places a new session by its first tag.
//
// The hash is fixed here and must never change (it decides where existing
// sessions were put): FNV-1a 64 over the bytes of the key, one 0x00 byte,
// then the replica name; then the SplitMix64 finalizer, which spreads the
// few bits FNV changes between similar names over all 64.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sigmad::client {

inline constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ULL;
inline constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

// FNV-1a 64 of `bytes`, continuing from `state` (the offset basis to start).
std::uint64_t Fnv1a64(std::string_view bytes,
                      std::uint64_t state = kFnvOffsetBasis);

// SplitMix64's output function (Steele, Lea, Flood 2014).
std::uint64_t MixBits(std::uint64_t x);

// The replica's score for the key: MixBits(Fnv1a64(key + '\0' + replica)).
std::uint64_t PlacementScore(std::string_view replica, std::string_view key);

// The index in `replicas` of the replica that holds `key`. Throws
// InvalidArgumentError when `replicas` is empty.
std::size_t PlaceKey(const std::vector<std::string>& replicas,
                     std::string_view key);

}  // namespace sigmad::client
