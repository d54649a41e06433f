// Diagonal Gaussian noise Σ = diag(σ²) of dimension 1, 2 or 3. The sigmas are
// the learned parameters θ of a factor type (DESIGN.md §2).
#pragma once

#include <Eigen/Core>
#include <string>

namespace sigmad {

class DiagonalNoise {
 public:
  DiagonalNoise() = default;  // 3-dimensional unit noise
  // Throws InvalidArgumentError unless 1 to 3 sigmas, all finite and > 0.
  explicit DiagonalNoise(const Eigen::VectorXd& sigmas);
  static DiagonalNoise Isotropic(int dim, double sigma);

  // An empty string when the sigmas are usable, else what is wrong.
  static std::string Validate(const Eigen::VectorXd& sigmas);

  int dim() const { return dim_; }
  // σ, padded with 1 past dim().
  const Eigen::Vector3d& sigmas() const { return sigmas_; }
  Eigen::VectorXd SigmasVector() const { return sigmas_.head(dim_); }
  // 1/σ, padded with 0 past dim(), so whitened padding rows vanish.
  // Computed when asked (not stored: a factor is kept per measurement and
  // three divisions cost less than the 24 bytes each would hold).
  Eigen::Vector3d inv_sigmas() const {
    return {1.0 / sigmas_[0], dim_ > 1 ? 1.0 / sigmas_[1] : 0.0,
            dim_ > 2 ? 1.0 / sigmas_[2] : 0.0};
  }

  // Σ^{-1/2} e.
  Eigen::Vector3d Whiten(const Eigen::Vector3d& e) const {
    return inv_sigmas().cwiseProduct(e);
  }
  // eᵀ Σ⁻¹ e.
  double SquaredMahalanobis(const Eigen::Vector3d& e) const {
    return Whiten(e).squaredNorm();
  }

 private:
  int dim_ = 3;
  Eigen::Vector3d sigmas_ = Eigen::Vector3d::Ones();
};

}  // namespace sigmad
