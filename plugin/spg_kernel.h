/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   Stateless force-law kernels of the soft-particle-glass model, shared by
   PairSPG::compute(), PairSPG::single(), the stiffness bound of the time
   step and the Hessian: the elastic law and the near-field drag. All quantities are reduced by the prefactor (4/3) E*:

     force      f  = (4/3) E* Rc^2 phi(eps)         phi  = C eps^n
     energy     U  = (4/3) E* Rc^3 psi(eps)         psi  = int_0^eps phi
     stiffness  df/dh = (4/3) E* Rc dphi(eps)       dphi = d phi / d eps

   with eps = (Ri + Rj - r) / Rc the dimensionless overlap, Rc = Ri Rj /
   (Ri + Rj) and h = eps Rc the overlap distance.  The EHD drag needs
   sqrt(C eps^((2n+1)/2)) = sqrt(phi sqrt(eps)), so no law needs pow() for it.
------------------------------------------------------------------------- */

#ifndef SPG_KERNEL_H
#define SPG_KERNEL_H

#include <cmath>
#include <type_traits>

namespace SPG {

// HERTZ, CUBIC, QUINTIC: power laws with exponents 3/2, 3, 5 (no pow());
// POWER: any other exponent n > 1; PIECEWISE: generalized Hertz.
enum Law { HERTZ = 0, CUBIC = 1, QUINTIC = 2, POWER = 3, PIECEWISE = 4 };

/// f(std::integral_constant<int, LAW>{}) for the law chosen at run time: the one
/// place where the law of the input becomes a template argument of the kernels.
template <class F> inline decltype(auto) with_law(int law, F &&f)
{
  switch (law) {
    case HERTZ: return f(std::integral_constant<int, HERTZ>{});
    case CUBIC: return f(std::integral_constant<int, CUBIC>{});
    case QUINTIC: return f(std::integral_constant<int, QUINTIC>{});
    case POWER: return f(std::integral_constant<int, POWER>{});
    default: return f(std::integral_constant<int, PIECEWISE>{});
  }
}

/// Geometry of an overlapping pair (rsq < (ri + rj)^2): distance r, reduced
/// radius Rc = ri rj / (ri + rj) and dimensionless overlap eps = (ri + rj - r) / Rc.
/// The force loop of PairSPG::eval() computes the same with fewer divisions.
struct Contact {
  double r, rc, eps;
};

inline Contact contact(double rsq, double ri, double rj)
{
  const double radsum = ri + rj;
  const double r = std::sqrt(rsq);
  const double rc = ri * rj / radsum;
  return {r, rc, (radsum - r) / rc};
}

// Generalized Hertz: n = 3/2 up to EPS1, 3 up to EPS2, 5 beyond. The
// prefactors make the force continuous at both joints; the published
// values 31.62 and 790.6 are these rounded to four digits.
constexpr double PW_EPS1 = 0.1;
constexpr double PW_EPS2 = 0.2;
const double PW_C2 = std::pow(PW_EPS1, 1.5 - 3.0);           // 31.6228
const double PW_C3 = PW_C2 * std::pow(PW_EPS2, 3.0 - 5.0);    // 790.569
// energies at the joints, psi(EPS1) and psi(EPS2)
const double PW_PSI1 = std::pow(PW_EPS1, 2.5) / 2.5;
const double PW_PSI2 = PW_PSI1 + PW_C2 * (std::pow(PW_EPS2, 4.0) - std::pow(PW_EPS1, 4.0)) / 4.0;

// A tangential relative velocity below this fraction of |u_ab| counts as no sliding. u_par is
// u_ab minus its normal part, so for a (nearly) normal approach it is rounding noise of order
// 1e-16 |u_ab| (1e-13 in large boxes, from the rounding of the positions), and the Coulomb
// term, of magnitude mu f_elas whatever |u_par|, would push the pair along that noise.
constexpr double SLIDE_FLOOR = 1e-12;

/// phi(eps) = C eps^n; nexp is used only by the generic POWER law.
template <int LAW> inline double phi(double eps, double nexp)
{
  if (LAW == HERTZ) return eps * std::sqrt(eps);
  if (LAW == CUBIC) return eps * eps * eps;
  if (LAW == QUINTIC) {
    const double e2 = eps * eps;
    return e2 * e2 * eps;
  }
  if (LAW == POWER) return std::pow(eps, nexp);
  // PIECEWISE
  if (eps <= PW_EPS1) return eps * std::sqrt(eps);
  if (eps <= PW_EPS2) return PW_C2 * eps * eps * eps;
  const double e2 = eps * eps;
  return PW_C3 * e2 * e2 * eps;
}

/// psi(eps) = int_0^eps phi(e) de, continuous across the piecewise joints.
template <int LAW> inline double psi(double eps, double nexp)
{
  if (LAW == HERTZ) return eps * eps * std::sqrt(eps) / 2.5;
  if (LAW == CUBIC) return eps * eps * eps * eps / 4.0;
  if (LAW == QUINTIC) {
    const double e3 = eps * eps * eps;
    return e3 * e3 / 6.0;
  }
  if (LAW == POWER) return std::pow(eps, nexp + 1.0) / (nexp + 1.0);
  if (eps <= PW_EPS1) return eps * eps * std::sqrt(eps) / 2.5;
  if (eps <= PW_EPS2) return PW_PSI1 + PW_C2 * (eps * eps * eps * eps - PW_EPS1 * PW_EPS1 * PW_EPS1 * PW_EPS1) / 4.0;
  const double e3 = eps * eps * eps;
  const double j3 = PW_EPS2 * PW_EPS2 * PW_EPS2;
  return PW_PSI2 + PW_C3 * (e3 * e3 - j3 * j3) / 6.0;
}

/// dphi/deps = C n eps^(n-1), the normal contact stiffness (reduced).
template <int LAW> inline double dphi(double eps, double nexp)
{
  if (LAW == HERTZ) return 1.5 * std::sqrt(eps);
  if (LAW == CUBIC) return 3.0 * eps * eps;
  if (LAW == QUINTIC) {
    const double e2 = eps * eps;
    return 5.0 * e2 * e2;
  }
  if (LAW == POWER) return nexp * std::pow(eps, nexp - 1.0);
  if (eps <= PW_EPS1) return 1.5 * std::sqrt(eps);
  if (eps <= PW_EPS2) return 3.0 * PW_C2 * eps * eps;
  const double e2 = eps * eps;
  return 5.0 * PW_C3 * e2 * e2;
}

/// sqrt(C eps^((2n+1)/2)) = sqrt(phi sqrt(eps)), the overlap factor of the EHD drag; it is
/// eps itself for n = 3/2 (so Hertz needs no square root for it).
template <int LAW> inline double ehd_root(double eps, double ph)
{
  if (LAW == HERTZ) return eps;
  if (LAW == PIECEWISE && eps <= PW_EPS1) return eps;
  return std::sqrt(ph * std::sqrt(eps));
}

/// Magnitude of the near-field drag of a sliding pair (docs/model.md#near-field-drag), along
/// -u_par: the Coulomb-like mu f_elas plus, with EHD on, sqrt(phi sqrt(eps)) sqrt(eta_s E*
/// |u_par| Rc^3) (unreduced: fnormal is the elastic force, etae = eta_s E*, vt = |u_par|).
template <int LAW>
inline double nearfield_drag(double fnormal, double eps, double ph, double rc, double vt,
                             double mu, bool ehd, double etae)
{
  double ftan = mu * fnormal;
  if (ehd) ftan += ehd_root<LAW>(eps, ph) * std::sqrt(etae * vt * rc * rc * rc);
  return ftan;
}

}    // namespace SPG

#endif
