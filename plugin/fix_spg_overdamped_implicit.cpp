/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix spg/overdamped, integrator implicit: linearly implicit Euler,

     (I + dt M K) u = M f(x_n),    x_{n+1} = x_n + dt (u + v_stream),

   with K the normal part of the elastic Hessian at the positions of the
   last force evaluation (PairSPG::request_contacts()). On the stiff modes
   of a contact network, du/dt = -M H u, the step multiplies u by
   1 - dt M h / (1 + dt M k), within (-1, 1] for any dt wherever
   0 <= h <= k: the stiffest contacts no longer set dt, only the accuracy on
   the slow ones does (a W-method: with any K it is first order, like
   Euler). The tangential part of the Hessian, -(f/r) (I - n n^T), is left
   out: it is negative, small (f/r << df/dh), and would make the matrix
   indefinite at large dt. The affine flow stays explicit; it is not stiff.
   The step carries no state from one step to the next beyond the
   positions and velocities, which restart files hold.

   Under shear f is that of the positions before the affine step of the
   last end_of_step(); the right-hand side adds its linear change, -M K
   (x - x_force), so that the contacts relax from where the affine flow has
   taken them. Without it every contact would lag one affine step behind:
   on a mode of stiffness k driven at a constant rate, the step's lag would
   be (1 + dt M k) times the true one (Euler's is exact), a viscous stress
   growing with dt that at G dt = 5 is 6% of the start-up stress of the
   n = 5 law.

   The system is solved by conjugate gradients with the 3x3 diagonal blocks
   of I + dt M K as preconditioner, to a residual of at most tolerance x
   |M f|, from the non-affine velocity of the step before, v - v_stream(x).
   Every reduction is over all processors, so all take the same number of
   iterations.

   A breakdown stops the run with an error instead of passing for convergence
   (a NaN compares false, so `rr > target` alone would end the loop with a NaN
   velocity): a right-hand side, residual, r^T P^-1 r, alpha or beta that is
   not finite (NaN or inf in the state, or dt M K overflowing), and a
   curvature p^T A p or r^T P^-1 r that is not positive (A not positive
   definite: only at a negative time step, since K is positive semi-definite).
   Each tested value is a global sum or a ratio of global sums, the same on
   every rank, so all ranks take the same decision. So does the iteration cap
   (cg_maxiter): a solve that does not reach the tolerance is an error too,
   not a warning, since its step has no accuracy bound.
------------------------------------------------------------------------- */

#include "fix_spg_overdamped.h"

#include "pair_spg.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "force.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <string>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   inverse of the symmetric 3x3 block I + a B (B: xx yy zz yz xz xy), by cofactors
------------------------------------------------------------------------- */

void FixSPGOverdamped::block_inverse(const double *b, double a, double *w)
{
  const double xx = 1.0 + a * b[0], yy = 1.0 + a * b[1], zz = 1.0 + a * b[2];
  const double yz = a * b[3], xz = a * b[4], xy = a * b[5];
  const double cxx = yy * zz - yz * yz, cyy = xx * zz - xz * xz, czz = xx * yy - xy * xy;
  const double cyz = xy * xz - xx * yz, cxz = xy * yz - yy * xz, cxy = xz * yz - zz * xy;
  const double dinv = 1.0 / (xx * cxx + xy * cxy + xz * cxz);
  w[0] = cxx * dinv;
  w[1] = cyy * dinv;
  w[2] = czz * dinv;
  w[3] = cyz * dinv;
  w[4] = cxz * dinv;
  w[5] = cxy * dinv;
}

/* ----------------------------------------------------------------------
   u (3 nlocal values) solving (I + dt M K) u = M f on the atoms of the group;
   the others keep u = 0 (their rows and columns are left out): the
   preconditioner, the start guess and right-hand side, the CG solve
------------------------------------------------------------------------- */

void FixSPGOverdamped::implicit_velocity(double *u)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  // K from the force evaluation of the step before (pre_force()); if there was none (a run
  // continued with 'pre no' after other commands), forces and K afresh here
  if (pair->contacts_step() != update->ntimestep - 1) {
    double *fall = atom->f[0];
    for (int k = 0; k < 3 * (atom->nlocal + atom->nghost); k++) fall[k] = 0.0;
    pair->request_contacts();
    pair->compute(0, 0);
    if (force->newton_pair) comm->reverse_comm();
    hold_box();
  }
  const double a = dt * mobility;
  cg_preconditioner(a, false);
  nonaffine_velocity(u);    // the start guess: the last step's non-affine velocity
  const double bb = implicit_residual(u, a);
  cg_loop(u, a, cg_tol * cg_tol * bb, false, false);
}

