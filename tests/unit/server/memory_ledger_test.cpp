// The memory ledger and the sessions' accounting against it.
#include "memory_ledger.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "limit_error.h"
#include "process_memory.h"
#include "session_registry.h"
#include "sigmad/data/nav2d.h"

namespace sigmad::server {
namespace {

SessionCreateParams D1Create() {
  SessionCreateParams input;
  input.model.Set(FactorType::kOdom,
                  DiagonalNoise(Eigen::Vector3d(0.1, 0.1, 0.1)));
  input.model.Set(FactorType::kGps,
                  DiagonalNoise(Eigen::Vector3d(1.0, 1.0, 0.1)));
  return input;
}

Trajectory D1(int steps) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.steps = steps;
  options.seed = 5;
  return GenerateNav2d(options).trajectories[0];
}

// Step t of `traj` as one request.
SessionUpdateParams Step(const Trajectory& traj, std::size_t t) {
  SessionUpdateParams input;
  input.poses.push_back({t, std::nullopt, traj.ground_truth[t], std::nullopt});
  for (const Factor& f : traj.StepFactors(t)) {
    FactorIn in;
    in.factor = f;
    in.factor.noise = DiagonalNoise();
    input.factors.push_back(in);
  }
  return input;
}

TEST(MemoryLedgerTest, SumsChangesAndRefusesGrowthPastEitherLimit) {
  MemoryLedger ledger({.max_session_bytes = 1000, .max_total_bytes = 3000});
  ledger.Change(0, 900);
  ledger.Change(0, 1500);
  ledger.Change(1500, 1200);
  EXPECT_EQ(ledger.total(), 2100u);
  EXPECT_NO_THROW(ledger.CheckGrowth("s-1", 900, 100));  // at the limit
  try {
    ledger.CheckGrowth("s-1", 900, 101);
    ADD_FAILURE() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_EQ(e.data()["limit"], "max_session_bytes");
    EXPECT_EQ(e.data()["max"], 1000);
    EXPECT_EQ(e.data()["bytes"], 1001);
    EXPECT_NE(std::string(e.what()).find("session s-1"), std::string::npos);
  }
  try {
    ledger.CheckGrowth("s-2", 0, 901);
    ADD_FAILURE() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_EQ(e.data()["limit"], "max_memory_bytes");
    EXPECT_EQ(e.data()["bytes"], 3001);
  }
  MemoryLedger unlimited({});
  EXPECT_NO_THROW(unlimited.CheckGrowth("s-1", 1u << 30, 1u << 30));
}

TEST(MemoryLedgerTest, SessionsReportTheirBytesAndGiveThemBackWhenClosed) {
  SessionRegistry registry(10);
  const Trajectory traj = D1(300);
  auto a = registry.Create(D1Create(), SessionQueue::Inline());
  auto b = registry.Create(D1Create(), SessionQueue::Inline());
  const std::size_t empty = a->memory_bytes();
  EXPECT_GT(empty, 0u);
  EXPECT_EQ(registry.memory().total(), 2 * empty);
  for (std::size_t t = 0; t < traj.num_steps(); ++t) a->Apply(Step(traj, t));
  // Between measures the figure is estimated from the last one: near the
  // count made now.
  const std::size_t estimated = a->memory_bytes();
  const std::size_t measured = a->MeasureMemory();
  EXPECT_GT(measured, empty + 300 * 500);
  EXPECT_GT(estimated, measured * 8 / 10);
  EXPECT_LT(estimated, measured * 12 / 10);
  EXPECT_EQ(a->memory_bytes(), measured);
  EXPECT_EQ(registry.memory().total(), measured + b->memory_bytes());
  EXPECT_TRUE(registry.Close(a->id()));
  a.reset();  // the last holder: its bytes leave the ledger
  EXPECT_EQ(registry.memory().total(), b->memory_bytes());
}

TEST(MemoryLedgerTest, AGrowthPastTheSessionLimitIsRefusedAndChangesNothing) {
  SessionRegistry registry(10, {.max_session_bytes = 60000});
  const Trajectory traj = D1(200);
  auto s = registry.Create(D1Create(), SessionQueue::Inline());
  std::size_t t = 0;
  bool refused = false;
  for (; t < traj.num_steps() && !refused; ++t) {
    try {
      s->CheckGrowth(1);
      s->Apply(Step(traj, t));
    } catch (const LimitError& e) {
      refused = true;
      EXPECT_EQ(e.data()["limit"], "max_session_bytes");
      EXPECT_GT(e.data()["bytes"].get<std::size_t>(), 60000u);
      // Near the limit the refusal rests on a count, not on the estimate.
      const std::size_t counted = s->memory_bytes();
      EXPECT_EQ(s->MeasureMemory(), counted);
      EXPECT_EQ(e.data()["bytes"], counted + s->bytes_per_pose());
    }
  }
  ASSERT_TRUE(refused);
  EXPECT_GT(s->poses(), 10u);
  EXPECT_EQ(s->poses(), t - 1);  // the refused step is not in
  // The last accepted step may have grown the arrays past the limit by
  // their growth (by half or double), no more.
  EXPECT_LT(s->MeasureMemory(), 60000u * 3 / 2);
}

TEST(MemoryLedgerTest, ANewSessionIsRefusedWhenTheTotalIsFull) {
  SessionRegistry registry(10, {.max_total_bytes = 3 * kNewSessionBytesGuess});
  std::vector<std::shared_ptr<Session>> open;
  EXPECT_THROW(for (int i = 0; i < 10; ++i) open.push_back(
                   registry.Create(D1Create(), SessionQueue::Inline())),
               LimitError);
  EXPECT_GE(open.size(), 1u);
  EXPECT_LT(open.size(), 10u);
  // Closing one makes room again.
  registry.Close(open.back()->id());
  open.pop_back();
  EXPECT_NO_THROW(
      open.push_back(registry.Create(D1Create(), SessionQueue::Inline())));
}

TEST(ProcessMemoryTest, ReadsCgroupLimitsAndTheMachinesMemory) {
  EXPECT_EQ(ParseCgroupMemoryLimit("536870912\n"), 536870912u);
  EXPECT_EQ(ParseCgroupMemoryLimit("max\n"), 0u);
  EXPECT_EQ(ParseCgroupMemoryLimit(""), 0u);
  EXPECT_EQ(ParseCgroupMemoryLimit("12ab"), 0u);
  // What the daemon defaults its limit from: some memory, no more than
  // the machine has.
  const std::size_t bytes = PhysicalMemoryBytes();
  EXPECT_GT(bytes, 0u);
  EXPECT_LE(bytes, static_cast<std::size_t>(sysconf(_SC_PHYS_PAGES)) *
                       static_cast<std::size_t>(sysconf(_SC_PAGESIZE)));
  EXPECT_GT(ResidentBytes(), 0u);
}

}  // namespace
}  // namespace sigmad::server
