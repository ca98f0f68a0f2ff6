/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   compute spg/elastic: the zero-temperature linear elasticity of a packing
   under pair_style spg, from the full elastic Hessian H (the elastic law
   with its tangential pre-stress term; no near-field drag):

     affine constants   C^aff_ab = (1/V) d^2 U / d eps_a d eps_b
                                 = (1/V) sum_contacts (E_a d)^T B (E_b d)
     force response     Xi_a = -d f / d eps_a = sum_j B_ij E_a d_ij
     relaxed constants  C_ab = C^aff_ab - (1/V) Xi_a^T H^+ Xi_b
     lowest eigenvalue  lambda_min of H, translations and rattlers left out

   for the six homogeneous deformations x -> (I + eps_a E_a) x at fixed
   fractional coordinates, E_a = e_i e_j^T with (i, j) = xx, yy, zz, yz,
   xz, xy (Voigt order; the shears are LAMMPS's tilts, simple shears), d
   the contact separations (periodic images included) and B the contact
   block (df/dh) n n^T - (f/r) (I - n n^T) = d^2 U_pair / dd dd: the
   deformation moves d linearly, d -> (I + eps E) d, so these are exact
   second derivatives of the energy, pre-stress included (docs/plugin.md,
   "compute spg/elastic", gives the component form and the conventions).

   Rattlers, atoms with fewer than 'rattlers' contacts among the other
   atoms (removed recursively), and atoms without contacts are held at
   their affine positions: their rows and columns of H are left out. The
   three uniform translations of the other atoms are projected out. The
   six systems H u = Xi are solved by preconditioned MINRES, which copes
   with an indefinite H (an unstable packing), with the inverses of the
   positive definite blocks sum_j |B_ij| as preconditioner; lambda_min by
   LOBPCG with the same preconditioner, from a start vector set by the atom
   IDs. Every decision is on globally reduced values, so all processors
   take the same number of iterations, and the results on any number of
   processors agree to round-off.
------------------------------------------------------------------------- */

#include "compute_spg_elastic.h"

#include "pair_spg.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "update.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

using namespace LAMMPS_NS;

// layout of the global vector (0-based; c_ID[k + 1] in input scripts), docs/plugin.md
enum {
  V_RELAXED = 0,       // 36: relaxed C_ab, row-major 6x6, Voigt order
  V_AFFINE = 36,       // 36: affine C^aff_ab
  V_LAMBDA = 72,       // lambda_min
  V_ERESID = 73,       // |H y - lambda_min y| of its unit eigenvector y
  V_ETOL = 74,         // the tolerance of that residual, eigentol x kmedian
  V_KMEDIAN = 75,      // median over the relaxing atoms of tr(H_ii) / 3
  V_EITER = 76,        // LOBPCG iterations
  V_SITER = 77,        // MINRES iterations, summed over the six solves
  V_SRESID = 78,       // largest |Xi - H u| / |Xi| of the six solves
  V_STRESS = 79,       // 6: elastic stress sigma = -P, Voigt order
  V_RATTLERS = 85,     // atoms held fixed (rattlers and atoms without contacts)
  V_CONTACTS = 86,     // contacts
  V_VOLUME = 87,       // box volume
  NVECTOR = 88
};
// columns of the per-atom array
enum {
  A_EIGEN = 0,         // 3: eigenvector of lambda_min (unit norm over all atoms)
  A_XI = 3,            // 18: Xi_a, 3 columns per mode
  A_NONAFFINE = 21,    // 18: non-affine displacement per unit strain, -H^+ Xi_a
  A_PRODUCT = 39,      // 3: H w for the vector w of keyword 'product'
  A_FREE = 42,         // 1 for an atom that relaxes, 0 for one held fixed
  NPERATOM = 43
};

// the deformation modes E_a = e_i e_j^T, Voigt order xx yy zz yz xz xy
static constexpr int VI[6] = {0, 1, 2, 1, 0, 0};
static constexpr int VJ[6] = {0, 1, 2, 2, 2, 1};

static inline uint64_t mix64(uint64_t z)
{
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static inline uint64_t bits(double x)
{
  uint64_t u;
  std::memcpy(&u, &x, sizeof(u));
  return u;
}

/* ----------------------------------------------------------------------
   eigenvalues d and eigenvectors (columns of v) of the symmetric n x n
   matrix a (n <= 3) by cyclic Jacobi rotations; a is overwritten
------------------------------------------------------------------------- */

static void jacobi_eigen(int n, double a[3][3], double v[3][3], double d[3])
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) v[p][q] = p == q ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 100; sweep++) {
    double off = 0.0, diag = 0.0;
    for (int p = 0; p < n; p++) {
      diag += a[p][p] * a[p][p];
      for (int q = p + 1; q < n; q++) off += a[p][q] * a[p][q];
    }
    if (off <= 1e-32 * diag || off == 0.0) break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        if (a[p][q] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t =
            (theta >= 0.0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; k++) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < n; k++) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int p = 0; p < n; p++) d[p] = a[p][p];
}

