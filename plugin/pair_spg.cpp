/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   pair_style spg: elastic repulsion of soft particle glasses between
   overlapping spheres, with optional near-field drag (EHD lubrication
   and Coulomb-like sliding friction) tangential to the contact.
------------------------------------------------------------------------- */

#include "pair_spg.h"

#include "spg_kernel.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

PairSPG::PairSPG(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  restartinfo = 1;
  one_coeff = 1;
  writedata = 1;
  finitecutflag = 1;
  // forward: the ghosts' Lanczos vectors of the time-step bound (3 values); reverse: the
  // ghosts' shares of per-atom sums, the stiffness sum of the bound (1), the diagonal
  // blocks of the implicit step (6) and of compute spg/elastic (12). The force loop
  // itself needs no communication of its own.
  comm_forward = 3;
  comm_reverse = 12;
  comm_mode = 0;

  law = SPG::HERTZ;
  nexp = 1.5;
  ehd = 0;
  mu = 0.0;
  estar = 1.0;
  eta = 1.0;
  maxrad = 0.0;
  stiff = nullptr;
  nmax_stiff = 0;
  lz_v = lz_w = nullptr;
  nmax_lz = 0;
  kblock = nullptr;
  nmax_kblock = 0;
  kc = nullptr;
  nkc = maxkc = 0;
  ec = nullptr;
  nec = maxec = 0;
  ec_remote = 0;
  eblock = nullptr;
  nmax_eblock = 0;
  kc_remote = 0;
  store_contacts = STORE_NONE;
  kc_step = ec_step = -1;
  ghost_target_build = -1;

  // extra quantities for compute pair: number of contacts, sum of overlaps
  nextra = 2;
  pvector = new double[nextra];
  pvector[0] = pvector[1] = 0.0;
}

/* ---------------------------------------------------------------------- */