/* ----------------------------------------------------------------------
   the fixed step's initial residual r = b - (I + a K) u in cg_work, with
   b = M (f - K (x - x_force)): the affine step since the forces, x - x_force
   = D del for every contact's separation del in the forces' box, D = H
   H_force^-1 - I (upper triangular; 0 without shear), in one pass for
   K (a u + D del). Returns |b|^2 (the solve's tolerance is relative to it).
------------------------------------------------------------------------- */

double FixSPGOverdamped::implicit_residual(double *u, double a)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int *mask = atom->mask;
  const double *f = atom->f[0];
  double *r = u + 3 * cg_nmax, *q = r + 9 * cg_nmax;
  const bool whole = group->count(igroup) == atom->natoms;
  auto restrict_to_group = [&](double *vec) {
    if (whole) return;
    for (int i = 0; i < nlocal; i++)
      if (!(mask[i] & groupbit)) vec[3 * i + 0] = vec[3 * i + 1] = vec[3 * i + 2] = 0.0;
  };
  restrict_to_group(u);
  double dmat[9];
  affine_since_forces(dmat);
  pair->normal_stiffness_affine(u, a / mobility, dmat, q);
  for (int k = 0; k < n3; k++) r[k] = mobility * f[k];
  restrict_to_group(r);
  double bb_local = 0.0, bb;
  for (int k = 0; k < n3; k++) {
    bb_local += r[k] * r[k];
    r[k] -= u[k] + mobility * q[k];
  }
  restrict_to_group(r);
  MPI_Allreduce(&bb_local, &bb, 1, MPI_DOUBLE, MPI_SUM, world);
  if (!std::isfinite(bb)) cg_breakdown(0, "the right-hand side norm |M f|", std::sqrt(bb), false);
  return bb;
}

/* ----------------------------------------------------------------------
   block-Jacobi preconditioner of I + a J in cg_work: the inverses of the
   diagonal blocks I + a K_ii (full = false), or of I + a sum_j |B_ij| (full
   = true: positive definite where I + a H_ii need not be)
------------------------------------------------------------------------- */

void FixSPGOverdamped::cg_preconditioner(double a, bool full)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  double *pinv = cg_work + 15 * cg_nmax;
  for (int i = 0; i < atom->nlocal; i++)
    block_inverse(full ? pair->elastic_abs_block(i) : pair->normal_block(i), a, pinv + 6 * i);
}

/* ----------------------------------------------------------------------
   w = v - v_stream(x) on the local atoms, the non-affine velocity of the
   last step (the start guess of the solves)
------------------------------------------------------------------------- */

void FixSPGOverdamped::nonaffine_velocity(double *w)
{
  const double *x = atom->x[0];
  const double *v = atom->v[0];
  double stream[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (shear) stream_velocity(x + 3 * i, stream);
    for (int k = 0; k < 3; k++) w[3 * i + k] = v[3 * i + k] - stream[k];
  }
}

/* ----------------------------------------------------------------------
   a breakdown of the fixed step's CG (global values only: error->all is
   collective): 'value' is not finite or, where 'positive', not > 0;
   'iteration' is the CG iteration that produced it (0: the initial residual)
------------------------------------------------------------------------- */

