/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix spg/overdamped, integrator implicit: linearly implicit Euler,

     (I + dt M K) u = M f(x_n),    x_{n+1} = x_n + dt (u + v_stream),

   with K the normal part of the elastic Hessian at x_n (PairSPG::
   linearize()). On the stiff modes of a contact network, du/dt = -M H u,
   the step multiplies u by 1 - dt M h / (1 + dt M k), within (-1, 1] for
   any dt wherever 0 <= h <= k: the stiffest contacts no longer set dt,
   only the accuracy on the slow ones does (a W-method: with any K it is
   first order, like Euler). The tangential part of the Hessian, -(f/r)
   (I - n n^T), is left out: it is negative, small (f/r << df/dh), and would
   make the matrix indefinite at large dt. The affine flow stays explicit;
   it is not stiff. The step carries no state from one step to the next, so
   restart files need nothing more than the positions and velocities.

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
   |M f|, from the non-affine velocity of the step before, v - v_stream(x):
   in steady flow it changes little from step to step. It is read from the
   velocities, which restart files hold, so a resumed run starts its first
   solve where the uninterrupted one does. Every reduction is over all
   processors, so all take the same number of iterations.
------------------------------------------------------------------------- */

#include "fix_spg_overdamped.h"

#include "pair_spg.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   u (3 nlocal values) solving (I + dt M K) u = M f on the atoms of the group;
   the others keep u = 0 (their rows and columns are left out)
------------------------------------------------------------------------- */

void FixSPGOverdamped::implicit_velocity(double *u)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  pair->linearize();

  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int *mask = atom->mask;
  const double *f = atom->f[0];
  const double a = dt * mobility;
  double *r = u + 3 * cg_nmax, *z = r + 3 * cg_nmax, *p = z + 3 * cg_nmax, *q = p + 3 * cg_nmax;
  double *pinv = q + 3 * cg_nmax;

  // inverse of each diagonal block I + a K_ii (symmetric 3x3, by cofactors)
  for (int i = 0; i < nlocal; i++) {
    const double *b = pair->normal_block(i);
    const double xx = 1.0 + a * b[0], yy = 1.0 + a * b[1], zz = 1.0 + a * b[2];
    const double yz = a * b[3], xz = a * b[4], xy = a * b[5];
    const double cxx = yy * zz - yz * yz, cyy = xx * zz - xz * xz, czz = xx * yy - xy * xy;
    const double cyz = xy * xz - xx * yz, cxz = xy * yz - yy * xz, cxy = xz * yz - zz * xy;
    const double det = xx * cxx + xy * cxy + xz * cxz;
    double *w = pinv + 6 * i;
    w[0] = cxx / det;
    w[1] = cyy / det;
    w[2] = czz / det;
    w[3] = cyz / det;
    w[4] = cxz / det;
    w[5] = cxy / det;
  }
  auto precondition = [&](const double *in, double *out) {
    for (int i = 0; i < nlocal; i++) {
      const double *w = pinv + 6 * i;
      const double *x = in + 3 * i;
      out[3 * i + 0] = w[0] * x[0] + w[5] * x[1] + w[4] * x[2];
      out[3 * i + 1] = w[5] * x[0] + w[1] * x[1] + w[3] * x[2];
      out[3 * i + 2] = w[4] * x[0] + w[3] * x[1] + w[2] * x[2];
    }
  };
  auto restrict_to_group = [&](double *vec) {
    for (int i = 0; i < nlocal; i++)
      if (!(mask[i] & groupbit)) vec[3 * i + 0] = vec[3 * i + 1] = vec[3 * i + 2] = 0.0;
  };
  auto sums = [&](double *local, double *global, int n) {
    MPI_Allreduce(local, global, n, MPI_DOUBLE, MPI_SUM, world);
  };

  // b = M f; u from the previous step's velocities; r = b - (I + a K) u
  const double *x = atom->x[0];
  const double *v = atom->v[0];
  for (int i = 0; i < nlocal; i++) {
    double stream[3] = {0.0, 0.0, 0.0};
    if (shear) stream_velocity(x + 3 * i, stream);
    for (int k = 0; k < 3; k++) u[3 * i + k] = v[3 * i + k] - stream[k];
  }
  restrict_to_group(u);
  // r = K x_affine (in z) with x - x_force = D x, D = I - H_force H^-1 (upper triangular)
  for (int k = 0; k < n3; k++) z[k] = 0.0;
  if (shear) {
    const double *g = h_force, *hi = domain->h_inv;
    const double dmat[9] = {1.0 - g[0] * hi[0], -(g[0] * hi[5] + g[5] * hi[1]),
                            -(g[0] * hi[4] + g[5] * hi[3] + g[4] * hi[2]),
                            0.0, 1.0 - g[1] * hi[1], -(g[1] * hi[3] + g[3] * hi[2]),
                            0.0, 0.0, 1.0 - g[2] * hi[2]};
    pair->normal_stiffness_deformation(dmat, z);
  }
  pair->normal_stiffness_times(u, q);
  double bb_local = 0.0, bb;
  for (int k = 0; k < n3; k++) {
    const double b = mobility * (f[k] - z[k]);
    bb_local += b * b;
    r[k] = b - u[k] - a * q[k];
  }
  restrict_to_group(r);
  sums(&bb_local, &bb, 1);
  precondition(r, z);
  double local[2] = {0.0, 0.0}, global[2];
  for (int k = 0; k < n3; k++) {
    local[0] += r[k] * r[k];
    local[1] += r[k] * z[k];
  }
  sums(local, global, 2);
  const double target = cg_tol * cg_tol * bb;
  double rr = global[0], rz = global[1];
  for (int k = 0; k < n3; k++) p[k] = z[k];

  int it = 0;
  while (rr > target) {
    if (it == cg_maxiter)
      error->all(FLERR,
                 "Fix spg/overdamped: the implicit step did not converge at step {}: residual "
                 "{:.3g} of the right-hand side after {} CG iterations; lower the time step",
                 update->ntimestep, std::sqrt(rr / bb), it);
    it++;
    // q = (I + a K) p
    pair->normal_stiffness_times(p, q);
    double pq_local = 0.0, pq;
    for (int k = 0; k < n3; k++) q[k] = p[k] + a * q[k];
    restrict_to_group(q);
    for (int k = 0; k < n3; k++) pq_local += p[k] * q[k];
    sums(&pq_local, &pq, 1);
    const double alpha = rz / pq;
    for (int k = 0; k < n3; k++) {
      u[k] += alpha * p[k];
      r[k] -= alpha * q[k];
    }
    precondition(r, z);
    local[0] = local[1] = 0.0;
    for (int k = 0; k < n3; k++) {
      local[0] += r[k] * r[k];
      local[1] += r[k] * z[k];
    }
    sums(local, global, 2);
    rr = global[0];
    const double beta = global[1] / rz;
    rz = global[1];
    for (int k = 0; k < n3; k++) p[k] = z[k] + beta * p[k];
  }
  cg_iterations += it;
  cg_steps++;
}
