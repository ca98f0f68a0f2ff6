/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_PAIR_SPG_H
#define LMP_PAIR_SPG_H

#include "pair.h"

#include <vector>

namespace LAMMPS_NS {

class PairSPG : public Pair {
 public:
  PairSPG(class LAMMPS *);
  ~PairSPG() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;

  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;

  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // 1 if a near-field drag (ehd or mu) makes the forces depend on the velocities
  int velocity_dependent() const { return (ehd || mu > 0.0) ? 1 : 0; }

  // max over atoms of the summed contact stiffness (force/length) of each
  // atom; bounds the largest eigenvalue of the Hessian (Gershgorin)
  double max_stiffness_sum();

  // estimate of the largest eigenvalue of the elastic Hessian (force/length):
  // Lanczos with niter iterations, top Ritz value plus its residual norm,
  // capped by the Gershgorin bound
  double lambda_max_estimate(int niter);

  // The normal part of the elastic Hessian, K = sum over contacts of (df/dh) n n^T, for the
  // linearly implicit step of fix spg/overdamped. K is positive semi-definite: the tangential
  // part -(f/r) (I - n n^T), negative, is left out, so the step's matrix I + dt M K stays
  // definite. linearize() stores the contacts of the current positions (owned and ghost
  // atoms must agree, as after a force evaluation) and the 3x3 diagonal blocks of K.
  void linearize();
  // diagonal block of owned atom i: xx yy zz yz xz xy
  const double *normal_block(int i) const { return kblock + 6 * i; }
  // w = K v on the owned atoms (3 values each), with the contacts of the last linearize()
  void normal_stiffness_times(const double *v, double *w);
  // w = K u on the owned atoms for the displacements u = D x of a homogeneous deformation
  // (D a 3x3 matrix, row-major): relative displacements D (x_i - x_j), images included
  void normal_stiffness_deformation(const double *dmat, double *w);
  // mean over the owned atoms with contacts (all processors) of tr K_ii = sum_j df/dh
  double mean_normal_stiffness();

 protected:
  int law;            // SPG::Law
  double nexp;        // exponent of the power law
  int ehd;            // 1 if elastohydrodynamic drag is on
  double mu;          // Coulomb-like sliding friction coefficient
  double estar;       // contact modulus E*
  double eta;         // solvent viscosity eta_s
  double maxrad;      // largest radius, sets the neighbor cutoff
  double *stiff;      // per-atom stiffness sums (owned + ghost)
  int nmax_stiff;
  double *lz_v, *lz_w;    // Lanczos vectors (owned + ghost, 3 per atom)
  int nmax_lz;
  int comm_mode;          // what the pack/unpack functions move: COMM_STIFF, COMM_VEC, COMM_BLOCK
  // contacts of linearize(): atoms i, j, del = x_i - x_j and (df/dh) / r^2, so that
  // K_ij = -(df/dh) n n^T = -c del del^T (4 values per contact)
  std::vector<int> kc_i, kc_j;
  std::vector<double> kc_del;
  double *kblock;    // diagonal blocks of K (owned + ghost, 6 per atom)
  int nmax_kblock;

  template <int LAW, int NEAR, int EVFLAG> void eval();
  template <class F> void each_contact(F &&);
  template <int LAW> double stiffness_sum_law();
  template <int LAW> void hessian_times(const double *, double *);
  template <class U> void each_normal_block(U &&, double *);
  void hessian_apply(const double *, double *);
  void allocate();
};

}    // namespace LAMMPS_NS

#endif