/* ----------------------------------------------------------------------
   compute ID all spg/elastic [tolerance t] [eigentol t] [maxiter n]
                              [eigen yes|no] [rattlers n] [product v_x v_y v_z]
------------------------------------------------------------------------- */

ComputeSPGElastic::ComputeSPGElastic(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), pair(nullptr), tolerance(1e-10), eigentol(1e-8), maxiter(100000),
    eigen(1), min_contacts(4), calc_done(0), calc_stamp(0), nmax_work(0), free_flag(nullptr),
    count(nullptr), pinv(nullptr), xi(nullptr), sol(nullptr), evec(nullptr), work(nullptr),
    nfree(0), volume(0.0), lambda_min(0.0), eigen_residual(0.0), eigen_abs_tol(0.0),
    kmedian(0.0), eigen_iterations(0), solver_iterations(0), solver_residual(0.0),
    ncontacts(0.0)
{
  if (igroup != 0)
    error->all(FLERR,
               "Compute spg/elastic: the group must be 'all' (the Hessian of every atom), got '{}'",
               arg[1]);
  vector_flag = 1;
  size_vector = NVECTOR;
  extvector = -1;
  extlist = new int[NVECTOR];
  for (int k = 0; k < NVECTOR; k++) extlist[k] = 0;
  extlist[V_RATTLERS] = extlist[V_CONTACTS] = 1;
  peratom_flag = 1;
  size_peratom_cols = NPERATOM;
  for (int k = 0; k < 3; k++) {
    product_name[k] = nullptr;
    product_var[k] = -1;
  }

  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Compute spg/elastic: keyword '{}' needs a value", key);
    const char *val = arg[iarg + 1];
    if (key == "tolerance") {
      tolerance = utils::numeric(FLERR, val, false, lmp);
      if (!(tolerance > 0.0 && tolerance < 1.0))
        error->all(FLERR, "Compute spg/elastic: tolerance must be in (0, 1), got {}", tolerance);
    } else if (key == "eigentol") {
      eigentol = utils::numeric(FLERR, val, false, lmp);
      if (!(eigentol > 0.0 && eigentol < 1.0))
        error->all(FLERR, "Compute spg/elastic: eigentol must be in (0, 1), got {}", eigentol);
    } else if (key == "maxiter") {
      maxiter = utils::inumeric(FLERR, val, false, lmp);
      if (maxiter < 1)
        error->all(FLERR, "Compute spg/elastic: maxiter must be >= 1, got {}", maxiter);
    } else if (key == "eigen") {
      eigen = utils::logical(FLERR, val, false, lmp);
    } else if (key == "rattlers") {
      min_contacts = utils::inumeric(FLERR, val, false, lmp);
      if (min_contacts < 0)
        error->all(FLERR, "Compute spg/elastic: rattlers must be >= 0, got {}", min_contacts);
    } else if (key == "product") {
      if (iarg + 3 >= narg)
        error->all(FLERR, "Compute spg/elastic: keyword 'product' needs three atom-style "
                   "variables v_x v_y v_z");
      for (int k = 0; k < 3; k++) {
        const std::string name = arg[iarg + 1 + k];
        if (!utils::strmatch(name, "^v_"))
          error->all(FLERR,
                     "Compute spg/elastic: 'product' takes atom-style variables v_name, got '{}'",
                     name);
        delete[] product_name[k];
        product_name[k] = utils::strdup(name.substr(2));
      }
      iarg += 4;
      continue;
    } else {
      error->all(FLERR,
                 "Compute spg/elastic: unknown keyword '{}': expected tolerance, eigentol, maxiter, "
                 "eigen, rattlers or product", key);
    }
    iarg += 2;
  }

  vector = new double[NVECTOR];
  for (int k = 0; k < NVECTOR; k++) vector[k] = 0.0;
  for (int k = 0; k < 36; k++) caff[k] = crel[k] = 0.0;
  for (int k = 0; k < 6; k++) stress[k] = 0.0;
}

/* ---------------------------------------------------------------------- */

