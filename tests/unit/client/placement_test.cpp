// Rendezvous placement of session tags over replica names: the hash as
// defined (checked against a separate byte-by-byte computation and FNV's
// published values), pinned placements, balance, and that adding a replica
// moves only the keys the new one wins.
#include "lib/placement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "sigmad/error.h"

namespace sigmad::client {
namespace {

// The definition, computed here on its own: FNV-1a 64 over key, 0x00,
// replica, then SplitMix64's finalizer.
std::uint64_t ReferenceScore(const std::string& replica,
                             const std::string& key) {
  std::string bytes = key;
  bytes.push_back('\0');
  bytes += replica;
  std::uint64_t h = 14695981039346656037ULL;  // offset basis
  for (unsigned char c : bytes) {
    h = (h ^ c) * 1099511628211ULL;  // FNV prime 2^40 + 2^8 + 0xb3
  }
  h ^= h >> 30;
  h *= 13787848793156543929ULL;
  h ^= h >> 27;
  h *= 10723151780598845931ULL;
  h ^= h >> 31;
  return h;
}

std::vector<std::string> Replicas(int n) {
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) {
    names.push_back("sigmad-" + std::to_string(i) + ".sigmad:7474");
  }
  return names;
}

TEST(PlacementTest, Fnv1aMatchesPublishedValues) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
  // Continuing from a state is hashing the concatenation.
  EXPECT_EQ(Fnv1a64("bar", Fnv1a64("foo")), Fnv1a64("foobar"));
}

TEST(PlacementTest, ScoreIsTheDefinition) {
  for (const std::string& replica : Replicas(4)) {
    for (const std::string key : {"", "train", "test", "run-17", "ünï"}) {
      EXPECT_EQ(PlacementScore(replica, key), ReferenceScore(replica, key))
          << replica << " " << key;
    }
  }
  // The separator keeps ("ab", "c") apart from ("a", "bc").
  EXPECT_NE(PlacementScore("c", "ab"), PlacementScore("bc", "a"));
}

TEST(PlacementTest, PlaceKeyTakesTheHighestScore) {
  const std::vector<std::string> names = Replicas(5);
  for (int k = 0; k < 200; ++k) {
    const std::string key = "tag-" + std::to_string(k);
    std::size_t best = 0;
    for (std::size_t i = 1; i < names.size(); ++i) {
      if (ReferenceScore(names[i], key) > ReferenceScore(names[best], key)) {
        best = i;
      }
    }
    EXPECT_EQ(PlaceKey(names, key), best) << key;
  }
}

// These placements must never change: they say where existing sessions
// are. (README's example uses the first.)
TEST(PlacementTest, PinnedPlacements) {
  const std::vector<std::string> names = Replicas(3);
  EXPECT_EQ(names[PlaceKey(names, "train")], "sigmad-2.sigmad:7474");
  EXPECT_EQ(names[PlaceKey(names, "test")], "sigmad-0.sigmad:7474");
  EXPECT_EQ(names[PlaceKey(names, "run-1")], "sigmad-1.sigmad:7474");
}

TEST(PlacementTest, OrderOfTheListDoesNotMatter) {
  std::vector<std::string> names = Replicas(4);
  std::vector<std::string> reversed(names.rbegin(), names.rend());
  for (int k = 0; k < 200; ++k) {
    const std::string key = "k" + std::to_string(k);
    EXPECT_EQ(names[PlaceKey(names, key)], reversed[PlaceKey(reversed, key)]);
  }
}

TEST(PlacementTest, KeysSpreadEvenly) {
  const std::vector<std::string> names = Replicas(3);
  std::vector<int> counts(3, 0);
  for (int k = 0; k < 3000; ++k) {
    ++counts[PlaceKey(names, "session-tag-" + std::to_string(k))];
  }
  for (int c : counts) {
    EXPECT_GT(c, 850);  // 1000 expected; a binomial sd is about 26
    EXPECT_LT(c, 1150);
  }
}

TEST(PlacementTest, AddingAReplicaMovesAboutOneNthOntoItself) {
  const std::vector<std::string> three = Replicas(3);
  const std::vector<std::string> four = Replicas(4);
  const int keys = 4000;
  int moved = 0;
  for (int k = 0; k < keys; ++k) {
    const std::string key = "run-" + std::to_string(k);
    const std::string& before = three[PlaceKey(three, key)];
    const std::string& after = four[PlaceKey(four, key)];
    if (before != after) {
      ++moved;
      EXPECT_EQ(after, four[3]) << key << " moved between old replicas";
    }
  }
  // 1/4 expected (1000 of 4000; a binomial sd is about 27).
  EXPECT_GT(moved, 850);
  EXPECT_LT(moved, 1150);
}

TEST(PlacementTest, RemovingAReplicaMovesOnlyItsKeys) {
  const std::vector<std::string> four = Replicas(4);
  const std::vector<std::string> three = {four[0], four[2], four[3]};
  for (int k = 0; k < 1000; ++k) {
    const std::string key = "run-" + std::to_string(k);
    const std::string& before = four[PlaceKey(four, key)];
    if (before != four[1]) {
      EXPECT_EQ(three[PlaceKey(three, key)], before);
    }
  }
}

TEST(PlacementTest, NoReplicaIsAnError) {
  EXPECT_THROW(PlaceKey({}, "train"), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad::client
