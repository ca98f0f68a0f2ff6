/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix spg/overdamped: inertialess motion of soft particles in a solvent,

     u_i = v_stream(x_i) + M f_i,    M = f_phi / (6 pi R eta_s),

   integrated with forward Euler (x += dt u), the specified scheme
   (docs/model.md#integrators), or with
   'integrator implicit' linearly implicit Euler (fix_spg_overdamped_implicit.cpp),
   whose step is not bound by the stiffest contact. f_i holds the pair forces
   of the previous positions and velocities. v_stream is the affine flow of
   fix deform, computed from the box rates the way compute temp/deform
   does, so its origin is the one LAMMPS's velocity remap (remap v) uses
   and a particle crossing a y boundary sees no jump in its drag.

   Under shear the step is split: initial_integrate() moves by dt M f, and
   end_of_step(), after fix deform has changed the box, moves every atom
   affinely with the box (as 'remap x' would). fix deform changes the box
   only at the end of a step, so moving by dt u_stream before the forces
   would put the atoms one step of strain ahead of the box in which the
   forces see them: images across y would then be off by gdot dt Ly along
   x, wrongly compressing or separating every contact across that boundary.

   Neighbor lists under shear: LAMMPS's distance check sees the affine
   displacement (up to gdot dt Ly per step near the y edges) and shrinks
   its trigger by the motion of the box corners, so it rebuilds every few
   steps at large strains per step although neighbours hardly move
   relative to each other. With 'neigh affine' (the default under shear)
   this fix takes that decision instead (see post_integrate()): a pair
   further apart than its cutoff + skin at the last build, d0, is now
   A d0 + (n_i - n_j), with A = H H0^-1 the affine map of the box since
   then and n the non-affine displacements H (lamda - lamda0), so it can
   come within its cutoff only if 2 max|n| + |A - I| cutneighmax >= skin.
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

#include <cmath>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ----------------------------------------------------------------------
   fix ID group spg/overdamped [shear yes|no] [fphi f] [eta eta_s]
                               [radius R] [safety s]
                               [bound lanczos|gershgorin] [iterations n]
                               [neigh affine|lammps]
                               [integrator euler|implicit] [tolerance t]
------------------------------------------------------------------------- */

enum { BOUND_LANCZOS = 0, BOUND_GERSHGORIN = 1 };
enum { INTEGRATOR_EULER = 0, INTEGRATOR_IMPLICIT = 1 };

FixSPGOverdamped::FixSPGOverdamped(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), shear(0), fphi(0.01), eta(1.0), radius(-1.0), safety(0.5),
    bound(BOUND_LANCZOS), lanczos_iter(40), integrator(INTEGRATOR_EULER), cg_tol(1e-2),
    cg_maxiter(1000), cg_tol_given(0), adapt_tol(0.0), dt_max(0.0), sample_every(0.0),
    jacobian(JACOBIAN_FULL), error_norm(NORM_MAX), dt_next(0.0), time_run0(0.0), time_forces(0.0), on_sample(0),
    last_error(0.0), steps_accepted(0), steps_rejected(0), steps_null(0), adapt_work(nullptr),
    adapt_nmax(0), cg_iterations(0.0), cg_steps(0), cg_work(nullptr), cg_nmax(0),
    bound_cache(0.0), bound_step(-1), radius_drag(1.0), mobility(0.0), dt(0.0), first_run(1),
    affine_check(1), affine_active(0), saved_build_once(0), lamda_hold(nullptr), nhold(0),
    maxhold(0), hold_step(-1), scalar_cache(0.0), scalar_step(-1), image_hold(nullptr),
    maximage(0), flip_step(-1)
{
  time_integrate = 1;
  restart_global = 1;    // a resumed run keeps the velocities of its last step (see restart())
  force_reneighbor = 1;    // the affine rebuild check triggers builds through next_reneighbor
  next_reneighbor = -1;
  scalar_flag = 1;    // f_ID: the time step allowed by the stiffness bound
  // f_ID[1]: mean CG iterations per implicit step of this run; f_ID[2]: forward Euler's
  // stability bound (safety 1) whatever the integrator, e.g. to choose between them; the
  // adaptive step's f_ID[3]: time elapsed in this run (fix deform's variable tilt follows
  // it); [4]: 1 if this step ended on a multiple of 'sample'; [5]: the time of this step's
  // forces (its end: the fix moves the box with the atoms); [6], [7], [8]: steps accepted, rejected (retried
  // smaller) and null (a neighbor-list rebuild first) in this run
  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extscalar = 0;
  extvector = 0;

  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Fix spg/overdamped: keyword '{}' needs a value", key);
    const char *val = arg[iarg + 1];
    if (key == "shear") {
      shear = utils::logical(FLERR, val, false, lmp);
    } else if (key == "fphi") {
      fphi = utils::numeric(FLERR, val, false, lmp);
      if (fphi <= 0.0) error->all(FLERR, "Fix spg/overdamped: fphi must be > 0, got {}", fphi);
    } else if (key == "eta") {
      eta = utils::numeric(FLERR, val, false, lmp);
      if (eta <= 0.0) error->all(FLERR, "Fix spg/overdamped: eta must be > 0, got {}", eta);
    } else if (key == "radius") {
      radius = utils::numeric(FLERR, val, false, lmp);
      if (radius <= 0.0) error->all(FLERR, "Fix spg/overdamped: radius must be > 0, got {}", radius);
    } else if (key == "safety") {
      safety = utils::numeric(FLERR, val, false, lmp);
      if (!(safety > 0.0)) error->all(FLERR, "Fix spg/overdamped: safety must be > 0, got {}", safety);
    } else if (key == "bound") {
      const std::string b = val;
      if (b == "lanczos") bound = BOUND_LANCZOS;
      else if (b == "gershgorin") bound = BOUND_GERSHGORIN;
      else
        error->all(FLERR, "Fix spg/overdamped: bound must be lanczos or gershgorin, got '{}'", b);
    } else if (key == "iterations") {
      lanczos_iter = utils::inumeric(FLERR, val, false, lmp);
      if (lanczos_iter < 2)
        error->all(FLERR, "Fix spg/overdamped: iterations must be >= 2, got {}", lanczos_iter);
    } else if (key == "neigh") {
      const std::string b = val;
      if (b == "affine") affine_check = 1;
      else if (b == "lammps") affine_check = 0;
      else error->all(FLERR, "Fix spg/overdamped: neigh must be affine or lammps, got '{}'", b);
    } else if (key == "integrator") {
      const std::string b = val;
      if (b == "euler") integrator = INTEGRATOR_EULER;
      else if (b == "implicit") integrator = INTEGRATOR_IMPLICIT;
      else
        error->all(FLERR, "Fix spg/overdamped: integrator must be euler or implicit, got '{}'", b);
    } else if (key == "adapt") {
      adapt_tol = utils::numeric(FLERR, val, false, lmp);
      if (!(adapt_tol >= 0.0))
        error->all(FLERR, "Fix spg/overdamped: adapt must be >= 0 (0: a fixed step), got {}",
                   adapt_tol);
    } else if (key == "dtmax") {
      dt_max = utils::numeric(FLERR, val, false, lmp);
      if (!(dt_max >= 0.0))
        error->all(FLERR, "Fix spg/overdamped: dtmax must be >= 0 (0: no bound), got {}", dt_max);
    } else if (key == "sample") {
      sample_every = utils::numeric(FLERR, val, false, lmp);
      if (!(sample_every >= 0.0))
        error->all(FLERR, "Fix spg/overdamped: sample must be >= 0 (0: none), got {}",
                   sample_every);
    } else if (key == "norm") {
      const std::string b = val;
      if (b == "max") error_norm = NORM_MAX;
      else if (b == "rms") error_norm = NORM_RMS;
      else error->all(FLERR, "Fix spg/overdamped: norm must be max or rms, got '{}'", b);
    } else if (key == "jacobian") {
      const std::string b = val;
      if (b == "normal") jacobian = JACOBIAN_NORMAL;
      else if (b == "full") jacobian = JACOBIAN_FULL;
      else error->all(FLERR, "Fix spg/overdamped: jacobian must be normal or full, got '{}'", b);
    } else if (key == "tolerance") {
      cg_tol = utils::numeric(FLERR, val, false, lmp);
      cg_tol_given = 1;
      if (!(cg_tol > 0.0 && cg_tol < 1.0))
        error->all(FLERR, "Fix spg/overdamped: tolerance must be in (0, 1), got {}", cg_tol);
    } else {
      error->all(FLERR,
                 "Fix spg/overdamped: unknown keyword '{}': expected shear, fphi, eta, radius, "
                 "safety, bound, iterations, neigh, integrator, tolerance, adapt, dtmax, "
                 "sample, norm or jacobian",
                 key);
    }
    iarg += 2;
  }
  // Euler's step is a fraction of its stability bound; the implicit step's scale is one of
  // accuracy, which a larger multiple may still meet
  if (integrator == INTEGRATOR_EULER && safety > 1.0)
    error->all(FLERR, "Fix spg/overdamped: safety must be in (0, 1] with integrator euler "
                      "(the fraction of the stability bound), got {}", safety);
  if (adapt_tol > 0.0 && integrator != INTEGRATOR_IMPLICIT)
    error->all(FLERR, "Fix spg/overdamped: adapt needs integrator implicit (forward Euler's "
                      "step is set by its stability bound)");
  if (adapt_tol <= 0.0 && (dt_max > 0.0 || sample_every > 0.0))
    error->all(FLERR, "Fix spg/overdamped: dtmax and sample belong to the adaptive step: "
                      "give 'adapt <tolerance>' too");
  for (int k = 0; k < 6; k++) h_hold[k] = 0.0;
}