ComputeSPGElastic::~ComputeSPGElastic()
{
  delete[] vector;
  delete[] extlist;
  for (int k = 0; k < 3; k++) delete[] product_name[k];
  memory->destroy(free_flag);
  memory->destroy(count);
  memory->destroy(pinv);
  memory->destroy(xi);
  memory->destroy(sol);
  memory->destroy(evec);
  memory->destroy(work);
  memory->destroy(array_atom);
}

/* ---------------------------------------------------------------------- */

void ComputeSPGElastic::init()
{
  pair = dynamic_cast<PairSPG *>(force->pair_match("spg", 1));
  if (!pair) error->all(FLERR, "Compute spg/elastic requires pair_style spg");
  if (domain->dimension != 3) error->all(FLERR, "Compute spg/elastic requires a 3d system");
  if (!atom->map_style)
    error->all(FLERR, "Compute spg/elastic needs an atom map: use atom_modify map array or hash");
  for (int k = 0; k < 3; k++) {
    if (!product_name[k]) continue;
    product_var[k] = input->variable->find(product_name[k]);
    if (product_var[k] < 0)
      error->all(FLERR, "Compute spg/elastic: variable '{}' of keyword product does not exist",
                 product_name[k]);
    if (!input->variable->atomstyle(product_var[k]))
      error->all(FLERR, "Compute spg/elastic: variable '{}' of keyword product is not atom-style",
                 product_name[k]);
  }
  calc_done = 0;
}

/* ----------------------------------------------------------------------
   the vector and the per-atom array come from one calculation per
   configuration; either one marks both as current
------------------------------------------------------------------------- */

void ComputeSPGElastic::compute_vector()
{
  invoked_vector = update->ntimestep;
  calculate();
  product();
  invoked_peratom = update->ntimestep;
}

void ComputeSPGElastic::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  calculate();
  product();
  invoked_vector = update->ntimestep;
}

/* ----------------------------------------------------------------------
   hash of this processor's atoms (order, IDs, positions), box and step
------------------------------------------------------------------------- */

uint64_t ComputeSPGElastic::local_stamp()
{
  const int nlocal = atom->nlocal;
  const double *x = atom->x[0];
  uint64_t h = mix64((uint64_t) nlocal ^ mix64((uint64_t) update->ntimestep));
  for (int i = 0; i < nlocal; i++) {
    h = mix64(h ^ (uint64_t) atom->tag[i]);
    for (int k = 0; k < 3; k++) h = mix64(h ^ bits(x[3 * i + k]));
  }
  for (int k = 0; k < 3; k++) h = mix64(h ^ bits(domain->boxlo[k]));
  for (int k = 0; k < 6; k++) h = mix64(h ^ bits(domain->h[k]));
  return h;
}

/* ---------------------------------------------------------------------- */

void ComputeSPGElastic::grow_work()
{
  if (atom->nmax <= nmax_work) return;
  nmax_work = atom->nmax;
  memory->destroy(free_flag);
  memory->destroy(count);
  memory->destroy(pinv);
  memory->destroy(xi);
  memory->destroy(sol);
  memory->destroy(evec);
  memory->destroy(work);
  memory->destroy(array_atom);
  memory->create(free_flag, 3 * nmax_work, "spg/elastic:free");
  memory->create(count, 3 * nmax_work, "spg/elastic:count");
  memory->create(pinv, 6 * nmax_work, "spg/elastic:pinv");
  memory->create(xi, 18 * nmax_work, "spg/elastic:xi");
  memory->create(sol, 18 * nmax_work, "spg/elastic:sol");
  memory->create(evec, 3 * nmax_work, "spg/elastic:evec");
  memory->create(work, NWORK * 3 * nmax_work, "spg/elastic:work");
  memory->create(array_atom, nmax_work, NPERATOM, "spg/elastic:array_atom");
}

/* ----------------------------------------------------------------------
   dot products over all processors: one value, or n of them in one sum
------------------------------------------------------------------------- */

