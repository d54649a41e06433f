// The kinds of factor (DESIGN.md §2). A noise model maps each learned type to
// its sigmas; factors of one type share them.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace sigmad {

enum class FactorType : std::uint8_t {
  kOdom,  // between consecutive poses: e = Log((s·z)⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ)
  kBetween,  // the same between any two poses (loop closures)
  kGps,      // full-pose absolute measurement: e = Log(z⁻¹ ∘ xᵢ)
  kGpsXy,    // position-only absolute measurement: e = tᵢ − z
  kPrior,    // full-pose anchor with fixed sigmas, never learned
  kRange,    // range to a known beacon b: e = ‖tᵢ − b‖ + β − z
  kHeading,  // compass: e = wrap(φᵢ + β − z)
  // Bearing and range from pose i to variable j, a 2D point (a landmark) or
  // a pose (another robot): e = (wrap(b(d) − z_b), ‖d‖ − z_r) with
  // d = Rᵢᵀ(p − tᵢ) (bearing_range_factor.h).
  kBearingRange,
  // On SE(3) poses (the tangent (ρ, φ) = (x, y, z, φx, φy, φz) of se3.h);
  // range above also joins an SE(3) pose to a beacon or a 3D point.
  kOdom3,  // between consecutive poses: e = Log((s·z)⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ) ∈ R⁶
  kBetween3,  // the same between any two poses (loop closures)
  kGps3,  // full-pose fix (motion capture, GNSS/INS): e = Log(z⁻¹ ∘ xᵢ)
  kPrior3,    // full-pose anchor with fixed sigmas, never learned
  kGpsXyz,    // position fix: e = tᵢ − z ∈ R³
  kAltitude,  // barometer: e = t_z(xᵢ) + β − z
  kGravity,  // measured up direction u in the body: e ∈ R², gravity_factor.h
};

inline constexpr int kNumFactorTypes = 15;
inline constexpr std::array<FactorType, kNumFactorTypes> kAllFactorTypes = {
    FactorType::kOdom,     FactorType::kBetween,      FactorType::kGps,
    FactorType::kGpsXy,    FactorType::kPrior,        FactorType::kRange,
    FactorType::kHeading,  FactorType::kBearingRange, FactorType::kOdom3,
    FactorType::kBetween3, FactorType::kGps3,         FactorType::kPrior3,
    FactorType::kGpsXyz,   FactorType::kAltitude,     FactorType::kGravity};

// "odom", "between", "gps", "gps_xy", "prior", "range", "heading",
// "bearing_range", "odom3", "between3", "gps3", "prior3", "gps_xyz",
// "altitude", "gravity".
std::string_view FactorTypeName(FactorType type);
std::optional<FactorType> ParseFactorType(std::string_view name);

// Whether a type measures SE(3) poses (range measures either).
constexpr bool FactorIs3d(FactorType type) {
  return static_cast<int>(type) >= static_cast<int>(FactorType::kOdom3);
}

// Number of keys (1 or 2) and error dimension (1, 2, 3 or 6).
constexpr int FactorArity(FactorType type) {
  return type == FactorType::kOdom || type == FactorType::kBetween ||
                 type == FactorType::kBearingRange ||
                 type == FactorType::kOdom3 || type == FactorType::kBetween3
             ? 2
             : 1;
}
constexpr int FactorDim(FactorType type) {
  switch (type) {
    case FactorType::kGpsXy:
    case FactorType::kBearingRange:
    case FactorType::kGravity:
      return 2;
    case FactorType::kRange:
    case FactorType::kHeading:
    case FactorType::kAltitude:
      return 1;
    case FactorType::kOdom3:
    case FactorType::kBetween3:
    case FactorType::kGps3:
    case FactorType::kPrior3:
      return 6;
    default:
      return 3;
  }
}
// Whether a type is an anchor with fixed sigmas (prior, prior3).
constexpr bool FactorIsPrior(FactorType type) {
  return type == FactorType::kPrior || type == FactorType::kPrior3;
}
// The name of error component d: "x", "y", "theta" for SE(2) poses, "x",
// "y" for gps_xy, "bearing", "range" for bearing_range, "x", "y", "z", "rx",
// "ry", "rz" for SE(3) poses (ρ, then φ), "x", "y", "z" for gps_xyz, "roll",
// "pitch" for gravity (its chart's components at a level measurement),
// "sigma" for the one component of range, heading and altitude (so that the
// learned sigma reads "range.sigma").
std::string_view FactorComponentName(FactorType type, int d);

// Which corrections of the measurement a type's model may carry
// (DESIGN.md §2): a bias β added to the prediction, one per component of
// the error that has one (range, heading: 1; bearing_range: 2, a bearing
// offset β_b and a range offset β_r), a scale s of a relative translation
// (odometry: wheel-radius calibration).
constexpr int FactorBiasDim(FactorType type) {
  switch (type) {
    case FactorType::kRange:
    case FactorType::kHeading:
    case FactorType::kAltitude:
      return 1;
    case FactorType::kBearingRange:
      return 2;
    default:
      return 0;
  }
}
constexpr bool FactorTakesBias(FactorType type) {
  return FactorBiasDim(type) > 0;
}
// The name of bias component d, as learn names, model files and formulas
// write it: "bias" for a type with one bias, "bias_bearing" and
// "bias_range" for bearing_range.
std::string_view FactorBiasName(FactorType type, int d);
constexpr bool FactorTakesScale(FactorType type) {
  return type == FactorType::kOdom || type == FactorType::kBetween ||
         type == FactorType::kOdom3 || type == FactorType::kBetween3;
}

}  // namespace sigmad