/* ---------------------------------------------------------------------- */

FixSPGOverdamped::~FixSPGOverdamped()
{
  memory->destroy(lamda_hold);
  memory->destroy(image_hold);
  memory->destroy(cg_work);
  memory->destroy(adapt_work);
}

/* ---------------------------------------------------------------------- */

int FixSPGOverdamped::setmask()
{
  return INITIAL_INTEGRATE | POST_INTEGRATE | PRE_EXCHANGE | POST_NEIGHBOR | PRE_FORCE |
      POST_FORCE | END_OF_STEP | POST_RUN;
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::init()
{
  // Domain::init() has already looked for fix deform
  if (shear && !domain->deform_flag)
    error->all(FLERR,
               "Fix spg/overdamped: shear yes needs fix deform (e.g. 'fix ID all deform 1 xy "
               "erate <rate> remap v'), but none is defined");
  if (shear && !domain->deform_vremap)
    error->all(FLERR, "Fix spg/overdamped: shear yes needs fix deform with 'remap v', "
                      "so that images across y carry the streaming velocity");
  if (!shear && domain->deform_vremap)
    error->all(FLERR, "Fix spg/overdamped: fix deform remaps velocities (remap v), "
                      "which only makes sense with 'shear yes'");
  if (shear && !domain->triclinic && domain->deform_flag)
    error->all(FLERR, "Fix spg/overdamped: shear yes needs a triclinic box");
  if (shear) {
    // the affine step in end_of_step() must see the box fix deform has just set
    bool deform_seen = false;
    for (const auto &ifix : modify->get_fix_list()) {
      if (ifix == this) break;
      if (utils::strmatch(ifix->style, "^deform")) deform_seen = true;
    }
    if (!deform_seen)
      error->all(FLERR, "Fix spg/overdamped: fix deform must be defined before fix {} "
                        "(spg/overdamped follows the box change at the end of each step)", id);
  }

  if (integrator == INTEGRATOR_IMPLICIT) {
    auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
    if (!pair)
      error->all(FLERR, "Fix spg/overdamped: integrator implicit needs pair_style spg (its "
                        "contact stiffness is the step's Jacobian)");
    // the near-field drag depends on the velocities, which the implicit step would have to
    // solve for too; taken from the step before (as forward Euler does) it would lag by a
    // step far longer than the drag's own relaxation time
    if (pair->velocity_dependent())
      error->all(FLERR, "Fix spg/overdamped: integrator implicit does not support the "
                        "near-field drag of pair spg (ehd or mu > 0): use integrator euler");
  }

  radius_drag = radius > 0.0 ? radius : mean_radius();
  mobility = fphi / (6.0 * M_PI * radius_drag * eta);
  dt = update->dt;
}

/* ---------------------------------------------------------------------- */

double FixSPGOverdamped::mean_radius()
{
  if (!atom->radius_flag)
    error->all(FLERR, "Fix spg/overdamped: without per-atom radii (atom_style sphere) "
                      "the drag radius must be given with 'radius R'");
  double sum = 0.0, count = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) {
      sum += atom->radius[i];
      count += 1.0;
    }
  double local[2] = {sum, count}, global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_SUM, world);
  if (global[1] == 0.0) error->all(FLERR, "Fix spg/overdamped: group {} has no atoms", group->names[igroup]);
  return global[0] / global[1];
}

