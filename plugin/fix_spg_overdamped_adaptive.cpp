/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix spg/overdamped, integrator implicit adapt <tol>: an error-controlled
   step (docs/model.md#the-adaptive-step), the two-stage Rosenbrock method
   ROS2 of Verwer et al. (SIAM J. Sci. Comput. 20, 1456 (1999)), second
   order and L-stable, with its embedded first-order solution for the error:

     W = I + gamma dt M J,  gamma = 1 + 1/sqrt(2),
     W k1 = F(t_n, y_n) + gamma dt F_t,
     W k2 = F(t_n + dt, y_n + dt k1) - 2 k1 - gamma dt F_t,
     y_{n+1} = y_n + dt (3 k1 + k2) / 2,   error: dt (k1 + k2) / 2,

   for the non-affine motion, F = M f (the velocity relative to the affine
   flow of fix deform) and J the stiffness: the normal part K of the elastic
   Hessian (positive semi-definite), or with 'jacobian full' the Hessian H
   with its tangential pre-stress term. ROS2 is second order with any
   matrix J (a W-method), so K's missing pre-stress term costs accuracy, not
   order. The box moves with time: F(t + s, y) = M (f - J D(s) del) to first
   order, D(s) = s h_rate H^-1 the affine map of the box over s, so that
   dt F_t = -M J D(dt) del; the second stage's forces are evaluated at the
   trial positions in the box of the step's start and shifted by D(dt).

   Each step is tried, checked and, if need be, retried within one LAMMPS
   time step, before anything else sees it:
     1. solve for k1 (CG, to a residual of 0.5 tol R / dt, or 'tolerance'
        t tol R / dt, in the error's norm: the largest residual of an atom,
        or their rms; 0.1 took 40% more time for the same steps and the
        same accuracy, 0.25 and 0.9 more time too); no atom may move by
        more than a fifth of the neighbor skin in a stage;
     2. move the atoms to y_n + dt k1, send the ghosts, and evaluate the
        forces there (the contacts of J are kept: both stages use the J of
        y_n); the atoms go back to y_n;
     3. solve for k2 with the same W;
     4. err = max_i dt |k1 + k2|_i / (2 tol R), R the drag radius: err <= 1
        accepts y_{n+1}, else the step is retried with dt 0.9 / sqrt(err)
        (at least a fifth of it). A CG breakdown (W indefinite: with J = H
        at an instability) or the CG iteration cap retries a quarter.
   The next step is dt 0.9 / sqrt(err), at most twice this one (not larger
   after a retry), within dtmax and a strain per step of a fifth of the skin
   over the neighbor cutoff. With 'sample T', a step that would pass a
   multiple of T ends on it (or goes half way to it, so that no sliver is
   left); f_ID[4] flags it. LAMMPS then evaluates the forces at y_{n+1} as
   in any step, the next step's F(t_n+1, y_n+1) and J.

   A step whose trial positions would need a neighbor-list rebuild, or taken
   when a rebuild is forced anyway (a flip of fix deform), is a null step:
   nothing moves, the time does not advance, the lists are rebuilt, and the
   next step starts from fresh lists (the trial forces use the lists of the
   step).

   Time: the fix keeps LAMMPS's time (update->atime) the sum of its accepted
   steps, and update->dt its last one. fix deform's erate style takes its
   rate per time step, so under shear the box must follow a variable of the
   time: 'fix deform ... xy variable v_dtilt v_rate' with v_dtilt = rate *
   f_ID[3], the time elapsed in the run (fix deform sets its start tilt at
   each run). Restart files hold the time and last dt (LAMMPS's own) and the
   proposed next step (this fix's), so a resumed run continues as the
   uninterrupted one. Every decision (accept, retry, null step) is taken on
   global maxima, so all processors take the same steps.
------------------------------------------------------------------------- */

#include "fix_spg_overdamped.h"

#include "pair_spg.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "update.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;

namespace {
constexpr double GAMMA = 1.0 + 0.70710678118654752440;    // ROS2, L-stable
constexpr int MAX_ATTEMPTS = 40;        // tries of one step before the run stops
constexpr double SAFETY = 0.9;          // of the step the error estimate allows
constexpr double GROWTH = 2.0;          // largest ratio of two consecutive steps
constexpr double SHRINK = 0.2;          // smallest ratio after a rejected try
constexpr double SKIN_FRACTION = 0.2;   // largest motion per stage, of the neighbor skin
constexpr double SOLVE_FRACTION = 0.5;  // of the tolerance, the linear solves' residual
}    // namespace

/* ---------------------------------------------------------------------- */

double FixSPGOverdamped::current_time() const
{
  return update->atime + (update->ntimestep - update->atimestep) * update->dt;
}

/* ----------------------------------------------------------------------
   start of a run: the time it starts at; the first proposed step is the
   restart's, else the current time step. fix deform's variable style sets
   the box rates only in its end_of_step(): run it once here, with no time
   elapsed (the box is unchanged), so that the first step streams with them.
------------------------------------------------------------------------- */

void FixSPGOverdamped::adaptive_setup()
{
  time_run0 = current_time();
  if (!(dt_next > 0.0)) dt_next = update->dt;
  steps_accepted = steps_rejected = steps_null = 0;
  on_sample = 0;
  time_forces = time_run0;
  if (shear)
    for (auto &ifix : modify->get_fix_by_style("^deform")) ifix->end_of_step();
}

/* ----------------------------------------------------------------------
   w = M J D del (the change of M f when the box moves by D, with the sign
   of a loss) on the group's atoms, J the stored contacts
------------------------------------------------------------------------- */

void FixSPGOverdamped::adaptive_shift(const double *dmat, double *w)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  const int *mask = atom->mask;
  if (jacobian == JACOBIAN_FULL) pair->elastic_affine_times(dmat, w);
  else pair->normal_stiffness_affine(nullptr, 0.0, dmat, w);
  for (int i = 0; i < atom->nlocal; i++)
    for (int k = 0; k < 3; k++) w[3 * i + k] = (mask[i] & groupbit) ? mobility * w[3 * i + k] : 0.0;
}

/* ----------------------------------------------------------------------
   u (in cg_work) solving (I + a J) u = b from the start guess, to a
   residual of SOLVE_FRACTION tol R / dt in the error's norm (cg_loop());
   returns 1 if CG broke down or hit its cap
------------------------------------------------------------------------- */

int FixSPGOverdamped::adaptive_solve(const double *b, double a, double dtstep,
                                     const double *guess)
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int *mask = atom->mask;
  const bool full = jacobian == JACOBIAN_FULL;
  double *u = cg_work, *r = u + 3 * cg_nmax, *q = r + 9 * cg_nmax;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) u[3 * i + k] = (mask[i] & groupbit) ? guess[3 * i + k] : 0.0;
  // r = b - (I + a J) u
  if (full) pair->elastic_hessian_times(u, q);
  else pair->normal_stiffness_times(u, q);
  double bad_local = 0.0, bad;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      const double rk = (mask[i] & groupbit) ? b[3 * i + k] - u[3 * i + k] - a * q[3 * i + k] : 0.0;
      r[3 * i + k] = rk;
      if (!std::isfinite(rk)) bad_local = 1.0;
    }
  MPI_Allreduce(&bad_local, &bad, 1, MPI_DOUBLE, MPI_MAX, world);
  if (bad > 0.0) return 1;
  const double fraction = cg_tol_given ? cg_tol : SOLVE_FRACTION;
  const double target = fraction * adapt_tol * radius_drag / dtstep;
  (void) n3;
  return cg_loop(u, a, target * target, full, true);
}

