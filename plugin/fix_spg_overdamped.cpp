/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix spg/overdamped: inertialess motion of soft particles in a solvent,

     u_i = v_stream(x_i) + M f_i,    M = f_phi / (6 pi R eta_s),

   integrated with forward Euler (x += dt u). f_i holds the pair forces of
   the previous positions and velocities. v_stream is the affine flow of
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
------------------------------------------------------------------------- */

#include "fix_spg_overdamped.h"

#include "pair_spg.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "output.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ----------------------------------------------------------------------
   fix ID group spg/overdamped [shear yes|no] [fphi f] [eta eta_s]
                               [radius R] [safety s]
------------------------------------------------------------------------- */

FixSPGOverdamped::FixSPGOverdamped(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), shear(0), fphi(0.01), eta(1.0), radius(-1.0), safety(0.5),
    mobility(0.0), dt(0.0), first_run(1)
{
  time_integrate = 1;
  scalar_flag = 1;    // f_ID: the time step allowed by the stiffness bound
  global_freq = 1;
  extscalar = 0;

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
      if (safety <= 0.0 || safety > 1.0)
        error->all(FLERR, "Fix spg/overdamped: safety must be in (0, 1], got {}", safety);
    } else {
      error->all(FLERR,
                 "Fix spg/overdamped: unknown keyword '{}': expected shear, fphi, eta, radius or safety",
                 key);
    }
    iarg += 2;
  }
}

/* ---------------------------------------------------------------------- */

int FixSPGOverdamped::setmask()
{
  return INITIAL_INTEGRATE | PRE_EXCHANGE | POST_FORCE | END_OF_STEP;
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

  const double r = radius > 0.0 ? radius : mean_radius();
  mobility = fphi / (6.0 * M_PI * r * eta);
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
  set_velocities();
  if (shear) hold_box();
}

/* ---------------------------------------------------------------------- */

void FixSPGOverdamped::initial_integrate(int /*vflag*/)
{
  set_velocities();

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  if (shear) {
    // non-affine part only; the affine part follows the box in end_of_step()
    const double dtm = dt * mobility;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        x[i][0] += dtm * f[i][0];
        x[i][1] += dtm * f[i][1];
        x[i][2] += dtm * f[i][2];
      }
    return;
  }
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      x[i][0] += dt * v[i][0];
      x[i][1] += dt * v[i][1];
      x[i][2] += dt * v[i][2];
    }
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
  double **x = atom->x;
  const int *mask = atom->mask;
  const int nall = atom->nlocal + atom->nghost;
  double lamda[3];
  for (int i = 0; i < nall; i++)
    if (mask[i] & groupbit) {
      domain->x2lamda(x[i], lamda, boxlo_force, h_inv_force);
      domain->lamda2x(lamda, x[i]);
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
  const double *h_rate = domain->h_rate;
  const double *h_ratelo = domain->h_ratelo;
  const double *h_inv = domain->h_inv;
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
   forward Euler on du/dt = -M H u is stable for dt < 2 / lambda_max(M H);
   Gershgorin: lambda_max <= 2 max_i sum_j k_ij, so dt < 1 / (M max sum k)
------------------------------------------------------------------------- */

double FixSPGOverdamped::stable_dt()
{
  auto *pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  if (!pair) return 0.0;
  const double kmax = pair->max_stiffness_sum();
  if (kmax <= 0.0) return 0.0;
  return safety / (mobility * kmax);
}

double FixSPGOverdamped::compute_scalar()
{
  return stable_dt();
}