/* ----------------------------------------------------------------------
   the near-field drag of a step uses the velocities of the step before;
   before the first step under shear, take those of the affine flow. It is
   the only velocity field continuous across the Lees-Edwards images: with
   the atoms at rest, say, every contact across the y boundary would feel
   the drag of a relative velocity gdot Ly in the first step. Called before
   the ghosts are set up, so they get these velocities too.
------------------------------------------------------------------------- */

void FixSPGOverdamped::setup_pre_exchange()
{
  if (shear && first_run) {
    double **x = atom->x;
    double **v = atom->v;
    const int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++)
      if (mask[i] & groupbit) stream_velocity(x[i], v[i]);
  }
  first_run = 0;
}

/* ----------------------------------------------------------------------
   restart state: whether the velocities are those of a step of this fix,
   and the adaptive step's next proposed step (LAMMPS keeps the last one).
   A run resumed from a restart file then starts from the velocities the
   restart holds, the previous step's, as the uninterrupted run does: its
   first near-field drag is the one the uninterrupted run would compute.
------------------------------------------------------------------------- */

void FixSPGOverdamped::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  const double list[2] = {static_cast<double>(first_run), dt_next};
  const int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), 2, fp);
}

void FixSPGOverdamped::restart(char *buf)
{
  const auto *list = reinterpret_cast<const double *>(buf);
  first_run = static_cast<int>(list[0]);
  dt_next = list[1];
}

