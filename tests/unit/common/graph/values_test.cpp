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

}  // namespace
}  // namespace sigmad
