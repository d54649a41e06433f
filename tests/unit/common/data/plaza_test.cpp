#include "sigmad/data/plaza.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../testing/data_dir.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor_graph.h"
#include "sigmad/solve/batch_solver.h"

namespace sigmad {
namespace {

std::string PlazaDir() { return testing::DataFile("plaza"); }

TEST(Plaza, ReadsBothRunsWithTheCountsOfTheirReadme) {
  const PlazaRun one = ReadPlazaRun(PlazaDir(), "plaza1");
  EXPECT_EQ(one.ground_truth.size(), 9658u);
  EXPECT_EQ(one.odometry.size(), 9657u);
  EXPECT_EQ(one.ranges.size(), 3529u);
  EXPECT_EQ(one.beacons.size(), 4u);
  EXPECT_TRUE(one.beacons.contains(5) && one.beacons.contains(6));
  const PlazaRun two = ReadPlazaRun(PlazaDir(), "plaza2");
  EXPECT_EQ(two.ground_truth.size(), 4091u);
  EXPECT_EQ(two.ranges.size(), 1816u);
}

TEST(Plaza, WindowsCoverEveryPoseOnce) {
  const PlazaRun run = ReadPlazaRun(PlazaDir(), "plaza1");
  PlazaOptions options;
  options.window = 500;
  PlazaSummary summary;
  const Dataset d = PlazaDataset(run, options, &summary);
  // 9658 = 19 × 500 + 158: the remainder (< 250) joins the last window.
  EXPECT_EQ(summary.windows, 19);
  EXPECT_EQ(d.trajectories.size(), 19u);
  EXPECT_EQ(d.trajectories.back().num_steps(), 658u);
  EXPECT_EQ(summary.poses, 9658);
  EXPECT_EQ(summary.late_ranges, 0) << "kNext attaches to the arrival pose";
  EXPECT_EQ(summary.ranges + summary.ranges_dropped, 3529);
  std::size_t ranges = 0;
  for (const Trajectory& t : d.trajectories) {
    EXPECT_FALSE(t.ground_truth_heading);
    EXPECT_TRUE(t.has_ground_truth());
    for (const Factor& f : t.factors()) {
      ranges += f.type == FactorType::kRange ? 1 : 0;
      if (f.type == FactorType::kRange) {
        EXPECT_EQ(f.beacon_xy(), run.beacons.at(f.beacon));
        EXPECT_TRUE(f.robust().enabled()) << "the example model's Tukey";
      }
      if (f.type == FactorType::kOdom) {
        // The time it spans, for models per second.
        ASSERT_TRUE(f.features.Get("dt").has_value());
        EXPECT_GT(*f.features.Get("dt"), 0.17);
        EXPECT_LT(*f.features.Get("dt"), 0.24);
      }
    }
  }
  EXPECT_EQ(ranges, static_cast<std::size_t>(summary.ranges));
  // Each window starts at the ground truth's position.
  const Trajectory& second = d.trajectories[1];
  EXPECT_EQ(second.ground_truth[0].x(), run.ground_truth[500].x);
  EXPECT_EQ(*second.StepFactors(1)[0].features.Get("dt"),
            run.ground_truth[501].t - run.ground_truth[500].t);
  EXPECT_EQ(second.StepFactors(0)[0].type, FactorType::kPrior);
  EXPECT_EQ(second.StepFactors(0)[0].z.translation(),
            Vector2(run.ground_truth[500].x, run.ground_truth[500].y));
}

TEST(Plaza, NearestAttachmentMakesLateRanges) {
  const PlazaRun run = ReadPlazaRun(PlazaDir(), "plaza2");
  PlazaOptions options;
  options.window = 0;
  options.attach = RangeAttachment::kNearest;
  PlazaSummary summary;
  const Dataset d = PlazaDataset(run, options, &summary);
  ASSERT_EQ(d.trajectories.size(), 1u);
  EXPECT_EQ(d.trajectories[0].num_steps(), 4091u);
  EXPECT_GT(summary.late_ranges, 0);
  EXPECT_LT(summary.late_ranges, summary.ranges);
  // A late range sits in a later step than its pose, and its pose is the
  // one nearest in time to the range.
  int late = 0;
  for (std::size_t t = 0; t < d.trajectories[0].num_steps(); ++t) {
    for (const Factor& f : d.trajectories[0].StepFactors(t)) {
      if (f.type == FactorType::kRange && f.keys[0] < t) ++late;
    }
  }
  EXPECT_EQ(late, summary.late_ranges);
}

TEST(Plaza, TheStartHeadingIsTheDirectionOfTravel) {
  // Plaza1's heading column follows the odometry; Plaza2's points
  // backwards (README). The start heading is taken from the positions.
  for (const char* name : {"plaza1", "plaza2"}) {
    const PlazaRun run = ReadPlazaRun(PlazaDir(), name);
    PlazaOptions options;
    options.window = 0;
    const Dataset d = PlazaDataset(run, options);
    const Trajectory& t = d.trajectories[0];
    // Dead reckoning from the start: after 50 poses it is within a few
    // metres of the ground truth only if the start heading is right.
    SE2 x = t.StepFactors(0)[0].z;
    for (std::size_t k = 1; k <= 50; ++k) x = x * t.StepFactors(k)[0].z;
    const double miss =
        (x.translation() - t.ground_truth[50].translation()).norm();
    EXPECT_LT(miss, 3.0) << name;
  }
}

TEST(Plaza, BadFilesAreNamedWithTheirLine) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("sigmad_plaza_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* part : {"ground_truth", "odometry", "ranges", "beacons"}) {
    std::filesystem::copy_file(
        PlazaDir() + "/plaza2_" + part + ".txt",
        dir / (std::string("run_") + part + ".txt"),
        std::filesystem::copy_options::overwrite_existing);
  }
  EXPECT_NO_THROW(ReadPlazaRun(dir.string(), "run"));
  std::ofstream(dir / "run_ranges.txt", std::ios::app) << "4000.0 2 9 3.0\n";
  try {
    ReadPlazaRun(dir.string(), "run");
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("run_ranges.txt:1818"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("beacon 9"), std::string::npos);
  }
  std::ofstream(dir / "run_odometry.txt", std::ios::app) << "1 2\n";
  EXPECT_THROW(ReadPlazaRun(dir.string(), "run"), ParseError);
  EXPECT_THROW(ReadPlazaRun(dir.string(), "nothing"), IoError);
  std::filesystem::remove_all(dir);

  PlazaOptions bad;
  bad.window = 1;
  EXPECT_FALSE(bad.Validate().empty());
}

}  // namespace
}  // namespace sigmad
