#include "sigmad/solve/list_pool.h"

#include <gtest/gtest.h>

#include <vector>

namespace sigmad {
namespace {

std::vector<int> Elements(const ListPool<int>& pool, std::uint32_t list) {
  std::vector<int> out;
  pool.ForEach(list, [&](int v) { out.push_back(v); });
  return out;
}

TEST(ListPool, ListsKeepInsertionOrderWhenInterleaved) {
  ListPool<int> pool;
  pool.Resize(3);
  pool.PushBack(0, 1);
  pool.PushBack(2, 10);
  pool.PushBack(0, 2);
  pool.PushBack(2, 20);
  pool.PushBack(0, 3);
  EXPECT_EQ(Elements(pool, 0), (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(Elements(pool, 1).empty());
  EXPECT_EQ(Elements(pool, 2), (std::vector<int>{10, 20}));
}

TEST(ListPool, PopNewestUndoesPushesNewestFirst) {
  ListPool<int> pool;
  pool.Resize(2);
  pool.PushBack(0, 1);
  pool.PushBack(1, 5);
  pool.PushBack(0, 2);  // the undone "update" pushes 2, 6 and 3
  pool.PushBack(1, 6);
  pool.PushBack(0, 3);
  pool.PopNewest(0);
  pool.PopNewest(1);
  pool.PopNewest(0);
  EXPECT_EQ(Elements(pool, 0), (std::vector<int>{1}));
  EXPECT_EQ(Elements(pool, 1), (std::vector<int>{5}));
  pool.PopNewest(1);
  pool.PopNewest(0);
  EXPECT_TRUE(Elements(pool, 0).empty());
  EXPECT_TRUE(Elements(pool, 1).empty());
  // Empty lists take elements again.
  pool.PushBack(1, 7);
  EXPECT_EQ(Elements(pool, 1), (std::vector<int>{7}));
}

TEST(ListPool, ClearAndAssignEmptyEveryList) {
  ListPool<int> pool;
  pool.Resize(2);
  pool.PushBack(0, 1);
  pool.PushBack(1, 2);
  pool.Clear();
  EXPECT_EQ(pool.num_lists(), 2u);
  EXPECT_TRUE(Elements(pool, 0).empty());
  EXPECT_TRUE(Elements(pool, 1).empty());
  pool.PushBack(1, 3);
  pool.Assign(4);
  EXPECT_EQ(pool.num_lists(), 4u);
  for (std::uint32_t l = 0; l < 4; ++l) EXPECT_TRUE(Elements(pool, l).empty());
  // Resize never shrinks and keeps what the lists hold.
  pool.PushBack(3, 9);
  pool.Resize(1);
  EXPECT_EQ(pool.num_lists(), 4u);
  EXPECT_EQ(Elements(pool, 3), (std::vector<int>{9}));
}

TEST(ListPool, ForEachMayPushToAnotherListWhileTheNodesGrow) {
  ListPool<int> pool;
  pool.Resize(2);
  for (int v = 0; v < 100; ++v) pool.PushBack(0, v);
  std::vector<int> seen;
  pool.ForEach(0, [&](int v) {
    seen.push_back(v);
    pool.PushBack(1, 2 * v);  // reallocates the pool now and then
  });
  ASSERT_EQ(seen.size(), 100u);
  for (int v = 0; v < 100; ++v) EXPECT_EQ(seen[v], v);
  const std::vector<int> doubled = Elements(pool, 1);
  ASSERT_EQ(doubled.size(), 100u);
  EXPECT_EQ(doubled[99], 198);
}

}  // namespace
}  // namespace sigmad