double ComputeSPGElastic::dot(const double *p, const double *q)
{
  const int n3 = 3 * atom->nlocal;
  double s0 = 0.0, s1 = 0.0;
  int k = 0;
  for (; k + 1 < n3; k += 2) {
    s0 += p[k] * q[k];
    s1 += p[k + 1] * q[k + 1];
  }
  for (; k < n3; k++) s0 += p[k] * q[k];
  double local = s0 + s1, all;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

void ComputeSPGElastic::dots(int n, const double *const *p, const double *const *q, double *out)
{
  const int n3 = 3 * atom->nlocal;
  double local[64];
  for (int m = 0; m < n; m++) {
    double s = 0.0;
    for (int k = 0; k < n3; k++) s += p[m][k] * q[m][k];
    local[m] = s;
  }
  MPI_Allreduce(local, out, n, MPI_DOUBLE, MPI_SUM, world);
}

/* ----------------------------------------------------------------------
   P v: the rows of atoms held fixed zeroed, the mean of the others removed
------------------------------------------------------------------------- */

void ComputeSPGElastic::project(double *v)
{
  const int nlocal = atom->nlocal;
  double local[3] = {0.0, 0.0, 0.0}, mean[3];
  for (int i = 0; i < nlocal; i++) {
    if (free_flag[3 * i] != 0.0) {
      for (int k = 0; k < 3; k++) local[k] += v[3 * i + k];
    } else {
      v[3 * i] = v[3 * i + 1] = v[3 * i + 2] = 0.0;
    }
  }
  MPI_Allreduce(local, mean, 3, MPI_DOUBLE, MPI_SUM, world);
  if (nfree == 0) return;
  for (int k = 0; k < 3; k++) mean[k] /= (double) nfree;
  for (int i = 0; i < nlocal; i++)
    if (free_flag[3 * i] != 0.0)
      for (int k = 0; k < 3; k++) v[3 * i + k] -= mean[k];
}

/* w = P H v, v in the projected space */

void ComputeSPGElastic::apply(const double *v, double *w)
{
  pair->elastic_hessian_times(v, w);
  project(w);
}

/* z = P T r: T the inverses of the blocks sum_j |B_ij| of the atoms that relax */

void ComputeSPGElastic::precondition(const double *r, double *z)
{
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    const double *w = pinv + 6 * i;
    const double x0 = r[3 * i], x1 = r[3 * i + 1], x2 = r[3 * i + 2];
    z[3 * i] = w[0] * x0 + w[5] * x1 + w[4] * x2;
    z[3 * i + 1] = w[5] * x0 + w[1] * x1 + w[3] * x2;
    z[3 * i + 2] = w[4] * x0 + w[3] * x1 + w[2] * x2;
  }
  project(z);
}

/* ----------------------------------------------------------------------
   rattlers: starting from the atoms with contacts, remove those with fewer
   than min_contacts contacts among the remaining ones until none is left
------------------------------------------------------------------------- */

void ComputeSPGElastic::find_rattlers()
{
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    const double *b = pair->elastic_abs_block(i);
    free_flag[3 * i] = (b[0] + b[1] + b[2] > 0.0) ? 1.0 : 0.0;
    free_flag[3 * i + 1] = free_flag[3 * i + 2] = 0.0;
  }
  while (min_contacts > 0) {
    pair->elastic_contact_counts(free_flag, count);
    int removed = 0, removed_all;
    for (int i = 0; i < nlocal; i++)
      if (free_flag[3 * i] != 0.0 && count[3 * i] < min_contacts) {
        free_flag[3 * i] = 0.0;
        removed++;
      }
    MPI_Allreduce(&removed, &removed_all, 1, MPI_INT, MPI_SUM, world);
    if (removed_all == 0) break;
  }
  bigint mine = 0;
  for (int i = 0; i < nlocal; i++)
    if (free_flag[3 * i] != 0.0) mine++;
  MPI_Allreduce(&mine, &nfree, 1, MPI_LMP_BIGINT, MPI_SUM, world);
}

/* ----------------------------------------------------------------------
   C^aff_ab = (1/V) sum (E_a d)^T B (E_b d), with E_a d = d_j e_i:
   d_ja d_jb (a d_ia d_ib - kt delta_ia,ib); sigma = -(1/V) sum kt d d^T.
   A pair seen from both sides (newton off, ghost j) counts half each time.
------------------------------------------------------------------------- */

void ComputeSPGElastic::affine_constants()
{
  double local[28], global[28];
  for (int m = 0; m < 28; m++) local[m] = 0.0;
  const PairSPG::ElasticContact *c = pair->elastic_contacts();
  const int n = pair->elastic_contact_count();
  for (int k = 0; k < n; k++) {
    const double w = c[k].j >= 0 ? 1.0 : 0.5;
    const double *d = c[k].del;
    const double a = c[k].a, kt = c[k].kt;
    int m = 0;
    for (int p = 0; p < 6; p++)
      for (int q = p; q < 6; q++) {
        const double b = a * d[VI[p]] * d[VI[q]] - (VI[p] == VI[q] ? kt : 0.0);
        local[m++] += w * d[VJ[p]] * d[VJ[q]] * b;
      }
    for (int p = 0; p < 6; p++) local[21 + p] -= w * kt * d[VI[p]] * d[VJ[p]];
    local[27] += w;
  }
  MPI_Allreduce(local, global, 28, MPI_DOUBLE, MPI_SUM, world);
  int m = 0;
  for (int p = 0; p < 6; p++)
    for (int q = p; q < 6; q++) {
      caff[6 * p + q] = caff[6 * q + p] = global[m] / volume;
      m++;
    }
  for (int p = 0; p < 6; p++) stress[p] = global[21 + p] / volume;
  ncontacts = global[27];
}