/* ----------------------------------------------------------------------
   A flip of fix deform (its pre_exchange(), before this one) maps every
   atom into the flipped box with Domain::remap(), which changes image flags
   but, unlike Domain::pbc(), never the velocities of 'remap v'. An atom
   that was outside the box in y or z (atoms are wrapped only when lists are
   rebuilt) would keep the streaming velocity of its old image, off by
   gdot Ly, and the near-field drag of the next step would see it. Correct
   the velocity as pbc() would, by the change of the y and z image flags.
------------------------------------------------------------------------- */

void FixSPGOverdamped::pre_exchange()
{
  if (!shear || flip_step != update->ntimestep) return;
  flip_step = -1;
  double **v = atom->v;
  const imageint *image = atom->image;
  const int *mask = atom->mask;
  double h_rate[6];
  for (int k = 0; k < 6; k++) h_rate[k] = domain->h_rate[k];
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const int dy = (int) ((image[i] >> IMGBITS) & IMGMASK) - (int) ((image_hold[i] >> IMGBITS) & IMGMASK);
    const int dz = (int) (image[i] >> IMG2BITS) - (int) (image_hold[i] >> IMG2BITS);
    if (dy == 0 && dz == 0) continue;
    v[i][0] -= dy * h_rate[5] + dz * h_rate[4];
    v[i][1] -= dy * h_rate[1] + dz * h_rate[3];
    v[i][2] -= dz * h_rate[2];
  }
}

/* ----------------------------------------------------------------------
   a time step never set by the user is taken from the stiffness bound
------------------------------------------------------------------------- */

void FixSPGOverdamped::setup(int /*vflag*/)
{
  if (update->dt_default) {
    const double dtnew = stable_dt();
    if (!(dtnew > 0.0) || !std::isfinite(dtnew))
      error->all(FLERR, "Fix spg/overdamped: no contacts to bound the time step; set 'timestep'");
    // what the timestep command does between runs
    update->update_time();
    update->dt = dtnew;
    update->dt_default = 0;
    if (force->pair) force->pair->reset_dt();
    for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
    output->reset_dt();
    // fix deform turned its rates into box targets for the run with the old dt in its
    // init() (it has no reset_dt()): redo that, or the box would deform at a rate scaled
    // by dt_old / dt_new. Nothing has moved yet, so its start box is unchanged.
    for (auto &ifix : modify->get_fix_by_style("^deform")) ifix->init();
    utils::logmesg(lmp, "fix spg/overdamped: time step set to {:.8g} ({} x the stability bound)\n",
                   dtnew, safety);
  }
  dt = update->dt;
  if (adapt_tol > 0.0) adaptive_setup();
  // the implicit step's velocities are its last solution, the start of its next one
  if (integrator == INTEGRATOR_EULER) set_velocities();
  if (shear) hold_box();
  scalar_step = bound_step = -1;
  cg_iterations = 0.0;
  cg_steps = 0;

  // replace LAMMPS's distance check for this run, if it is on and the hold
  // positions belong to the current lists (a 'run pre no' may skip the build)
  affine_active = 0;
  next_reneighbor = -1;
  if (shear && affine_check && neighbor->dist_check && !neighbor->build_once &&
      neighbor->every == 1 && neighbor->delay == 0 && hold_step == neighbor->lastcall &&
      nhold == atom->nlocal) {
    affine_active = 1;
    saved_build_once = neighbor->build_once;
    neighbor->build_once = 1;    // decide() now rebuilds only when a fix asks for it
  }
}