PairSPG::~PairSPG()
{
  delete[] pvector;
  memory->destroy(stiff);
  memory->destroy(lz_v);
  memory->destroy(lz_w);
  memory->destroy(kblock);
  memory->sfree(kc);
  memory->destroy(eblock);
  memory->sfree(ec);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

/* ---------------------------------------------------------------------- */

void PairSPG::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  pvector[0] = pvector[1] = 0.0;

  const int near = velocity_dependent();

  // (the implicit step refuses the near-field drag: no near-field kernel stores contacts)
  const int store = near ? STORE_NONE : store_contacts;
  store_contacts = STORE_NONE;
  SPG::with_law(law, [&](auto L) {
    constexpr int LAW = decltype(L)::value;
    if (evflag) {
      if (near) eval<LAW, 1, 1>();
      else if (store == STORE_NORMAL) eval<LAW, 0, 1, STORE_NORMAL>();
      else if (store == STORE_ELASTIC) eval<LAW, 0, 1, STORE_ELASTIC>();
      else eval<LAW, 0, 1>();
    } else {
      if (near) eval<LAW, 1, 0>();
      else if (store == STORE_NORMAL) eval<LAW, 0, 0, STORE_NORMAL>();
      else if (store == STORE_ELASTIC) eval<LAW, 0, 0, STORE_ELASTIC>();
      else eval<LAW, 0, 0>();
    }
  });

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   LAW: force law, NEAR: near-field drag on, EVFLAG: tally energy/virial,
   STORE: store the contacts of the normal stiffness K (STORE_NORMAL, the
   implicit step) or of the elastic Hessian H (STORE_ELASTIC, the adaptive
   step; the same values as store_elastic_contacts())
------------------------------------------------------------------------- */

template <int LAW, int NEAR, int EVFLAG, int STORE> void PairSPG::eval()
{
  // flat views of the per-atom arrays (LAMMPS stores them contiguously)
  const double *const x = atom->x[0];
  const double *const v = NEAR ? atom->v[0] : nullptr;
  double *const f = atom->f[0];
  const double *const radius = atom->radius;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  const double pref = 4.0 / 3.0 * estar;
  const double etae = eta * estar;
  const double n = nexp;
  double ncontact = 0.0, sumeps = 0.0;
  int remote = 0;
  if (STORE == STORE_NORMAL) begin_contacts();
  if (STORE == STORE_ELASTIC) begin_elastic_contacts();

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[3 * i + 0];
    const double ytmp = x[3 * i + 1];
    const double ztmp = x[3 * i + 2];
    const double radi = radius[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;
    double bi[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};    // STORE: the diagonal block of K_ii

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xtmp - x[3 * j + 0];
      const double dely = ytmp - x[3 * j + 1];
      const double delz = ztmp - x[3 * j + 2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;
      if (rsq >= radsum * radsum) continue;

      // near field: tangential relative velocity t = u_par |del|^2 (no division yet)
      double tx = 0.0, ty = 0.0, tz = 0.0, st = 1.0;
      bool slide = false;
      if (NEAR) {
        const double dvx = v[3 * i + 0] - v[3 * j + 0];
        const double dvy = v[3 * i + 1] - v[3 * j + 1];
        const double dvz = v[3 * i + 2] - v[3 * j + 2];
        const double dvdel = dvx * delx + dvy * dely + dvz * delz;
        tx = dvx * rsq - dvdel * delx;
        ty = dvy * rsq - dvdel * dely;
        tz = dvz * rsq - dvdel * delz;
        const double tsq = tx * tx + ty * ty + tz * tz;
        const double vrel2 = dvx * dvx + dvy * dvy + dvz * dvz;
        // no drag without sliding; a rounding-level u_par is no sliding (see SLIDE_FLOOR):
        // |u_par| > SLIDE_FLOOR |u_ab|, with |u_par| = |t| / rsq
        slide = tsq > SPG::SLIDE_FLOOR * SPG::SLIDE_FLOOR * vrel2 * rsq * rsq;
        if (slide) st = std::sqrt(tsq);
      }

      // one division for 1/r, Rc = Ri Rj / (Ri + Rj), 1/Rc (and 1/|t| with near field)
      const double r = std::sqrt(rsq);
      const double pij = radi * radj;
      const double den = r * radsum * pij;
      const double dd = 1.0 / (NEAR ? den * st : den);
      const double d = NEAR ? dd * st : dd;    // 1 / (r (Ri + Rj) Ri Rj)
      const double rinv = radsum * pij * d;
      const double rc = pij * pij * r * d;
      const double eps = (radsum - r) * (radsum * radsum * r * d);
      const double ph = SPG::phi<LAW>(eps, n);
      const double fnormal = pref * rc * rc * ph;
      const double fpair = fnormal * rinv;
      double fx = delx * fpair;
      double fy = dely * fpair;
      double fz = delz * fpair;
      if (STORE == STORE_NORMAL) {
        const double del[3] = {delx, dely, delz};
        add_contact(i, j, del, pref * rc * SPG::dphi<LAW>(eps, n) * rinv * rinv, nlocal, newton,
                    bi, remote);
      }
      if (STORE == STORE_ELASTIC) {
        // the geometry as each_contact() computes it, so that H is the same bit for bit
        const double del[3] = {delx, dely, delz};
        add_elastic_contact<LAW>(i, j, del, SPG::contact(rsq, radi, radj), nlocal, newton,
                                 remote);
      }

      if (NEAR && slide) {
        const double vt = st * rinv * rinv;    // |u_par|
        const double ftan = SPG::nearfield_drag<LAW>(fnormal, eps, ph, rc, vt, mu, ehd, etae);
        const double scale = -ftan * (den * dd);    // -ftan / |t|
        fx += scale * tx;
        fy += scale * ty;
        fz += scale * tz;
      }

      fxi += fx;
      fyi += fy;
      fzi += fz;
      if (newton || j < nlocal) {
        f[3 * j + 0] -= fx;
        f[3 * j + 1] -= fy;
        f[3 * j + 2] -= fz;
      }

      if (EVFLAG) {
        const double evdwl = eflag_either ? pref * rc * rc * rc * SPG::psi<LAW>(eps, n) : 0.0;
        if (NEAR)
          // The force and separation arguments are exchanged on purpose: LAMMPS tallies
          // virial[3] = sum del_x f_y, docs/model.md's stress needs sum f_x del_y (x-force across
          // planes of constant y, the shear stress of a flow along x with gradient y). Both
          // agree for central forces; the near-field drag is not central (init_style also
          // turns off the f.r virial, which would use LAMMPS's order).
          ev_tally_xyz(i, j, nlocal, newton, evdwl, 0.0, delx, dely, delz, fx, fy, fz);
        else
          ev_tally(i, j, nlocal, newton, evdwl, 0.0, fpair, delx, dely, delz);
        if (eflag_global) {
          // a pair across processors is seen twice when newton is off
          const double w = (newton || j < nlocal) ? 1.0 : 0.5;
          ncontact += w;
          sumeps += w * eps;
        }
      }
    }
    f[3 * i + 0] += fxi;
    f[3 * i + 1] += fyi;
    f[3 * i + 2] += fzi;
    if (STORE == STORE_NORMAL)
      for (int m = 0; m < 6; m++) kblock[6 * i + m] += bi[m];
  }

  if (EVFLAG && eflag_global) {
    pvector[0] = ncontact;
    pvector[1] = sumeps;
  }
  if (STORE == STORE_NORMAL) end_contacts(remote);
  if (STORE == STORE_ELASTIC) end_elastic_contacts(remote);
}

/* ---------------------------------------------------------------------- */

void PairSPG::allocate()
{
  allocated = 1;
  const int np1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
}

/* ----------------------------------------------------------------------
   pair_style spg power <n> | piecewise  [ehd yes|no] [mu <value>]
                                         [estar <value>] [eta <value>]
------------------------------------------------------------------------- */

void PairSPG::settings(int narg, char **arg)
{
  if (narg < 1)
    error->all(FLERR, "Illegal pair_style spg command: expected a law, 'power <n>' or 'piecewise'");

  int iarg = 0;
  const std::string lawname = arg[iarg++];
  if (lawname == "power") {
    if (narg < 2) error->all(FLERR, "Pair spg: law 'power' needs an exponent n");
    nexp = utils::numeric(FLERR, arg[iarg++], false, lmp);
    if (nexp <= 1.0)
      error->all(FLERR, "Pair spg: power-law exponent n must be > 1, got n = {}", nexp);
    if (nexp == 1.5) law = SPG::HERTZ;
    else if (nexp == 3.0) law = SPG::CUBIC;
    else if (nexp == 5.0) law = SPG::QUINTIC;
    else law = SPG::POWER;
  } else if (lawname == "piecewise") {
    law = SPG::PIECEWISE;
    nexp = 1.5;
  } else {
    error->all(FLERR, "Pair spg: unknown law '{}': expected 'power <n>' or 'piecewise'", lawname);
  }

  ehd = 0;
  mu = 0.0;
  estar = 1.0;
  eta = 1.0;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Pair spg: keyword '{}' needs a value", key);
    if (key == "ehd") {
      ehd = utils::logical(FLERR, arg[iarg + 1], false, lmp);
    } else if (key == "mu") {
      mu = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (mu < 0.0) error->all(FLERR, "Pair spg: friction coefficient mu must be >= 0, got mu = {}", mu);
    } else if (key == "estar") {
      estar = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (estar <= 0.0) error->all(FLERR, "Pair spg: contact modulus estar must be > 0, got {}", estar);
    } else if (key == "eta") {
      eta = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (eta <= 0.0) error->all(FLERR, "Pair spg: solvent viscosity eta must be > 0, got {}", eta);
    } else {
      error->all(FLERR, "Pair spg: unknown keyword '{}': expected ehd, mu, estar or eta", key);
    }
    iarg += 2;
  }
}

