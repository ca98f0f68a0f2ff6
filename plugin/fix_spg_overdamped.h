/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPG_OVERDAMPED_H
#define LMP_FIX_SPG_OVERDAMPED_H

#include "fix.h"

namespace LAMMPS_NS {

enum { JACOBIAN_NORMAL = 0, JACOBIAN_FULL = 1 };
enum { NORM_MAX = 0, NORM_RMS = 1 };

class FixSPGOverdamped : public Fix {
 public:
  FixSPGOverdamped(class LAMMPS *, int, char **);
  ~FixSPGOverdamped() override;

  int setmask() override;
  void init() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void setup(int) override;
  void setup_post_neighbor() override;
  void setup_pre_force(int) override;
  void pre_force(int) override;
  void initial_integrate(int) override;
  void post_integrate() override;
  void post_neighbor() override;
  void post_force(int) override;
  void end_of_step() override;
  void post_run() override;
  void reset_dt() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  double memory_usage() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  // time step (in time units) that the stiffness bound allows now: the stability bound of
  // forward Euler, or the accuracy scale of the linearly implicit step
  double stable_dt();
  // forward Euler's stability bound 2 / (M lambda_max) (Gershgorin: 1 / (M max sum k))
  double euler_bound();

 protected:
  int shear;           // 1 if the affine flow of fix deform is imposed
  double fphi;         // hindered-settling factor
  double eta;          // solvent viscosity
  double radius;       // radius in the Stokes drag (<= 0: the group's mean)
  double safety;       // fraction of the stability bound used as time step
  int bound;           // BOUND_LANCZOS or BOUND_GERSHGORIN
  int lanczos_iter;    // Lanczos iterations of the lambda_max estimate
  int integrator;      // INTEGRATOR_EULER or INTEGRATOR_IMPLICIT
  double cg_tol;       // implicit step: CG residual relative to the right-hand side
  int cg_maxiter;      // implicit step: CG iterations before it fails
  int cg_tol_given;    // 1 if 'tolerance' was given (the adaptive step's default differs)
  // adaptive implicit step (fix_spg_overdamped_adaptive.cpp)
  double adapt_tol;    // largest local error per step, in units of the drag radius (0: fixed dt)
  double dt_max;       // largest step in time units (0: no bound)
  double sample_every; // steps end on the multiples of this time (0: anywhere)
  int jacobian;        // JACOBIAN_NORMAL (K) or JACOBIAN_FULL (H, with the pre-stress term)
  int error_norm;      // NORM_MAX (the largest error of an atom) or NORM_RMS (their rms)
  double dt_next;      // the step the controller proposes next (restart state)
  double time_run0;    // time at the setup of this run
  double time_forces;  // the time of this step's forces (and stress): its end, or its start
  int on_sample;       // 1 if this step ended on a multiple of sample_every
  double last_error;   // error estimate of the last accepted step / adapt_tol
  bigint steps_accepted, steps_rejected, steps_null;    // this run
  double *adapt_work;  // F_n, M J D del, x_n, k1, a right-hand side, x (3 per atom each)
  int adapt_nmax;
  double cg_iterations;    // implicit step: CG iterations summed over this run (f_ID[1])
  bigint cg_steps;         // and the steps that took them
  double *cg_work;         // implicit step: u, r, z, p, q (3 per atom) and P^-1 (6 per atom)
  int cg_nmax;
  double bound_cache;    // f_ID[2] of the current step
  bigint bound_step;
  double radius_drag;  // R of the drag (the 'radius' keyword or the group's mean)
  double mobility;     // M = fphi / (6 pi R eta)
  double dt;
  int first_run;       // 1 until a run has set the velocities (kept in restart files)
  // box of the last force evaluation (shear only): the affine step maps positions from it
  double boxlo_force[3], h_inv_force[6];

  // neighbor-list rebuild check that discounts the affine motion (shear only)
  int affine_check;        // keyword: 1 to use it when LAMMPS's distance check is on
  int affine_active;       // 1 while it replaces LAMMPS's check in this run
  int saved_build_once;    // neighbor->build_once before the run
  double *lamda_hold;      // fractional coordinates of the local atoms at the last build
  int nhold, maxhold;
  bigint hold_step;        // time step of that build
  double h_hold[6];        // box shape matrix at that build
  // f_ID of the current step (Lanczos costs about 40 force evaluations)
  double scalar_cache;
  bigint scalar_step;

  // y and z image flags before a flip of fix deform (see pre_exchange())
  imageint *image_hold;
  int maximage;
  bigint flip_step;

  void set_velocities();
  void implicit_velocity(double *);
  double implicit_residual(double *u, double a);
  void cg_preconditioner(double a, bool full);
  void nonaffine_velocity(double *w);
  int cg_loop(double *u, double a, double target, bool full, bool adaptive);
  void cg_breakdown(int iteration, const char *name, double value, bool finite);
  void adaptive_setup();
  void adaptive_step();
  void null_step(double tn);
  void adaptive_box(const double *tilts_from, double dstep, const double *xfrom);
  void adaptive_shift(const double *dmat, double *w);
  int adaptive_solve(const double *b, double a, double dtstep, const double *guess);
  double rebuild_need();
  double current_time() const;
  void store_hold();
  void stream_velocity(const double *, double *);
  void hold_box();
  void affine_since_forces(double *dmat) const;
  static void block_inverse(const double *b, double a, double *w);
  double mean_radius();
};

}    // namespace LAMMPS_NS

#endif