/* ----------------------------------------------------------------------
   global max over the atoms of |w_i| (3 values per atom); inf if not finite
------------------------------------------------------------------------- */

static double max_norm(const double *w, int nlocal, MPI_Comm world)
{
  double m2 = 0.0;
  for (int i = 0; i < nlocal; i++)
    m2 = std::max(m2, w[3 * i] * w[3 * i] + w[3 * i + 1] * w[3 * i + 1] + w[3 * i + 2] * w[3 * i + 2]);
  double local = std::sqrt(m2), global;
  if (!std::isfinite(local)) local = INFINITY;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, world);
  return global;
}

/* ----------------------------------------------------------------------
   global root mean square over the n atoms of the group of |w_i|
------------------------------------------------------------------------- */

static double rms_norm(const double *w, int nlocal, double n, MPI_Comm world)
{
  double local = 0.0, global;
  for (int k = 0; k < 3 * nlocal; k++) local += w[k] * w[k];
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, world);
  const double rms = std::sqrt(global / n);
  return std::isfinite(rms) ? rms : INFINITY;
}

/* ----------------------------------------------------------------------
   a step in which nothing moves and the lists are rebuilt
------------------------------------------------------------------------- */

void FixSPGOverdamped::null_step(double tn)
{
  update->atime = tn;
  update->atimestep = update->ntimestep;
  next_reneighbor = update->ntimestep;
  time_forces = tn;
  on_sample = 0;
  steps_null++;
}