/* ----------------------------------------------------------------------
   pair_coeff * *: the law is global, there are no per-type coefficients
------------------------------------------------------------------------- */

void PairSPG::coeff(int narg, char **arg)
{
  if (narg != 2) error->all(FLERR, "Pair spg: pair_coeff takes only the two type ranges, e.g. '* *'");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Pair spg: pair_coeff {} {} matches no type pair", arg[0], arg[1]);
}

/* ---------------------------------------------------------------------- */

void PairSPG::init_style()
{
  if (!atom->radius_flag)
    error->all(FLERR, "Pair spg requires per-atom radii: use atom_style sphere");
  if (velocity_dependent() && comm->ghost_velocity == 0)
    error->all(FLERR, "Pair spg with near-field drag (ehd or mu) needs ghost velocities: use comm_modify vel yes");

  // with non-central near-field forces the virial is tallied pair by pair in docs/model.md's
  // index order (see eval()); sum_i x_i f_i would store the transpose of the off-diagonals
  no_virial_fdotr_compute = velocity_dependent();

  // neighbors within the sum of the radii (plus skin)
  neighbor->add_request(this, NeighConst::REQ_SIZE);

  double maxlocal = 0.0;
  for (int i = 0; i < atom->nlocal; i++) maxlocal = MAX(maxlocal, atom->radius[i]);
  MPI_Allreduce(&maxlocal, &maxrad, 1, MPI_DOUBLE, MPI_MAX, world);
  if (maxrad <= 0.0) error->all(FLERR, "Pair spg: all particle radii are zero");
}