void FixSPGOverdamped::cg_breakdown(int iteration, const char *name, double value,
                                    bool finite)
{
  const std::string cause = finite
      ? fmt::format("the matrix I + dt M K is not positive definite, which it is at any "
                    "positive time step (dt = {:.6g}): use a positive time step or "
                    "integrator euler", dt)
      : fmt::format("NaN or inf in the positions, velocities or forces (a step before may "
                    "have blown up), or dt M K overflows (dt = {:.6g}): check the state, "
                    "lower the time step (shear.dt_implicit in the campaign) or use "
                    "integrator euler", dt);
  error->all(FLERR,
             "Fix spg/overdamped: CG breakdown in the implicit step at step {}, CG "
             "iteration {}: {} = {:.6g} is {}; {}",
             update->ntimestep, iteration, name, value, finite ? "not positive" : "not finite",
             cause);
}

/* ----------------------------------------------------------------------
   preconditioned CG on (I + a J) u = b from the initial residual r (in
   cg_work, beside u, z, p, q and the inverse blocks P^-1 already set), to
   |r|^2 <= target. The fixed step measures |r| as the 2-norm of the whole
   vector; the adaptive one in the norm of its error estimate, the largest
   |r_i| of an atom (NORM_MAX) or their rms (NORM_RMS), so that the solves'
   share of a step's error is the same fraction of the tolerance at any N
   (the 2-norm is sqrt(N) times the rms: at N = 9600 it asked for a residual
   100x below the one that matters). J is K (full = false) or the full
   elastic Hessian H (full = true), whose tangential pre-stress term can make
   I + a H indefinite. Returns 0 on convergence; a breakdown or the
   iteration cap is an error of the fixed step, and returns 1 from the
   adaptive one (which retries a smaller step: I + a H is definite for a
   small enough a).
------------------------------------------------------------------------- */