/* inverses of the positive definite blocks sum_j |B_ij| (symmetric 3x3, by cofactors) */

void ComputeSPGElastic::make_preconditioner()
{
  for (int i = 0; i < atom->nlocal; i++) {
    double *w = pinv + 6 * i;
    for (int m = 0; m < 6; m++) w[m] = 0.0;
    if (free_flag[3 * i] == 0.0) continue;
    const double *b = pair->elastic_abs_block(i);
    const double xx = b[0], yy = b[1], zz = b[2], yz = b[3], xz = b[4], xy = b[5];
    const double cxx = yy * zz - yz * yz, cyy = xx * zz - xz * xz, czz = xx * yy - xy * xy;
    const double cyz = xy * xz - xx * yz, cxz = xy * yz - yy * xz, cxy = xz * yz - zz * xy;
    const double det = xx * cxx + xy * cxy + xz * cxz;
    if (det > 1e-12 * (xx + yy + zz) * (xx + yy + zz) * (xx + yy + zz)) {
      const double dinv = 1.0 / det;
      w[0] = cxx * dinv;
      w[1] = cyy * dinv;
      w[2] = czz * dinv;
      w[3] = cyz * dinv;
      w[4] = cxz * dinv;
      w[5] = cxy * dinv;
    } else {    // (nearly) singular: the inverse of its mean diagonal
      w[0] = w[1] = w[2] = 3.0 / (xx + yy + zz);
    }
  }
}

/* median over the atoms that relax (all processors) of tr(H_ii) / 3 */