/* ---------------------------------------------------------------------- */

double PairSPG::init_one(int i, int j)
{
  if (setflag[i][j] == 0) setflag[i][j] = setflag[j][i] = 1;
  return 2.0 * maxrad;
}

/* ----------------------------------------------------------------------
   central elastic part only (the near-field drag needs velocities)
------------------------------------------------------------------------- */

double PairSPG::single(int i, int j, int /*itype*/, int /*jtype*/, double rsq,
                       double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  const double radsum = atom->radius[i] + atom->radius[j];
  fforce = 0.0;
  if (rsq >= radsum * radsum) return 0.0;

  const SPG::Contact c = SPG::contact(rsq, atom->radius[i], atom->radius[j]);
  const double pref = 4.0 / 3.0 * estar;
  return SPG::with_law(law, [&](auto L) {
    constexpr int LAW = decltype(L)::value;
    fforce = pref * c.rc * c.rc * SPG::phi<LAW>(c.eps, nexp) / c.r;
    return pref * c.rc * c.rc * c.rc * SPG::psi<LAW>(c.eps, nexp);
  });
}

/* ---------------------------------------------------------------------- */

void *PairSPG::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "nexp") == 0) return (void *) &nexp;
  if (strcmp(str, "mu") == 0) return (void *) &mu;
  if (strcmp(str, "estar") == 0) return (void *) &estar;
  if (strcmp(str, "eta") == 0) return (void *) &eta;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

void PairSPG::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fwrite(&setflag[i][j], sizeof(int), 1, fp);
}

void PairSPG::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
    }
}

void PairSPG::write_restart_settings(FILE *fp)
{
  fwrite(&law, sizeof(int), 1, fp);
  fwrite(&nexp, sizeof(double), 1, fp);
  fwrite(&ehd, sizeof(int), 1, fp);
  fwrite(&mu, sizeof(double), 1, fp);
  fwrite(&estar, sizeof(double), 1, fp);
  fwrite(&eta, sizeof(double), 1, fp);
}

void PairSPG::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &law, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &nexp, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &ehd, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &mu, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &estar, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &eta, sizeof(double), 1, fp, nullptr, error);
  }
  MPI_Bcast(&law, 1, MPI_INT, 0, world);
  MPI_Bcast(&nexp, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&ehd, 1, MPI_INT, 0, world);
  MPI_Bcast(&mu, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&estar, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&eta, 1, MPI_DOUBLE, 0, world);
}

/* ----------------------------------------------------------------------
   no per-type coefficients: the data file lists the types only
------------------------------------------------------------------------- */

void PairSPG::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++) fprintf(fp, "%d\n", i);
}

void PairSPG::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fprintf(fp, "%d %d\n", i, j);
}

/* ---------------------------------------------------------------------- */

double PairSPG::memory_usage()
{
  return Pair::memory_usage() +
      (double) (nmax_stiff + 6 * nmax_lz + 6 * nmax_kblock + 12 * nmax_eblock) * sizeof(double) +
      (double) maxkc * sizeof(NormalContact) + (double) maxec * sizeof(ElasticContact);
}