/* ----------------------------------------------------------------------
   the box with its tilts moved by 'dstep' at the rates of fix deform (the
   tilts alone change under shear: adaptive_setup() checks), and the local
   atoms mapped with it at fixed fractional coordinates. xfrom: positions
   in the box 'tilts_from' (the step's start), written mapped into x.
------------------------------------------------------------------------- */

void FixSPGOverdamped::adaptive_box(const double *tilts_from, double dstep, const double *xfrom)
{
  const double *hr = domain->h_rate;
  // Voigt order of h: xx yy zz yz xz xy; tilts_from: yz xz xy
  domain->yz = tilts_from[0] + dstep * hr[3];
  domain->xz = tilts_from[1] + dstep * hr[4];
  domain->xy = tilts_from[2] + dstep * hr[5];
  // the map H_new H_from^-1 - I on x - boxlo: upper triangular with a zero diagonal
  const double *h = domain->h;
  const double lx = h[0], ly = h[1], lz = h[2];
  const double fyz = tilts_from[0], fxz = tilts_from[1], fxy = tilts_from[2];
  const double iyz = -fyz / (ly * lz);
  (void) lx;
  domain->set_global_box();
  domain->set_local_box();
  // (H_new - H_from) H_from^-1: rows x: (0, dxy / ly, dxz / lz + dxy iyz ...)
  const double dyz = domain->yz - fyz, dxz = domain->xz - fxz, dxy = domain->xy - fxy;
  const double m01 = dxy / ly;
  const double m02 = dxy * iyz + dxz / lz;
  const double m12 = dyz / lz;
  const double *lo = domain->boxlo;
  double *x = atom->x[0];
  for (int i = 0; i < atom->nlocal; i++) {
    const double d1 = xfrom[3 * i + 1] - lo[1], d2 = xfrom[3 * i + 2] - lo[2];
    x[3 * i] = xfrom[3 * i] + m01 * d1 + m02 * d2;
    x[3 * i + 1] = xfrom[3 * i + 1] + m12 * d2;
    x[3 * i + 2] = xfrom[3 * i + 2];
  }
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::adaptive_step()
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  const bigint step = update->ntimestep;
  // the time at the start of the step: that of the last one (atimestep is step - 1, or the
  // setup's step at the first step of a run)
  const double tn = update->atime + (step - 1 - update->atimestep) * update->dt;
  on_sample = 0;

  // a rebuild forced in this step (a flip of fix deform) comes before the trial forces could
  // use it
  for (auto &ifix : modify->get_fix_list())
    if (ifix != this && ifix->force_reneighbor && ifix->next_reneighbor == step) {
      null_step(tn);
      return;
    }

  if (atom->nmax > cg_nmax) {
    cg_nmax = atom->nmax;
    memory->destroy(cg_work);
    memory->create(cg_work, 21 * cg_nmax, "spg/overdamped:cg_work");
  }
  if (atom->nmax > adapt_nmax) {
    adapt_nmax = atom->nmax;
    memory->destroy(adapt_work);
    memory->create(adapt_work, 18 * adapt_nmax, "spg/overdamped:adapt_work");
  }
  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int *mask = atom->mask;
  double *const x = atom->x[0];
  double *const v = atom->v[0];
  const double *f = atom->f[0];
  const double *u = cg_work;
  const double group_count = static_cast<double>(group->count(igroup));
  // F_n = M (f - J D_prev del), the shift M J D(dt) del, x_n, k1 and a right-hand side
  double *fn = adapt_work, *shift = fn + 3 * adapt_nmax, *xn = shift + 3 * adapt_nmax;
  double *k1 = xn + 3 * adapt_nmax, *rhs = k1 + 3 * adapt_nmax, *xt = rhs + 3 * adapt_nmax;
  // the box moves with the step (adaptive_box()); it starts from these tilts
  const double tilts_n[3] = {domain->yz, domain->xz, domain->xy};

  // forces and J at y_n: the last step's force stage stored J's contacts (pre_force()); if
  // there was none (a run continued with 'pre no'), forces and contacts afresh here
  const bool full = jacobian == JACOBIAN_FULL;
  if ((full ? pair->elastic_contacts_step() : pair->contacts_step()) != step - 1) {
    double *fall = atom->f[0];
    for (int k = 0; k < 3 * (atom->nlocal + atom->nghost); k++) fall[k] = 0.0;
    if (full) pair->request_elastic_contacts();
    else pair->request_contacts();
    pair->compute(0, 0);
    if (force->newton_pair) comm->reverse_comm();
    hold_box();
  }
  // F_n: the forces' box to this one is the last affine step
  double dprev[9];
  affine_since_forces(dprev);
  adaptive_shift(dprev, fn);
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++)
      fn[3 * i + k] = (mask[i] & groupbit) ? mobility * f[3 * i + k] - fn[3 * i + k] : 0.0;
  // h_rate H^-1 (upper triangular, row-major 3x3): D(s) = s times it
  double rate_map[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if (shear) {
    const double *hr = domain->h_rate, *g = domain->h_inv;
    rate_map[0] = hr[0] * g[0];
    rate_map[1] = hr[0] * g[5] + hr[5] * g[1];
    rate_map[2] = hr[0] * g[4] + hr[5] * g[3] + hr[4] * g[2];
    rate_map[4] = hr[1] * g[1];
    rate_map[5] = hr[1] * g[3] + hr[3] * g[2];
    rate_map[8] = hr[2] * g[2];
  }
  // the start guess of k1: the last step's non-affine velocity, v - v_stream(x)
  nonaffine_velocity(k1);

  // bounds on the step: dtmax, and an affine motion of neighbours within a fraction of the
  // skin, |dt h_rate H^-1|_F cutneighmax <= SKIN_FRACTION skin
  const double skin = neighbor->skin;
  double dt_bound = dt_max > 0.0 ? dt_max : INFINITY;
  double rate_norm = 0.0;
  for (double m : rate_map) rate_norm += m * m;
  rate_norm = std::sqrt(rate_norm);
  if (rate_norm > 0.0)
    dt_bound = std::min(dt_bound, SKIN_FRACTION * skin / (rate_norm * neighbor->cutneighmax));
  // the next multiple of the sample time
  double tsample = INFINITY;
  if (sample_every > 0.0) tsample = (std::floor(tn / sample_every + 1e-9) + 1.0) * sample_every;

  double proposal = std::min(dt_next, dt_bound);
  bool retried = false;
  double dstep = 0.0, err = 0.0;
  int lands = 0;
  auto retry = [&](double next) {
    steps_rejected++;
    retried = true;
    proposal = next;
  };
  for (int attempt = 0;; attempt++) {
    if (attempt == MAX_ATTEMPTS)
      error->all(FLERR,
                 "Fix spg/overdamped: the adaptive step found no step meeting the tolerance "
                 "{} at step {} (time {:.10g}) in {} tries, the last {:.4g} (error {:.3g} of "
                 "the tolerance): the state may have blown up, or raise the tolerance",
                 adapt_tol, step, tn, MAX_ATTEMPTS, dstep, err);
    // end on the sample time, or go half way if it is near
    dstep = proposal;
    lands = 0;
    if (tsample < INFINITY) {
      const double left = tsample - tn;
      if (dstep >= left * (1.0 - 1e-9)) {
        dstep = left;
        lands = 1;
      } else if (dstep > 0.5 * left) {
        dstep = 0.5 * left;
      }
    }
    const double a = GAMMA * dstep * mobility;
    double dtau[9];
    for (int k = 0; k < 9; k++) dtau[k] = dstep * rate_map[k];
    adaptive_shift(dtau, shift);
    cg_preconditioner(a, full);

    // stage 1: W k1 = F_n - gamma shift
    for (int k = 0; k < n3; k++) rhs[k] = fn[k] - GAMMA * shift[k];
    if (adaptive_solve(rhs, a, dstep, k1)) {
      retry(0.25 * dstep);
      continue;
    }
    for (int k = 0; k < n3; k++) k1[k] = u[k];
    const double move1 = dstep * max_norm(k1, nlocal, world);
    if (!(move1 <= SKIN_FRACTION * skin)) {
      retry(std::isfinite(move1) ? SAFETY * dstep * SKIN_FRACTION * skin / move1 : 0.25 * dstep);
      continue;
    }
    // the trial positions y_n + dt k1 in the box of t_n + dt, their ghosts and, if the lists
    // still hold them, their forces (J keeps the contacts of y_n)
    for (int i = 0; i < nlocal; i++)
      for (int k = 0; k < 3; k++) {
        xn[3 * i + k] = x[3 * i + k];
        xt[3 * i + k] = x[3 * i + k] + dstep * k1[3 * i + k];
      }
    if (shear) adaptive_box(tilts_n, dstep, xt);
    else
      for (int k = 0; k < n3; k++) x[k] = xt[k];
    comm->forward_comm();
    const bool stale = rebuild_need() >= skin;
    if (!stale) {
      double *fall = atom->f[0];
      for (int k = 0; k < 3 * (atom->nlocal + atom->nghost); k++) fall[k] = 0.0;
      pair->compute(0, 0);
      if (force->newton_pair) comm->reverse_comm();
    }
    // back to y_n and its box
    if (shear) adaptive_box(tilts_n, 0.0, xn);
    else
      for (int k = 0; k < n3; k++) x[k] = xn[k];
    if (stale) {
      comm->forward_comm();
      dt_next = proposal;
      null_step(tn);
      return;
    }

    // stage 2: W k2 = M f(t_n + dt, y_n + dt k1) - 2 k1 + gamma shift, from -k1
    for (int i = 0; i < nlocal; i++)
      for (int k = 0; k < 3; k++) {
        const int m = 3 * i + k;
        rhs[m] = (mask[i] & groupbit) ? mobility * f[m] + GAMMA * shift[m] - 2.0 * k1[m] : 0.0;
        xn[m] = -k1[m];    // xn is free until the next try: the start guess of k2
      }
    // x_n is needed again if the step is retried: keep it in x (restored above)
    if (adaptive_solve(rhs, a, dstep, xn)) {
      retry(0.25 * dstep);
      continue;
    }
    // the error: the first-order solution y_n + dt k1 against y_n+1
    for (int k = 0; k < n3; k++) rhs[k] = 0.5 * dstep * (k1[k] + u[k]);
    err = (error_norm == NORM_RMS ? rms_norm(rhs, nlocal, group_count, world)
                                  : max_norm(rhs, nlocal, world)) /
        (radius_drag * adapt_tol);
    if (err <= 1.0) break;
    retry(dstep * (std::isfinite(err) ? std::max(SHRINK, SAFETY / std::sqrt(err)) : SHRINK));
  }

  // accepted: y_n+1 = y_n + dt (3 k1 + k2) / 2 in the box of t_n+1, where LAMMPS evaluates
  // the next forces; v = v_stream + that velocity
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      const int m = 3 * i + k;
      rhs[m] = (mask[i] & groupbit) ? 1.5 * k1[m] + 0.5 * u[m] : 0.0;
      xt[m] = x[m] + dstep * rhs[m];
    }
  if (shear) adaptive_box(tilts_n, dstep, xt);
  else
    for (int k = 0; k < n3; k++) x[k] = xt[k];
  double stream[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (shear) stream_velocity(x + 3 * i, stream);
    for (int k = 0; k < 3; k++) v[3 * i + k] = stream[k] + rhs[3 * i + k];
  }
  update->atime = lands ? tsample : tn + dstep;
  update->atimestep = step;
  if (dstep != update->dt) {
    // as fix dt/reset changes it (the time is set above)
    update->dt = dstep;
    if (force->pair) force->pair->reset_dt();
    for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
    output->reset_dt();
  }
  time_forces = tn + dstep;
  on_sample = lands;
  last_error = err;
  steps_accepted++;
  // a PI controller (Gustafsson) took 3x more steps: the estimate varies by decades from one
  // step to the next in the elastic loading, which its proportional term reads as a trend
  double factor = SAFETY / std::sqrt(std::max(err, 1e-12));
  factor = std::max(SHRINK, std::min(factor, retried ? 1.0 : GROWTH));
  // a step cut short by the sample time says nothing against the step proposed before
  dt_next = dstep * factor;
  if (lands && dstep < proposal) dt_next = std::max(dt_next, proposal);
}
