#include "sigmad/linear/normal_equations.h"

#include <gtest/gtest.h>

#include "../testing/landmark_graph.h"
#include "../testing/numerical_derivative.h"
#include "../testing/small_graphs.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

// Dense whitened Jacobian of all factors by central differences on the
// right perturbation of every pose, and the whitened error vector.
void DenseLinearization(const FactorGraph& graph, const Values& values,
                        Eigen::MatrixXd* A, Eigen::VectorXd* b) {
  const Eigen::Index n = static_cast<Eigen::Index>(3 * values.size());
  A->setZero(static_cast<Eigen::Index>(3 * graph.size()), n);
  b->setZero(static_cast<Eigen::Index>(3 * graph.size()));
  auto whitened = [&](const Factor& f, const Values& v) {
    const SE2* x1 = f.arity() == 2 ? &v.At(f.keys[1]) : nullptr;
    return f.noise.Whiten(FactorError(f, v.At(f.keys[0]), x1));
  };
  for (std::size_t i = 0; i < graph.size(); ++i) {
    const Factor& f = graph[i];
    b->segment<3>(3 * i) = whitened(f, values);
    for (int k = 0; k < f.arity(); ++k) {
      const std::size_t slot = values.Slot(f.keys[k]);
      for (int c = 0; c < 3; ++c) {
        Vector3 d = Vector3::Zero();
        d[c] = 1e-6;
        Values plus = values, minus = values;
        plus.pose_at_slot(slot) = values.pose_at_slot(slot).Retract(d);
        minus.pose_at_slot(slot) = values.pose_at_slot(slot).Retract(-d);
        A->block<3, 1>(3 * i, 3 * slot + c) =
            (whitened(f, plus) - whitened(f, minus)) / 2e-6;
      }
    }
  }
}

TEST(NormalEquations, MatchDenseJacobiansOnALoopWithGps) {
  testing::Problem p = testing::NoisyLoop(12, 3);
  p.graph.Add(Factor::Gps(4, SE2(1, 2, 0.3),
                          DiagonalNoise(Eigen::Vector3d(1, 2, 0.5))));
  p.graph.Add(Factor::GpsXy(7, Vector2(3, 4),
                            DiagonalNoise(Eigen::Vector2d(0.5, 0.7))));
  p.graph.Add(Factor::Between(9, 2, SE2(3, 1, 2.0), DiagonalNoise()));
  NormalEquations normal(p.graph, p.initial);
  const double error = normal.Assemble(p.graph, p.initial);
  EXPECT_NEAR(error, p.graph.Error(p.initial), 1e-12 * error);

  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  DenseLinearization(p.graph, p.initial, &A, &b);
  const Eigen::MatrixXd H_dense = A.transpose() * A;
  const Eigen::MatrixXd H_upper = Eigen::MatrixXd(normal.hessian());
  const Eigen::MatrixXd H = H_upper.selfadjointView<Eigen::Upper>();
  EXPECT_LT((H - H_dense).norm(), 1e-5 * H_dense.norm());
  EXPECT_LT((normal.gradient() - A.transpose() * b).norm(),
            1e-5 * normal.gradient().norm());
  // Only the upper triangle is stored.
  EXPECT_LT(
      Eigen::MatrixXd(H_upper.triangularView<Eigen::StrictlyLower>()).norm(),
      1e-300);

  const Eigen::VectorXd delta = Eigen::VectorXd::LinSpaced(H.rows(), -1, 1);
  EXPECT_NEAR(normal.QuadraticForm(delta), delta.dot(H * delta),
              1e-9 * delta.dot(H * delta));
}

TEST(NormalEquations, DampingAddsScaledDiagonal) {
  const testing::Problem p = testing::GpsChain(5, 1);
  NormalEquations normal(p.graph, p.initial);
  normal.Assemble(p.graph, p.initial);
  Eigen::SparseMatrix<double> damped;
  normal.Damped(0.5, 1e-6, &damped);
  const Eigen::MatrixXd H(normal.hessian());
  const Eigen::MatrixXd D(damped);
  Eigen::MatrixXd expected = H;
  expected.diagonal() += 0.5 * H.diagonal().cwiseMax(1e-6);
  EXPECT_LT((D - expected).norm(), 1e-12 * H.norm());
}