int FixSPGOverdamped::cg_loop(double *u, double a, double target, bool full, bool adaptive)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int *mask = atom->mask;
  double *r = u + 3 * cg_nmax, *z = r + 3 * cg_nmax, *p = z + 3 * cg_nmax, *q = p + 3 * cg_nmax;
  const double *pinv = q + 3 * cg_nmax;
  const bool max_norm = adaptive && error_norm == NORM_MAX;
  const double rms_count = adaptive && error_norm == NORM_RMS
      ? static_cast<double>(group->count(igroup)) : 1.0;

  // u += alpha p, r -= alpha q, z_i = P_i^-1 r_i; returns (r.r, r.z) summed over this
  // processor's atoms (two partial sums each: the additions do not wait on one another)
  // and, for the max norm, the largest |r_i|^2
  auto update_residual = [&](double alpha, const double *qv, double *dots) {
    double rr0 = 0.0, rr1 = 0.0, rz0 = 0.0, rz1 = 0.0, rmax = 0.0;
    for (int i = 0; i < nlocal; i++) {
      const double *w = pinv + 6 * i;
      u[3 * i] += alpha * p[3 * i];
      u[3 * i + 1] += alpha * p[3 * i + 1];
      u[3 * i + 2] += alpha * p[3 * i + 2];
      // in locals: stored and read back, r would stall on store forwarding
      const double x0 = r[3 * i] - alpha * qv[3 * i];
      const double x1 = r[3 * i + 1] - alpha * qv[3 * i + 1];
      const double x2 = r[3 * i + 2] - alpha * qv[3 * i + 2];
      const double y0 = w[0] * x0 + w[5] * x1 + w[4] * x2;
      const double y1 = w[5] * x0 + w[1] * x1 + w[3] * x2;
      const double y2 = w[4] * x0 + w[3] * x1 + w[2] * x2;
      r[3 * i] = x0;
      r[3 * i + 1] = x1;
      r[3 * i + 2] = x2;
      z[3 * i] = y0;
      z[3 * i + 1] = y1;
      z[3 * i + 2] = y2;
      rr0 += x0 * x0 + x1 * x1;
      rr1 += x2 * x2;
      if (max_norm) rmax = std::max(rmax, x0 * x0 + x1 * x1 + x2 * x2);
      rz0 += x0 * y0 + x1 * y1;
      rz1 += x2 * y2;
    }
    dots[0] = rr0 + rr1;
    dots[1] = rz0 + rz1;
    dots[2] = rmax;
  };
  // atoms outside the group keep u = 0: their rows and columns are left out
  const bool whole = group->count(igroup) == atom->natoms;
  auto restrict_to_group = [&](double *vec) {
    if (whole) return;
    for (int i = 0; i < nlocal; i++)
      if (!(mask[i] & groupbit)) vec[3 * i + 0] = vec[3 * i + 1] = vec[3 * i + 2] = 0.0;
  };
  auto sums = [&](double *local, double *global, int n) {
    MPI_Allreduce(local, global, n, MPI_DOUBLE, MPI_SUM, world);
  };
  // the residual in the norm the target is in: the global sums and, for the largest atom's
  // residual, a reduction of its own
  auto measure = [&](const double *local, const double *global) {
    if (!max_norm) return global[0] / rms_count;
    double rmax;
    MPI_Allreduce(&local[2], &rmax, 1, MPI_DOUBLE, MPI_MAX, world);
    return std::isfinite(global[0]) ? rmax : global[0];
  };
  // a failed check: the fixed step stops, the adaptive one retries smaller
  auto bad = [&](int iteration, const char *name, double value, bool positive) {
    const bool finite = std::isfinite(value);
    if (finite && (!positive || value > 0.0)) return false;
    if (!adaptive) cg_breakdown(iteration, name, value, finite);
    return true;
  };

  double local[3], global[2];
  for (int k = 0; k < n3; k++) p[k] = q[k] = 0.0;
  update_residual(0.0, q, local);    // z = P^-1 r and the dots alone
  sums(local, global, 2);
  double rr = global[0], rz = global[1];
  double residual = measure(local, global);
  if (bad(0, "the residual norm |r|", std::sqrt(rr), false)) return 1;
  if (bad(0, "the preconditioned residual r^T P^-1 r", rz, false)) return 1;
  for (int k = 0; k < n3; k++) p[k] = z[k];

  int it = 0;
  while (residual > target) {
    // P is positive definite: the diagonal blocks of I + dt M K, or of I + dt M sum |B|
    if (bad(it, "the preconditioned residual r^T P^-1 r", rz, true)) return 1;
    if (it == cg_maxiter) {
      if (adaptive) return 1;
      error->all(FLERR,
                 "Fix spg/overdamped: the implicit step did not converge at step {}: residual "
                 "{:.3g} against the target {:.3g} after {} CG iterations; lower the time step "
                 "(shear.dt_implicit in the campaign) or use integrator euler",
                 update->ntimestep, std::sqrt(rr), std::sqrt(target), it);
    }
    it++;
    // q = (I + a J) p
    if (full) pair->elastic_hessian_times(p, q);
    else pair->normal_stiffness_times(p, q);
    double pq0 = 0.0, pq1 = 0.0;
    for (int k = 0; k < n3; k += 3) {
      q[k] = p[k] + a * q[k];
      q[k + 1] = p[k + 1] + a * q[k + 1];
      q[k + 2] = p[k + 2] + a * q[k + 2];
      pq0 += p[k] * q[k] + p[k + 1] * q[k + 1];
      pq1 += p[k + 2] * q[k + 2];
    }
    if (!whole) {
      restrict_to_group(q);
      pq0 = pq1 = 0.0;
      for (int k = 0; k < n3; k++) pq0 += p[k] * q[k];
    }
    double pq_local = pq0 + pq1, pq;
    sums(&pq_local, &pq, 1);
    if (bad(it, "the curvature p^T (I + dt M K) p", pq, true)) return 1;
    const double alpha = rz / pq;
    if (bad(it, "the step length alpha", alpha, false)) return 1;
    update_residual(alpha, q, local);
    sums(local, global, 2);
    rr = global[0];
    residual = measure(local, global);
    if (bad(it, "the residual norm |r|", std::sqrt(rr), false)) return 1;
    if (bad(it, "the preconditioned residual r^T P^-1 r", global[1], false)) return 1;
    const double beta = global[1] / rz;
    if (bad(it, "the direction update beta", beta, false)) return 1;
    rz = global[1];
    for (int k = 0; k < n3; k++) p[k] = z[k] + beta * p[k];
  }
  cg_iterations += it;
  cg_steps++;
  return 0;
}