/* ----------------------------------------------------------------------
   fractional coordinates of the local atoms right after a build
------------------------------------------------------------------------- */

void FixSPGOverdamped::setup_post_neighbor()
{
  store_hold();
}

void FixSPGOverdamped::post_neighbor()
{
  store_hold();
}

void FixSPGOverdamped::store_hold()
{
  // the adaptive step checks its trial positions against the lists (rebuild_need())
  if (!(shear && affine_check) && !(adapt_tol > 0.0)) return;
  const int nlocal = atom->nlocal;
  if (nlocal > maxhold) {
    maxhold = atom->nmax;
    memory->destroy(lamda_hold);
    memory->create(lamda_hold, 3 * maxhold, "spg/overdamped:lamda_hold");
  }
  double **x = atom->x;
  double h_inv[6];
  for (int k = 0; k < 6; k++) h_inv[k] = domain->h_inv[k];
  double lo[3];
  for (int k = 0; k < 3; k++) lo[k] = domain->boxlo[k];
  for (int i = 0; i < nlocal; i++) {
    const double d0 = x[i][0] - lo[0], d1 = x[i][1] - lo[1], d2 = x[i][2] - lo[2];
    lamda_hold[3 * i + 0] = h_inv[0] * d0 + h_inv[5] * d1 + h_inv[4] * d2;
    lamda_hold[3 * i + 1] = h_inv[1] * d1 + h_inv[3] * d2;
    lamda_hold[3 * i + 2] = h_inv[2] * d2;
  }
  for (int k = 0; k < 6; k++) h_hold[k] = domain->h[k];
  nhold = nlocal;
  hold_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   rebuild decision of this step (runs just before Neighbor::decide()):
   2 max|H (lamda - lamda_hold)| + |H H_hold^-1 - I|_F cutneighmax >= skin
------------------------------------------------------------------------- */

void FixSPGOverdamped::post_integrate()
{
  if (!affine_active) return;
  if (rebuild_need() >= neighbor->skin) next_reneighbor = update->ntimestep;
}

/* ----------------------------------------------------------------------
   2 max|H (lamda - lamda_hold)| + |H H_hold^-1 - I|_F cutneighmax over all
   processors, at the current positions and box
------------------------------------------------------------------------- */

double FixSPGOverdamped::rebuild_need()
{
  double h[6];
  for (int k = 0; k < 6; k++) h[k] = domain->h[k];
  double lo[3];
  for (int k = 0; k < 3; k++) lo[k] = domain->boxlo[k];
  double h_inv[6];
  for (int k = 0; k < 6; k++) h_inv[k] = domain->h_inv[k];

  // A - I with A = H H_hold^-1; both upper triangular (Voigt order xx yy zz yz xz xy)
  const double *g = h_hold;
  const double gi0 = 1.0 / g[0], gi1 = 1.0 / g[1], gi2 = 1.0 / g[2];
  const double gi5 = -g[5] * gi0 * gi1;
  const double gi3 = -g[3] * gi1 * gi2;
  const double gi4 = (g[5] * g[3] - g[1] * g[4]) * gi0 * gi1 * gi2;
  const double a00 = h[0] * gi0 - 1.0;
  const double a01 = h[0] * gi5 + h[5] * gi1;
  const double a02 = h[0] * gi4 + h[5] * gi3 + h[4] * gi2;
  const double a11 = h[1] * gi1 - 1.0;
  const double a12 = h[1] * gi3 + h[3] * gi2;
  const double a22 = h[2] * gi2 - 1.0;
  const double affine = std::sqrt(a00 * a00 + a01 * a01 + a02 * a02 + a11 * a11 + a12 * a12 +
                                  a22 * a22);

  double **x = atom->x;
  const int nlocal = atom->nlocal;
  double dmax2 = 0.0;
  for (int i = 0; i < nlocal; i++) {
    const double d0 = x[i][0] - lo[0], d1 = x[i][1] - lo[1], d2 = x[i][2] - lo[2];
    const double l0 = h_inv[0] * d0 + h_inv[5] * d1 + h_inv[4] * d2 - lamda_hold[3 * i + 0];
    const double l1 = h_inv[1] * d1 + h_inv[3] * d2 - lamda_hold[3 * i + 1];
    const double l2 = h_inv[2] * d2 - lamda_hold[3 * i + 2];
    const double n0 = h[0] * l0 + h[5] * l1 + h[4] * l2;
    const double n1 = h[1] * l1 + h[3] * l2;
    const double n2 = h[2] * l2;
    const double d2sq = n0 * n0 + n1 * n1 + n2 * n2;
    dmax2 = d2sq > dmax2 ? d2sq : dmax2;
  }
  const double local = 2.0 * std::sqrt(dmax2) + affine * neighbor->cutneighmax;
  double need;
  MPI_Allreduce(&local, &need, 1, MPI_DOUBLE, MPI_MAX, world);
  return need;
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::post_run()
{
  if (affine_active) neighbor->build_once = saved_build_once;
  affine_active = 0;
}

/* ---------------------------------------------------------------------- */

double FixSPGOverdamped::memory_usage()
{
  return (3.0 * maxhold + 21.0 * cg_nmax + 18.0 * adapt_nmax) * sizeof(double) + (double) maximage * sizeof(imageint);
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::initial_integrate(int /*vflag*/)
{
  // u = v_stream(x) + M f, then x += dt M f (the non-affine part; the affine
  // part follows the box in end_of_step()), in one pass over the atoms; the
  // implicit step replaces dt M f by its solution d
  if (adapt_tol > 0.0) {
    adaptive_step();    // moves the atoms and sets the velocities itself
    return;
  }
  const double *f = atom->f[0];
  if (integrator == INTEGRATOR_IMPLICIT) {
    if (atom->nmax > cg_nmax) {
      cg_nmax = atom->nmax;
      memory->destroy(cg_work);
      memory->create(cg_work, 21 * cg_nmax, "spg/overdamped:cg_work");
    }
    implicit_velocity(cg_work);
    f = cg_work;    // the non-affine velocity of the step, in place of M f
  }
  double *const x = atom->x[0];
  double *const v = atom->v[0];
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double m = integrator == INTEGRATOR_IMPLICIT ? 1.0 : mobility;
  const double dtl = dt;
  const double dtm = dt * m;
  const int bit = groupbit;

  if (!shear) {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & bit)
        for (int k = 0; k < 3; k++) {
          v[3 * i + k] = m * f[3 * i + k];
          x[3 * i + k] += dtl * v[3 * i + k];
        }
    return;
  }

  double h_rate[6];
  for (int k = 0; k < 6; k++) h_rate[k] = domain->h_rate[k];
  double h_ratelo[3];
  for (int k = 0; k < 3; k++) h_ratelo[k] = domain->h_ratelo[k];
  double h_inv[6];
  for (int k = 0; k < 6; k++) h_inv[k] = domain->h_inv[k];
  double lo[3];
  for (int k = 0; k < 3; k++) lo[k] = domain->boxlo[k];
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & bit) {
      double *xi = x + 3 * i, *vi = v + 3 * i;
      const double *fi = f + 3 * i;
      const double d0 = xi[0] - lo[0], d1 = xi[1] - lo[1], d2 = xi[2] - lo[2];
      const double l0 = h_inv[0] * d0 + h_inv[5] * d1 + h_inv[4] * d2;
      const double l1 = h_inv[1] * d1 + h_inv[3] * d2;
      const double l2 = h_inv[2] * d2;
      vi[0] = h_rate[0] * l0 + h_rate[5] * l1 + h_rate[4] * l2 + h_ratelo[0] + m * fi[0];
      vi[1] = h_rate[1] * l1 + h_rate[3] * l2 + h_ratelo[1] + m * fi[1];
      vi[2] = h_rate[2] * l2 + h_ratelo[2] + m * fi[2];
      xi[0] += dtm * fi[0];
      xi[1] += dtm * fi[1];
      xi[2] += dtm * fi[2];
    }
}

/* ----------------------------------------------------------------------
   the implicit step of the next step solves with the K of this step's forces
------------------------------------------------------------------------- */

void FixSPGOverdamped::setup_pre_force(int vflag)
{
  pre_force(vflag);
}

void FixSPGOverdamped::pre_force(int /*vflag*/)
{
  if (integrator != INTEGRATOR_IMPLICIT) return;
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  if (!pair) return;
  if (adapt_tol > 0.0 && jacobian == JACOBIAN_FULL) pair->request_elastic_contacts();
  else pair->request_contacts();
}

/* ----------------------------------------------------------------------
   the box of this step's forces, after any flip of fix deform (pre_exchange)
------------------------------------------------------------------------- */

void FixSPGOverdamped::post_force(int /*vflag*/)
{
  if (shear) hold_box();
}

void FixSPGOverdamped::hold_box()
{
  for (int k = 0; k < 3; k++) boxlo_force[k] = domain->boxlo[k];
  for (int k = 0; k < 6; k++) h_inv_force[k] = domain->h_inv[k];
}

/* ----------------------------------------------------------------------
   D = H H_force^-1 - I (row-major 3x3, upper triangular): the affine map of
   the box since the forces were evaluated, x - x_force = D del for a
   separation del of the forces' box; 0 without shear
------------------------------------------------------------------------- */

void FixSPGOverdamped::affine_since_forces(double *dmat) const
{
  for (int k = 0; k < 9; k++) dmat[k] = 0.0;
  if (!shear) return;
  const double *h = domain->h, *g = h_inv_force;
  dmat[0] = h[0] * g[0] - 1.0;
  dmat[1] = h[0] * g[5] + h[5] * g[1];
  dmat[2] = h[0] * g[4] + h[5] * g[3] + h[4] * g[2];
  dmat[4] = h[1] * g[1] - 1.0;
  dmat[5] = h[1] * g[3] + h[3] * g[2];
  dmat[8] = h[2] * g[2] - 1.0;
}

/* ----------------------------------------------------------------------
   affine step: keep the fractional coordinates the atoms had in the box of
   the forces, in the box fix deform has just set (one step dt h_rate later;
   a flip in between changes only the representation of the same lattice).
   Ghosts are mapped too: the map takes an image x + H_old m of an atom to
   the image of the mapped atom in the new box, so ghosts stay consistent
   for whatever reads them before the next communication (computes at
   output time, f_ID), without an extra forward communication.
------------------------------------------------------------------------- */

void FixSPGOverdamped::end_of_step()
{
  if (!shear) return;
  // x -> boxlo + H (H_force^-1 (x - boxlo_force)), written out (upper triangular)
  double *const x = atom->x[0];
  const int *mask = atom->mask;
  const int nall = atom->nlocal + atom->nghost;
  double h[6];
  for (int k = 0; k < 6; k++) h[k] = domain->h[k];
  double lo[3];
  for (int k = 0; k < 3; k++) lo[k] = domain->boxlo[k];
  double g[6];
  for (int k = 0; k < 6; k++) g[k] = h_inv_force[k];
  double lof[3];
  for (int k = 0; k < 3; k++) lof[k] = boxlo_force[k];
  const int bit = groupbit;
  for (int i = 0; i < nall; i++)
    if (mask[i] & bit) {
      double *xi = x + 3 * i;
      const double d0 = xi[0] - lof[0], d1 = xi[1] - lof[1], d2 = xi[2] - lof[2];
      const double l0 = g[0] * d0 + g[5] * d1 + g[4] * d2;
      const double l1 = g[1] * d1 + g[3] * d2;
      const double l2 = g[2] * d2;
      xi[0] = h[0] * l0 + h[5] * l1 + h[4] * l2 + lo[0];
      xi[1] = h[1] * l1 + h[3] * l2 + lo[1];
      xi[2] = h[2] * l2 + lo[2];
    }

  // a flip of fix deform next step: keep the image flags it will change (pre_exchange())
  const bigint next = update->ntimestep + 1;
  for (auto &ifix : modify->get_fix_by_style("^deform"))
    if (ifix->force_reneighbor && ifix->next_reneighbor == next) flip_step = next;
  if (flip_step == next) {
    const int nlocal = atom->nlocal;
    if (nlocal > maximage) {
      maximage = atom->nmax;
      memory->destroy(image_hold);
      memory->create(image_hold, maximage, "spg/overdamped:image_hold");
    }
    for (int i = 0; i < nlocal; i++) image_hold[i] = atom->image[i];
  }
}

/* ----------------------------------------------------------------------
   u = v_stream + M f; v_stream = h_rate . lamda + h_ratelo
------------------------------------------------------------------------- */

void FixSPGOverdamped::set_velocities()
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double m = mobility;

  if (!shear) {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        v[i][0] = m * f[i][0];
        v[i][1] = m * f[i][1];
        v[i][2] = m * f[i][2];
      }
    return;
  }

  double stream[3];
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      stream_velocity(x[i], stream);
      v[i][0] = stream[0] + m * f[i][0];
      v[i][1] = stream[1] + m * f[i][1];
      v[i][2] = stream[2] + m * f[i][2];
    }
}

