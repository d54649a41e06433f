#include "sigmad/graph/between_factor.h"

namespace sigmad {

Vector3 BetweenError(const SE2& z, const SE2& xi, const SE2& xj,
                     Matrix3* J_e_xi, Matrix3* J_e_xj) {
  // h = xᵢ⁻¹xⱼ, e = Log(z⁻¹h). With dh/dxᵢ = -Ad(h⁻¹), dh/dxⱼ = I and
  // d(z⁻¹h)/dh = I: de/dxᵢ = -Jr⁻¹(e) Ad(h⁻¹), de/dxⱼ = Jr⁻¹(e).
  const SE2 h = xi.Between(xj);
  Matrix3 J_e_h;
  const Vector3 e = z.Between(h).Log(J_e_xi || J_e_xj ? &J_e_h : nullptr);
  if (J_e_xi) *J_e_xi = -J_e_h * h.Inverse().Adjoint();
  if (J_e_xj) *J_e_xj = J_e_h;
  return e;
}

}  // namespace sigmad
