#include "sigmad/graph/values.h"

#include <gtest/gtest.h>

#include "sigmad/error.h"

namespace sigmad {
namespace {

TEST(Values, InsertAtAndSlotsInInsertionOrder) {
  Values v;
  v.Insert(7, SE2(1, 2, 0.3));
  v.Insert(3, SE2(4, 5, 0.6));
  EXPECT_EQ(v.size(), 2u);
  EXPECT_EQ(v.Slot(7), 0u);
  EXPECT_EQ(v.Slot(3), 1u);
  EXPECT_DOUBLE_EQ(v.At(3).x(), 4.0);
  EXPECT_TRUE(v.Contains(7));
  EXPECT_FALSE(v.Contains(1));
  EXPECT_EQ(v.keys(), (std::vector<Key>{7, 3}));
}

TEST(Values, DuplicateInsertThrowsAndInsertOrAssignOverwrites) {
  Values v;
  v.Insert(1, SE2());
  EXPECT_THROW(v.Insert(1, SE2()), InvalidArgumentError);
  v.InsertOrAssign(1, SE2(9, 0, 0));
  EXPECT_DOUBLE_EQ(v.At(1).x(), 9.0);
  EXPECT_EQ(v.size(), 1u);
}

TEST(Values, MissingKeyNamesIt) {
  Values v;
  try {
    v.At(42);
    FAIL() << "expected NotFoundError";
  } catch (const NotFoundError& e) {
    EXPECT_NE(std::string(e.what()).find("42"), std::string::npos);
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
}

// Consecutive keys need no map; the first key out of sequence builds one,
// and every lookup stays right across the switch and truncations.
TEST(Values, LookupsHoldAcrossTheSwitchFromConsecutiveKeysToAMap) {
  Values v;
  for (Key k = 100; k < 110; ++k) v.Insert(k, SE2(double(k), 0, 0));
  const std::size_t consecutive_bytes = v.MemoryBytes();
  EXPECT_EQ(v.Slot(105), 5u);
  EXPECT_FALSE(v.Contains(99));
  EXPECT_FALSE(v.Contains(110));
  EXPECT_THROW(v.Insert(104, SE2()), InvalidArgumentError);
  v.Insert(7, SE2(7, 0, 0));  // out of sequence
  EXPECT_GT(v.MemoryBytes(), consecutive_bytes);
  EXPECT_EQ(v.Slot(7), 10u);
  EXPECT_EQ(v.Slot(100), 0u);
  EXPECT_EQ(v.Slot(109), 9u);
  EXPECT_FALSE(v.Contains(110));
  EXPECT_THROW(v.Insert(109, SE2()), InvalidArgumentError);
  v.Insert(110, SE2(110, 0, 0));
  EXPECT_EQ(v.Slot(110), 11u);
  v.Truncate(10);
  EXPECT_FALSE(v.Contains(7));
  EXPECT_FALSE(v.Contains(110));
  EXPECT_DOUBLE_EQ(v.At(103).x(), 103.0);
  v.Insert(7, SE2(-7, 0, 0));
  EXPECT_DOUBLE_EQ(v.At(7).x(), -7.0);
  v.Clear();
  EXPECT_FALSE(v.Contains(100));
  v.Insert(5, SE2());
  v.Insert(6, SE2());
  EXPECT_EQ(v.Slot(6), 1u);
}

TEST(Values, KeysAtTheTopOfTheRangeDoNotWrapAround) {
  Values v;
  const Key top = ~Key{0};
  v.Insert(top, SE2(1, 0, 0));
  v.Insert(0, SE2(2, 0, 0));  // top + 1 wraps to 0: not the next key
  EXPECT_EQ(v.Slot(top), 0u);
  EXPECT_EQ(v.Slot(0), 1u);
  EXPECT_FALSE(v.Contains(1));
  Values w;
  w.Insert(top - 1, SE2());
  w.Insert(top, SE2());
  EXPECT_EQ(w.Slot(top), 1u);
  EXPECT_FALSE(w.Contains(0));
}

}  // namespace
}  // namespace sigmad