/* ----------------------------------------------------------------------
   affine velocity of the box deformation at x: h_rate . lamda + h_ratelo
------------------------------------------------------------------------- */

void FixSPGOverdamped::stream_velocity(const double *x, double *u)
{
  double h_rate[6];
  for (int k = 0; k < 6; k++) h_rate[k] = domain->h_rate[k];
  double h_ratelo[3];
  for (int k = 0; k < 3; k++) h_ratelo[k] = domain->h_ratelo[k];
  double h_inv[6];
  for (int k = 0; k < 6; k++) h_inv[k] = domain->h_inv[k];
  const double *boxlo = domain->boxlo;
  const double d0 = x[0] - boxlo[0];
  const double d1 = x[1] - boxlo[1];
  const double d2 = x[2] - boxlo[2];
  const double l0 = h_inv[0] * d0 + h_inv[5] * d1 + h_inv[4] * d2;
  const double l1 = h_inv[1] * d1 + h_inv[3] * d2;
  const double l2 = h_inv[2] * d2;
  u[0] = h_rate[0] * l0 + h_rate[5] * l1 + h_rate[4] * l2 + h_ratelo[0];
  u[1] = h_rate[1] * l1 + h_rate[3] * l2 + h_ratelo[1];
  u[2] = h_rate[2] * l2 + h_ratelo[2];
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::reset_dt()
{
  dt = update->dt;
}

/* ----------------------------------------------------------------------
   forward Euler on du/dt = -M H u is stable for dt < 2 / lambda_max(M H).
   bound lanczos:    lambda_max from Lanczos iterations on H (PairSPG::
                     lambda_max_estimate(): top Ritz value + its residual,
                     at most the Gershgorin bound), dt = safety 2 / (M lambda)
   bound gershgorin: lambda_max <= 2 max_i sum_j k_ij, dt = safety / (M max sum k)
------------------------------------------------------------------------- */

double FixSPGOverdamped::stable_dt()
{
  if (integrator == INTEGRATOR_IMPLICIT) {
    // accuracy, not stability: the relaxation time of a typical contact network, 1 / (M k),
    // k the mean normal stiffness summed per atom (the mean, not the max, of Gershgorin's sum)
    auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
    const double kmean = pair ? pair->mean_normal_stiffness() : 0.0;
    if (kmean <= 0.0) return 0.0;
    return safety / (mobility * kmean);
  }
  return safety * euler_bound();
}

double FixSPGOverdamped::euler_bound()
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  if (!pair) return 0.0;
  if (bound == BOUND_GERSHGORIN) {
    const double kmax = pair->max_stiffness_sum();
    if (kmax <= 0.0) return 0.0;
    return 1.0 / (mobility * kmax);
  }
  const double lam = pair->lambda_max_estimate(lanczos_iter);
  if (lam <= 0.0) return 0.0;
  return 2.0 / (mobility * lam);
}

double FixSPGOverdamped::compute_vector(int n)
{
  if (n == 0) return cg_steps > 0 ? cg_iterations / static_cast<double>(cg_steps) : 0.0;
  if (n == 2) return current_time() - time_run0;
  if (n == 3) return on_sample;
  if (n == 4) return time_forces;
  if (n == 5) return static_cast<double>(steps_accepted);
  if (n == 6) return static_cast<double>(steps_rejected);
  if (n == 7) return static_cast<double>(steps_null);
  // once per time step, as f_ID
  if (bound_step != update->ntimestep) {
    bound_cache = euler_bound();
    bound_step = update->ntimestep;
  }
  return bound_cache;
}

double FixSPGOverdamped::compute_scalar()
{
  // once per time step of a run (thermo output and fix halt may both ask);
  // setup() clears it, so a 'run 0' after changes always recomputes
  if (scalar_step != update->ntimestep) {
    scalar_cache = stable_dt();
    scalar_step = update->ntimestep;
  }
  return scalar_cache;
}
