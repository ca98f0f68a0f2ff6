/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_COMPUTE_SPG_ELASTIC_H
#define LMP_COMPUTE_SPG_ELASTIC_H

#include "compute.h"

#include <cstdint>

namespace LAMMPS_NS {

class ComputeSPGElastic : public Compute {
 public:
  ComputeSPGElastic(class LAMMPS *, int, char **);
  ~ComputeSPGElastic() override;

  void init() override;
  void compute_vector() override;
  void compute_peratom() override;
  double memory_usage() override;

 protected:
  class PairSPG *pair;
  double tolerance;     // linear solves: preconditioned residual relative to the right-hand side
  double eigentol;      // lambda_min: residual |H y - lambda y| relative to the median stiffness
  int maxiter;          // iterations of each solve and of the eigenvalue search
  int eigen;            // 1: compute lambda_min and its eigenvector
  int min_contacts;     // rattlers: fewer contacts than this among the others
  char *product_name[3];    // atom-style variables of the 'product' keyword, or null
  int product_var[3];

  // the calculation last made: its configuration (per processor), so that the vector and
  // the per-atom array of one configuration are computed once
  int calc_done;
  uint64_t calc_stamp;

  // per owned atom (3 values each unless said): free flag (1: relaxes, 0: rattler), contact
  // counts, inverse preconditioner blocks (6 values), the six affine force responses, the
  // six solutions, the eigenvector, and the work vectors of the solvers
  int nmax_work;
  double *free_flag, *count, *pinv, *xi, *sol, *evec, *work;
  static constexpr int NWORK = 8;

  bigint nfree;           // atoms that relax (all processors)
  double volume;
  double caff[36], crel[36], stress[6];
  double lambda_min, eigen_residual, eigen_abs_tol, kmedian;
  int eigen_iterations, solver_iterations;
  double solver_residual;
  double ncontacts;

  void calculate();
  void product();
  uint64_t local_stamp();
  void grow_work();
  void find_rattlers();
  void affine_constants();
  void make_preconditioner();
  double median_stiffness();
  double dot(const double *, const double *);
  void dots(int, const double *const *, const double *const *, double *);
  void project(double *);
  void apply(const double *, double *);
  void precondition(const double *, double *);
  int minres(const double *, double *, double &);
  int lowest_eigenpair(double *, double &, double &);
};

}    // namespace LAMMPS_NS

#endif
