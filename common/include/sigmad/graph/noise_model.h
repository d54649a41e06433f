// Diagonal Gaussian noise Σ = diag(σ²) of dimension 1 to 6 (6: a relative
// pose in SE(3)). The sigmas are the learned parameters θ of a factor type
// (DESIGN.md §2). 48 bytes: the dimension is the count of sigmas before the
// first 0 of the padding (a sigma is > 0), not a field of its own.
#pragma once

#include <Eigen/Core>
#include <string>

namespace sigmad {

class DiagonalNoise {
 public:
  static constexpr int kMaxDim = 6;
  using Sigmas = Eigen::Matrix<double, kMaxDim, 1>;

  DiagonalNoise() = default;  // 3-dimensional unit noise
  // Throws InvalidArgumentError unless 1 to 6 sigmas, all finite and > 0.
  explicit DiagonalNoise(const Eigen::VectorXd& sigmas);
  static DiagonalNoise Isotropic(int dim, double sigma);

  // An empty string when the sigmas are usable, else what is wrong.
  static std::string Validate(const Eigen::VectorXd& sigmas);

  int dim() const {
    int d = 1;
    while (d < kMaxDim && sigmas_[d] != 0.0) ++d;
    return d;
  }
  // σ, padded with 0 past dim().
  const Sigmas& sigmas() const { return sigmas_; }
  Eigen::VectorXd SigmasVector() const { return sigmas_.head(dim()); }
  // 1/σ of the first three components, padded with 0 past dim(), so
  // whitened padding rows vanish: the 2D kernels' row scale. Computed when
  // asked (not stored: a factor is kept per measurement and three divisions
  // cost less than the 24 bytes each would hold).
  Eigen::Vector3d inv_sigmas() const { return InvSigmas<3>(); }
  // The same for the first E components, E ≤ 6.
  template <int E>
  Eigen::Matrix<double, E, 1> InvSigmas() const {
    static_assert(E >= 1 && E <= kMaxDim);
    Eigen::Matrix<double, E, 1> out;
    for (int i = 0; i < E; ++i) {
      out[i] = sigmas_[i] != 0.0 ? 1.0 / sigmas_[i] : 0.0;
    }
    return out;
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
  Sigmas sigmas_ = (Sigmas() << 1.0, 1.0, 1.0, 0.0, 0.0, 0.0).finished();
};

}  // namespace sigmad