double ComputeSPGElastic::median_stiffness()
{
  std::vector<double> mine;
  for (int i = 0; i < atom->nlocal; i++)
    if (free_flag[3 * i] != 0.0) {
      const double *b = pair->elastic_block(i);
      mine.push_back((b[0] + b[1] + b[2]) / 3.0);
    }
  const int nmine = mine.size();
  std::vector<int> counts(comm->nprocs), displs(comm->nprocs, 0);
  MPI_Allgather(&nmine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  for (int p = 1; p < comm->nprocs; p++) displs[p] = displs[p - 1] + counts[p - 1];
  const int ntotal = displs[comm->nprocs - 1] + counts[comm->nprocs - 1];
  if (ntotal == 0) return 0.0;
  std::vector<double> all(ntotal);
  MPI_Allgatherv(mine.data(), nmine, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                 MPI_DOUBLE, world);
  std::sort(all.begin(), all.end());
  return ntotal % 2 ? all[ntotal / 2] : 0.5 * (all[ntotal / 2 - 1] + all[ntotal / 2]);
}

/* ----------------------------------------------------------------------
   preconditioned MINRES (Paige and Saunders) for P H P x = b, b in the
   projected space, from x = 0, until the residual in the norm of the
   preconditioner, |r|_T = (r^T T r)^1/2, is at most tolerance x |b|_T.
   Returns the iterations; relres is the true |b - H x| / |b|.
------------------------------------------------------------------------- */

int ComputeSPGElastic::minres(const double *b, double *x, double &relres)
{
  const int n3 = 3 * atom->nlocal;
  const int stride = 3 * nmax_work;
  double *r1 = work, *r2 = work + stride, *y = work + 2 * stride, *v = work + 3 * stride;
  double *w = work + 4 * stride, *w1 = work + 5 * stride, *w2 = work + 6 * stride;
  for (int k = 0; k < n3; k++) {
    x[k] = 0.0;
    r1[k] = r2[k] = b[k];
    w[k] = w2[k] = 0.0;
  }
  precondition(r1, y);
  double beta1 = dot(r1, y);
  if (!std::isfinite(beta1) || beta1 < 0.0)
    error->all(FLERR, "Compute spg/elastic: MINRES breakdown at iteration 0: b^T T b = {:.6g} "
               "(NaN or inf in the positions or forces, or a preconditioner that is not positive "
               "definite)", beta1);
  relres = 0.0;
  if (beta1 == 0.0) return 0;
  beta1 = std::sqrt(beta1);
  double beta = beta1, oldb = 0.0, dbar = 0.0, epsln = 0.0, phibar = beta1;
  double cs = -1.0, sn = 0.0;
  int it = 0;
  while (phibar > tolerance * beta1) {
    if (it == maxiter) {
      if (comm->me == 0)
        error->warning(FLERR, "Compute spg/elastic: MINRES did not converge in {} iterations: "
                       "residual {:.3g} of the right-hand side (tolerance {:.3g})",
                       maxiter, phibar / beta1, tolerance);
      break;
    }
    it++;
    const double s = 1.0 / beta;
    for (int k = 0; k < n3; k++) v[k] = s * y[k];
    apply(v, y);
    if (it >= 2) {
      const double f = beta / oldb;
      for (int k = 0; k < n3; k++) y[k] -= f * r1[k];
    }
    const double alfa = dot(v, y);
    const double f = alfa / beta;
    for (int k = 0; k < n3; k++) y[k] -= f * r2[k];
    double *tmp = r1;
    r1 = r2;
    r2 = y;
    y = tmp;
    precondition(r2, y);
    oldb = beta;
    const double beta2 = dot(r2, y);
    if (!std::isfinite(alfa) || !std::isfinite(beta2) || beta2 < 0.0)
      error->all(FLERR, "Compute spg/elastic: MINRES breakdown at iteration {}: v^T H v = {:.6g}, "
                 "r^T T r = {:.6g} (NaN or inf in the positions or forces, or a preconditioner "
                 "that is not positive definite)", it, alfa, beta2);
    beta = std::sqrt(beta2);
    const double oldeps = epsln;
    const double delta = cs * dbar + sn * alfa;
    const double gbar = sn * dbar - cs * alfa;
    epsln = sn * beta;
    dbar = -cs * beta;
    double gamma = std::sqrt(gbar * gbar + beta * beta);
    if (gamma == 0.0) gamma = std::numeric_limits<double>::min();
    cs = gbar / gamma;
    sn = beta / gamma;
    const double phi = cs * phibar;
    phibar = sn * phibar;
    const double denom = 1.0 / gamma;
    tmp = w1;
    w1 = w2;
    w2 = w;
    w = tmp;
    for (int k = 0; k < n3; k++) {
      w[k] = (v[k] - oldeps * w1[k] - delta * w2[k]) * denom;
      x[k] += phi * w[k];
    }
    if (beta == 0.0) break;    // invariant subspace: x is exact
  }
  // the true residual
  apply(x, r1);
  for (int k = 0; k < n3; k++) r1[k] = b[k] - r1[k];
  const double bb = dot(b, b);
  relres = bb > 0.0 ? std::sqrt(dot(r1, r1) / bb) : 0.0;
  return it;
}

/* ----------------------------------------------------------------------
   lowest eigenpair of P H P in the projected space by LOBPCG (one vector,
   Rayleigh-Ritz on the orthonormalized x, T r and the previous direction p)
   until |H x - theta x| <= eigen_abs_tol; x is returned with unit norm and
   the sign that makes it overlap positively with the start vector.
------------------------------------------------------------------------- */

int ComputeSPGElastic::lowest_eigenpair(double *x, double &theta, double &resid)
{
  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int stride = 3 * nmax_work;
  double *ax = work, *w = work + stride, *aw = work + 2 * stride, *p = work + 3 * stride;
  double *ap = work + 4 * stride, *start = work + 5 * stride;

  // start vector: a hash of (atom ID, component), uniform in [-1, 1), the same on any
  // number of processors
  const tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      const uint64_t z = mix64((uint64_t) (3 * (int64_t) tag[i] + k) ^ 0x5eedULL);
      start[3 * i + k] = 2.0 * ((double) (z >> 11) * 0x1.0p-53) - 1.0;
    }
  project(start);
  const double snorm = std::sqrt(dot(start, start));
  if (!(snorm > 0.0)) {    // nothing relaxes: no eigenvalue
    for (int k = 0; k < n3; k++) x[k] = 0.0;
    theta = std::numeric_limits<double>::quiet_NaN();
    resid = 0.0;
    return 0;
  }
  for (int k = 0; k < n3; k++) x[k] = start[k] / snorm;
  apply(x, ax);
  theta = dot(x, ax);

  int havep = 0, it = 0, fresh = 1;
  while (true) {
    for (int k = 0; k < n3; k++) w[k] = ax[k] - theta * x[k];
    resid = std::sqrt(dot(w, w));
    if (!std::isfinite(resid) || !std::isfinite(theta))
      error->all(FLERR, "Compute spg/elastic: LOBPCG breakdown at iteration {}: residual {:.6g}, "
                 "Rayleigh quotient {:.6g} (NaN or inf in the positions or forces)", it, resid, theta);
    if (resid <= eigen_abs_tol) {
      if (fresh) break;
      // H x from the recurrences may have drifted: check with a fresh product
      apply(x, ax);
      theta = dot(x, ax);
      fresh = 1;
      continue;
    }
    if (it == maxiter) {
      if (comm->me == 0)
        error->warning(FLERR, "Compute spg/elastic: the lowest eigenvalue did not converge in {} "
                       "iterations: residual {:.3g} of the median stiffness (eigentol {:.3g})",
                       maxiter, resid / (eigen_abs_tol / eigentol), eigentol);
      break;
    }
    it++;
    // w = T r, orthonormal to x and p (p first made orthonormal to x)
    precondition(w, aw);
    std::swap(w, aw);
    if (havep) {
      const double c = dot(x, p);
      for (int k = 0; k < n3; k++) {
        p[k] -= c * x[k];
        ap[k] -= c * ax[k];
      }
      const double np = std::sqrt(dot(p, p));
      if (np > 1e-12) {
        for (int k = 0; k < n3; k++) {
          p[k] /= np;
          ap[k] /= np;
        }
      } else {
        havep = 0;
      }
    }
    for (int pass = 0; pass < 2; pass++) {
      const double *pa[2] = {x, p}, *pb[2] = {w, w};
      double c[2] = {0.0, 0.0};
      dots(havep ? 2 : 1, pa, pb, c);
      for (int k = 0; k < n3; k++) w[k] -= c[0] * x[k] + c[1] * p[k];
    }
    const double nw = std::sqrt(dot(w, w));
    if (!(nw > 0.0)) break;    // T r within span(x, p): no further progress
    for (int k = 0; k < n3; k++) w[k] /= nw;
    apply(w, aw);
    // Rayleigh-Ritz on [x, w, p]
    const double *qa[6] = {x, x, w, x, w, p}, *qb[6] = {ax, aw, aw, ap, ap, ap};
    double g[6];
    dots(havep ? 6 : 3, qa, qb, g);
    const int n = havep ? 3 : 2;
    double a[3][3] = {{g[0], g[1], g[3]}, {g[1], g[2], g[4]}, {g[3], g[4], g[5]}};
    double vec[3][3], val[3];
    jacobi_eigen(n, a, vec, val);
    int lo = 0;
    for (int m = 1; m < n; m++)
      if (val[m] < val[lo]) lo = m;
    const double c0 = vec[0][lo], c1 = vec[1][lo], c2 = n == 3 ? vec[2][lo] : 0.0;
    for (int k = 0; k < n3; k++) {
      const double pn = c1 * w[k] + (havep ? c2 * p[k] : 0.0);
      const double apn = c1 * aw[k] + (havep ? c2 * ap[k] : 0.0);
      p[k] = pn;
      ap[k] = apn;
      x[k] = c0 * x[k] + pn;
      ax[k] = c0 * ax[k] + apn;
    }
    havep = 1;
    fresh = 0;
    const double nx = std::sqrt(dot(x, x));
    for (int k = 0; k < n3; k++) {
      x[k] /= nx;
      ax[k] /= nx;
    }
    if (it % 32 == 0) {
      apply(x, ax);
      fresh = 1;
    }
    theta = dot(x, ax);
  }
  // the reported pair from a fresh product
  if (!fresh) {
    apply(x, ax);
    theta = dot(x, ax);
    for (int k = 0; k < n3; k++) w[k] = ax[k] - theta * x[k];
    resid = std::sqrt(dot(w, w));
  }
  if (dot(x, start) < 0.0)
    for (int k = 0; k < n3; k++) x[k] = -x[k];
  return it;
}