// Mixed block sizes (poses 3, landmarks 2; DESIGN.md §3a): the gradient is
// that of the cost by central differences on every variable's tangent, and
// at exact measurements (zero residuals) H is the cost's Hessian.
Values Perturbed(const Values& values, std::size_t slot, int c, double h) {
  double xi[3] = {0.0, 0.0, 0.0};
  xi[c] = h;
  Values out = values;
  out.Retract(slot, xi);
  return out;
}

class MixedNormalEquations : public ::testing::TestWithParam<bool> {};

TEST_P(MixedNormalEquations, GradientAndHessianOfTheCost) {
  const testing::Problem p =
      testing::LandmarkProblem(10, 6, 0.0, 4, GetParam());
  ASSERT_FALSE(p.truth.all_poses());
  NormalEquations normal(p.graph, p.initial);
  const double error = normal.Assemble(p.graph, p.initial);
  EXPECT_NEAR(error, p.graph.Error(p.initial), 1e-12 * error);
  const Eigen::Index n = static_cast<Eigen::Index>(p.initial.TangentDim());
  ASSERT_EQ(normal.gradient().size(), n);
  Eigen::VectorXd numeric(n);
  for (std::size_t s = 0; s < p.initial.size(); ++s) {
    for (int c = 0; c < p.initial.dim(s); ++c) {
      const double h = 1e-6;
      numeric[static_cast<Eigen::Index>(normal.offset(s)) + c] =
          (p.graph.Error(Perturbed(p.initial, s, c, h)) -
           p.graph.Error(Perturbed(p.initial, s, c, -h))) /
          (2 * h);
    }
  }
  EXPECT_TRUE(normal.gradient().isApprox(numeric, 1e-6))
      << (normal.gradient() - numeric).cwiseAbs().maxCoeff();

  normal.Assemble(p.graph, p.truth);
  const Eigen::MatrixXd H =
      Eigen::MatrixXd(normal.hessian()).selfadjointView<Eigen::Upper>();
  // Second differences of the cost on pairs of tangent coordinates.
  std::vector<std::pair<std::size_t, int>> coords;
  for (std::size_t s = 0; s < p.truth.size(); ++s) {
    for (int c = 0; c < p.truth.dim(s); ++c) coords.emplace_back(s, c);
  }
  const double h = 1e-4;
  double worst = 0.0;
  for (std::size_t i = 0; i < coords.size(); ++i) {
    for (std::size_t j = 0; j < coords.size(); ++j) {
      const auto [si, ci] = coords[i];
      const auto [sj, cj] = coords[j];
      auto cost = [&](double a, double b) {
        return p.graph.Error(
            Perturbed(Perturbed(p.truth, si, ci, a), sj, cj, b));
      };
      const double numeric_ij =
          (cost(h, h) - cost(h, -h) - cost(-h, h) + cost(-h, -h)) / (4 * h * h);
      worst = std::max(worst,
                       std::abs(numeric_ij - H(static_cast<Eigen::Index>(i),
                                               static_cast<Eigen::Index>(j))) /
                           (1.0 + std::abs(numeric_ij)));
    }
  }
  EXPECT_LT(worst, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(LandmarksLastOrFirst, MixedNormalEquations,
                         ::testing::Bool());

TEST(NormalEquations, RefuseAFactorOnAVariableOfAKindItDoesNotTake) {
  Values v;
  v.Insert(0, SE2());
  v.InsertPoint(1, Vector2(1, 1));
  FactorGraph graph;
  graph.Add(Factor::Odom(0, 1, SE2(), DiagonalNoise()));
  try {
    NormalEquations normal(graph, v);
    FAIL() << "odometry to a point";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("odom factor on variable 1, a point2"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sigmad
