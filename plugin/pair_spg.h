/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_PAIR_SPG_H
#define LMP_PAIR_SPG_H

#include "pair.h"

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

  // max over atoms of the summed contact stiffness (force/length) of each
  // atom; bounds the largest eigenvalue of the Hessian (Gershgorin)
  double max_stiffness_sum();

  // estimate of the largest eigenvalue of the elastic Hessian (force/length):
  // Lanczos with niter iterations, top Ritz value plus its residual norm,
  // capped by the Gershgorin bound
  double lambda_max_estimate(int niter);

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
  int comm_mode;          // what the pack/unpack functions move: COMM_STIFF or COMM_VEC

  template <int LAW, int NEAR, int EVFLAG> void eval();
  template <class F> void each_contact(F &&);
  template <int LAW> double stiffness_sum_law();
  template <int LAW> void hessian_times(const double *, double *);
  void hessian_apply(const double *, double *);
  void allocate();
};

}    // namespace LAMMPS_NS

#endif