/* ----------------------------------------------------------------------
   the whole calculation, once per configuration
------------------------------------------------------------------------- */

void ComputeSPGElastic::calculate()
{
  const uint64_t stamp = local_stamp();
  int stale = (!calc_done || stamp != calc_stamp) ? 1 : 0, any;
  MPI_Allreduce(&stale, &any, 1, MPI_INT, MPI_MAX, world);
  if (!any) return;

  grow_work();
  // ghosts at the owners' positions: after fix deform or fix spg/overdamped have moved the
  // atoms at the end of a step, the ghosts are those of the step's forces
  comm->forward_comm();
  pair->store_elastic_contacts();
  volume = domain->xprd * domain->yprd * domain->zprd;
  find_rattlers();
  affine_constants();
  make_preconditioner();
  kmedian = median_stiffness();
  eigen_abs_tol = eigentol * std::fabs(kmedian);

  const int nlocal = atom->nlocal;
  const int n3 = 3 * nlocal;
  const int stride = 3 * nmax_work;
  double *rhs = work + (NWORK - 1) * stride;

  // affine force responses and the six solves
  solver_iterations = 0;
  solver_residual = 0.0;
  for (int a = 0; a < 6; a++) {
    double dmat[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    dmat[3 * VI[a] + VJ[a]] = 1.0;
    pair->elastic_affine_times(dmat, xi + a * stride);
  }
  for (int a = 0; a < 6; a++) {
    double *u = sol + a * stride;
    if (nfree == 0) {
      for (int k = 0; k < n3; k++) u[k] = 0.0;
      continue;
    }
    for (int k = 0; k < n3; k++) rhs[k] = xi[a * stride + k];
    project(rhs);
    double relres;
    solver_iterations += minres(rhs, u, relres);
    solver_residual = std::max(solver_residual, relres);
  }
  // C_ab = C^aff_ab - (1/V) Xi_a . u_b, symmetrized
  const double *pa[36], *pb[36];
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++) {
      pa[6 * a + b] = xi + a * stride;
      pb[6 * a + b] = sol + b * stride;
    }
  double xu[36];
  dots(36, pa, pb, xu);
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++)
      crel[6 * a + b] = caff[6 * a + b] - 0.5 * (xu[6 * a + b] + xu[6 * b + a]) / volume;

  // the lowest eigenpair
  eigen_iterations = 0;
  lambda_min = eigen_residual = std::numeric_limits<double>::quiet_NaN();
  if (eigen) {
    eigen_iterations = lowest_eigenpair(evec, lambda_min, eigen_residual);
  } else {
    for (int k = 0; k < n3; k++) evec[k] = 0.0;
  }

  for (int m = 0; m < 36; m++) {
    vector[V_RELAXED + m] = crel[m];
    vector[V_AFFINE + m] = caff[m];
  }
  vector[V_LAMBDA] = lambda_min;
  vector[V_ERESID] = eigen_residual;
  vector[V_ETOL] = eigen_abs_tol;
  vector[V_KMEDIAN] = kmedian;
  vector[V_EITER] = eigen_iterations;
  vector[V_SITER] = solver_iterations;
  vector[V_SRESID] = solver_residual;
  for (int m = 0; m < 6; m++) vector[V_STRESS + m] = stress[m];
  vector[V_RATTLERS] = (double) (atom->natoms - nfree);
  vector[V_CONTACTS] = ncontacts;
  vector[V_VOLUME] = volume;

  for (int i = 0; i < nlocal; i++) {
    double *row = array_atom[i];
    for (int k = 0; k < 3; k++) row[A_EIGEN + k] = evec[3 * i + k];
    for (int a = 0; a < 6; a++)
      for (int k = 0; k < 3; k++) {
        row[A_XI + 3 * a + k] = xi[a * stride + 3 * i + k];
        row[A_NONAFFINE + 3 * a + k] = -sol[a * stride + 3 * i + k];
      }
    for (int k = 0; k < 3; k++) row[A_PRODUCT + k] = 0.0;
    row[A_FREE] = free_flag[3 * i];
  }
  calc_stamp = stamp;
  calc_done = 1;
}

/* ----------------------------------------------------------------------
   keyword product: H w, w from three atom-style variables (every call)
------------------------------------------------------------------------- */

void ComputeSPGElastic::product()
{
  if (!product_name[0]) return;
  const int nlocal = atom->nlocal;
  const int stride = 3 * nmax_work;
  double *w = work, *hw = work + stride, *tmp = work + 2 * stride;
  for (int k = 0; k < 3; k++) {
    input->variable->compute_atom(product_var[k], igroup, tmp, 1, 0);
    for (int i = 0; i < nlocal; i++) w[3 * i + k] = tmp[i];
  }
  pair->elastic_hessian_times(w, hw);
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) array_atom[i][A_PRODUCT + k] = hw[3 * i + k];
}

/* ---------------------------------------------------------------------- */

double ComputeSPGElastic::memory_usage()
{
  return (double) nmax_work * (3 + 3 + 6 + 18 + 18 + 3 + 3 * NWORK + NPERATOM) * sizeof(double);
}
