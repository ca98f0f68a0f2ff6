/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   pair_style spg: the stiffness of the contacts, which bounds the stable
   time step of fix spg/overdamped (its f_ID and the checks of in.shear):
   the Gershgorin bound, the product with the elastic Hessian and the
   Lanczos estimate of its largest eigenvalue; the normal stiffness K
   that its linearly implicit step solves with; and the full elastic Hessian
   H with the affine force response of compute spg/elastic. With the
   communication of ghost values they need (the force loop itself needs none).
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
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

using namespace LAMMPS_NS;

// what pack/unpack_*_comm() move: stiffness sums (reverse, 1 value), Lanczos or
// implicit-step vectors lz_v / lz_w (3 values), diagonal blocks of K (reverse, 6 values),
// diagonal and absolute blocks of H (reverse, 12 values)
enum { COMM_STIFF = 0, COMM_VEC = 1, COMM_BLOCK = 2, COMM_EBLOCK = 3 };

/* ----------------------------------------------------------------------
   Gershgorin bound of the elastic Hessian: each contact block has norm
   max(df/dh, f/r); the largest eigenvalue is at most 2 max_i sum_j of it.
------------------------------------------------------------------------- */

double PairSPG::max_stiffness_sum()
{
  if (!list) error->all(FLERR, "Pair spg: stiffness requested before the neighbor list exists");
  SPG::with_law(law, [&](auto L) { stiffness_sum_law<decltype(L)::value>(false); });
  double kmax = 0.0;
  for (int i = 0; i < atom->nlocal; i++) kmax = stiff[i] > kmax ? stiff[i] : kmax;
  double kmax_all;
  MPI_Allreduce(&kmax, &kmax_all, 1, MPI_DOUBLE, MPI_MAX, world);
  return kmax_all;
}

/* ----------------------------------------------------------------------
   mean over the atoms with contacts of sum_j df/dh (tr K_ii), from the
   current positions; the contacts stored for the implicit step are kept
------------------------------------------------------------------------- */

double PairSPG::mean_normal_stiffness()
{
  if (!list) error->all(FLERR, "Pair spg: stiffness requested before the neighbor list exists");
  SPG::with_law(law, [&](auto L) { stiffness_sum_law<decltype(L)::value>(true); });
  double local[2] = {0.0, 0.0};
  for (int i = 0; i < atom->nlocal; i++)
    if (stiff[i] > 0.0) {
      local[0] += stiff[i];
      local[1] += 1.0;
    }
  double global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_SUM, world);
  return global[1] > 0.0 ? global[0] / global[1] : 0.0;
}

/* ----------------------------------------------------------------------
   f(i, j, del, contact) for every overlapping pair of the neighbor list,
   del = x_i - x_j: the pair loop of the stiffness sum and the Hessian product
------------------------------------------------------------------------- */

template <class F> void PairSPG::each_contact(F &&f)
{
  const double *const x = atom->x[0];
  const double *const radius = atom->radius;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double del[3] = {x[3 * i + 0] - x[3 * j + 0], x[3 * i + 1] - x[3 * j + 1],
                             x[3 * i + 2] - x[3 * j + 2]};
      const double rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum) continue;
      f(i, j, del, SPG::contact(rsq, radius[i], radius[j]));
    }
  }
}

/* per-atom sums in stiff[] (owned atoms) of max(df/dh, f/r), or of df/dh alone */
template <int LAW> void PairSPG::stiffness_sum_law(bool normal_only)
{
  const int nall = atom->nlocal + atom->nghost;
  if (nall > nmax_stiff) {
    memory->destroy(stiff);
    nmax_stiff = atom->nmax;
    memory->create(stiff, nmax_stiff, "pair:stiff");
  }
  for (int i = 0; i < nall; i++) stiff[i] = 0.0;

  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  const double pref = 4.0 / 3.0 * estar;
  each_contact([&](int i, int j, const double *, const SPG::Contact &c) {
    const double knormal = pref * c.rc * SPG::dphi<LAW>(c.eps, nexp);
    const double ktangent =
        normal_only ? 0.0 : pref * c.rc * c.rc * SPG::phi<LAW>(c.eps, nexp) / c.r;
    const double k = knormal > ktangent ? knormal : ktangent;
    stiff[i] += k;
    if (newton || j < nlocal) stiff[j] += k;
  });
  comm_mode = COMM_STIFF;
  if (newton) comm->reverse_comm(this, 1);
}

/* ----------------------------------------------------------------------
   w = H v over owned and ghost atoms, ghosts' v from their owners, ghosts'
   contributions summed into their owners. Contact block
   K = (df/dh) n n^T - (f/r) (I - n n^T): w_i += K (v_i - v_j), w_j -= K (v_i - v_j)
------------------------------------------------------------------------- */

void PairSPG::hessian_apply(const double *vin, double *wout)
{
  SPG::with_law(law, [&](auto L) { hessian_times<decltype(L)::value>(vin, wout); });
}

template <int LAW> void PairSPG::hessian_times(const double *vin, double *w)
{
  comm_mode = COMM_VEC;
  comm->forward_comm(this, 3);    // vin is lz_v: ghosts get their owners' values

  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  for (int i = 0; i < 3 * nall; i++) w[i] = 0.0;
  const int newton = force->newton_pair;
  const double pref = 4.0 / 3.0 * estar;
  each_contact([&](int i, int j, const double *del, const SPG::Contact &c) {
    const double kn = pref * c.rc * SPG::dphi<LAW>(c.eps, nexp);
    const double kt = pref * c.rc * c.rc * SPG::phi<LAW>(c.eps, nexp) / c.r;
    const double nx = del[0] / c.r, ny = del[1] / c.r, nz = del[2] / c.r;
    const double dx = vin[3 * i + 0] - vin[3 * j + 0];
    const double dy = vin[3 * i + 1] - vin[3 * j + 1];
    const double dz = vin[3 * i + 2] - vin[3 * j + 2];
    const double cn = (kn + kt) * (nx * dx + ny * dy + nz * dz);
    const double kx = cn * nx - kt * dx, ky = cn * ny - kt * dy, kz = cn * nz - kt * dz;
    w[3 * i + 0] += kx;
    w[3 * i + 1] += ky;
    w[3 * i + 2] += kz;
    if (newton || j < nlocal) {
      w[3 * j + 0] -= kx;
      w[3 * j + 1] -= ky;
      w[3 * j + 2] -= kz;
    }
  });
  if (newton) comm->reverse_comm(this, 3);
}

/* ----------------------------------------------------------------------
   lz_v, lz_w: 3 values per owned and ghost atom (Lanczos, K products)
------------------------------------------------------------------------- */

void PairSPG::grow_vectors()
{
  if (atom->nmax <= nmax_lz) return;
  memory->destroy(lz_v);
  memory->destroy(lz_w);
  nmax_lz = atom->nmax;
  memory->create(lz_v, 3 * nmax_lz, "pair:lz_v");
  memory->create(lz_w, 3 * nmax_lz, "pair:lz_w");
}

/* ----------------------------------------------------------------------
   the contacts of the normal stiffness K: per contact del and k = (df/dh) /
   r^2 (K's off-diagonal block is -k del del^T), per atom the block
   sum_j k del del^T, stored by compute() after request_contacts().
------------------------------------------------------------------------- */

void PairSPG::begin_contacts()
{
  if (!atom->map_style)
    error->all(FLERR, "Pair spg: the implicit step needs an atom map (atom_modify map array or hash)");
  const int nall = atom->nlocal + atom->nghost;
  if (nall > nmax_kblock) {
    memory->destroy(kblock);
    nmax_kblock = atom->nmax;
    memory->create(kblock, 6 * nmax_kblock, "pair:kblock");
  }
  for (int i = 0; i < 6 * nall; i++) kblock[i] = 0.0;
  // room for every pair of the list, so that eval() stores without checks
  bigint npairs = 0;
  for (int ii = 0; ii < list->inum; ii++) npairs += list->numneigh[list->ilist[ii]];
  if (npairs > maxkc) {
    if (npairs > MAXSMALLINT)
      error->one(FLERR, "Pair spg: too many neighbor pairs for the implicit step's contacts");
    maxkc = static_cast<int>(npairs);
    kc = static_cast<NormalContact *>(
        memory->srealloc(kc, (bigint) maxkc * sizeof(NormalContact), "pair:kc"));
  }
  nkc = 0;
  update_ghost_targets();
}

/* per ghost: its owner if that is a local atom, else itself */

void PairSPG::update_ghost_targets()
{
  // ghosts change only when the lists are rebuilt (atom->map is valid then)
  if (ghost_target_build != neighbor->lastcall) {
    const int nlocal = atom->nlocal;
    ghost_target.resize(atom->nghost);
    for (int g = 0; g < atom->nghost; g++) {
      const int owner = atom->map(atom->tag[nlocal + g]);
      ghost_target[g] = (owner >= 0 && owner < nlocal) ? owner : nlocal + g;
    }
    ghost_target_build = neighbor->lastcall;
  }
}

void PairSPG::end_contacts(int remote)
{
  MPI_Allreduce(&remote, &kc_remote, 1, MPI_INT, MPI_MAX, world);
  comm_mode = COMM_BLOCK;
  if (force->newton_pair && kc_remote) comm->reverse_comm(this, 6);
  grow_vectors();
  kc_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   w_i += c del (del . u_ij), w_j -= the same, for every contact: u_ij is
   v_i - v_j (v sent to the ghosts first) or D del; ghosts' contributions
   are summed into their owners
------------------------------------------------------------------------- */

template <class U> void PairSPG::each_normal_block(U &&relative, double *w)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  // without ghosts of other processors the result goes straight into w
  double *const out = kc_remote ? lz_w : w;
  const int nw = kc_remote ? nall : nlocal;
  for (int i = 0; i < 3 * nw; i++) out[i] = 0.0;
  // the force loop stores the contacts of each atom i together: its sum stays in registers
  int icur = nkc > 0 ? kc[0].i : 0;
  double wi[3] = {0.0, 0.0, 0.0};
  for (int n = 0; n < nkc; n++) {
    const NormalContact &c = kc[n];
    const int i = c.i;
    if (i != icur) {
      for (int k = 0; k < 3; k++) out[3 * icur + k] += wi[k];
      wi[0] = wi[1] = wi[2] = 0.0;
      icur = i;
    }
    const bool to_j = c.j >= 0;
    const int j = to_j ? c.j : ~c.j;
    const double *d = c.del;
    double u[3];
    relative(i, j, d, u);
    const double s = c.k * (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]);
    const double sd[3] = {s * d[0], s * d[1], s * d[2]};
    for (int k = 0; k < 3; k++) wi[k] += sd[k];
    if (to_j)
      for (int k = 0; k < 3; k++) out[3 * j + k] -= sd[k];
  }
  if (nkc > 0)
    for (int k = 0; k < 3; k++) out[3 * icur + k] += wi[k];
  if (!kc_remote) return;
  comm_mode = COMM_VEC;
  if (force->newton_pair) comm->reverse_comm(this, 3);
  for (int i = 0; i < 3 * nlocal; i++) w[i] = lz_w[i];
}

const double *PairSPG::with_ghost_values(const double *v, int remote)
{
  // ghosts of other processors get their owners' values (the others are mapped to them)
  if (!remote) return v;
  for (int i = 0; i < 3 * atom->nlocal; i++) lz_v[i] = v[i];
  comm_mode = COMM_VEC;
  comm->forward_comm(this, 3);
  return lz_v;
}

void PairSPG::normal_stiffness_times(const double *v, double *w)
{
  const double *vv = with_ghost_values(v, kc_remote);
  each_normal_block(
      [vv](int i, int j, const double *, double *u) {
        for (int k = 0; k < 3; k++) u[k] = vv[3 * i + k] - vv[3 * j + k];
      },
      w);
}

void PairSPG::normal_stiffness_affine(const double *v, double a, const double *dmat, double *w)
{
  if (!v) {    // K D del alone
    each_normal_block(
        [dmat](int, int, const double *del, double *u) {
          for (int k = 0; k < 3; k++)
            u[k] = dmat[3 * k + 0] * del[0] + dmat[3 * k + 1] * del[1] + dmat[3 * k + 2] * del[2];
        },
        w);
    return;
  }
  const double *vv = with_ghost_values(v, kc_remote);
  each_normal_block(
      [vv, a, dmat](int i, int j, const double *del, double *u) {
        for (int k = 0; k < 3; k++)
          u[k] = a * (vv[3 * i + k] - vv[3 * j + k]) + dmat[3 * k + 0] * del[0] +
              dmat[3 * k + 1] * del[1] + dmat[3 * k + 2] * del[2];
      },
      w);
}

/* ----------------------------------------------------------------------
   the contacts of the full elastic Hessian H at the current positions: per
   contact del, a = (df/dh + f/r) / r^2 and kt = f/r (B = a del del^T - kt I),
   per atom the block H_ii = sum_j B_ij and the positive definite sum_j |B_ij|,
   |B| = (df/dh) n n^T + (f/r) (I - n n^T) = (a - 2 kt / r^2) del del^T + kt I
------------------------------------------------------------------------- */

void PairSPG::store_elastic_contacts()
{
  if (!list)
    error->all(FLERR, "Pair spg: the elastic Hessian was requested before the neighbor list exists");
  begin_elastic_contacts();
  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  int remote = 0;
  SPG::with_law(law, [&](auto L) {
    constexpr int LAW = decltype(L)::value;
    each_contact([&](int i, int j, const double *del, const SPG::Contact &c) {
      add_elastic_contact<LAW>(i, j, del, c, nlocal, newton, remote);
    });
  });
  end_elastic_contacts(remote);
}

/* room for every pair of the list (add_elastic_contact() stores without checks), blocks zeroed */

void PairSPG::begin_elastic_contacts()
{
  if (!atom->map_style)
    error->all(FLERR, "Pair spg: the elastic Hessian needs an atom map (atom_modify map array or hash)");
  const int nall = atom->nlocal + atom->nghost;
  if (nall > nmax_eblock) {
    memory->destroy(eblock);
    nmax_eblock = atom->nmax;
    memory->create(eblock, 12 * nmax_eblock, "pair:eblock");
  }
  for (int i = 0; i < 12 * nall; i++) eblock[i] = 0.0;
  bigint npairs = 0;
  for (int ii = 0; ii < list->inum; ii++) npairs += list->numneigh[list->ilist[ii]];
  if (npairs > maxec) {
    if (npairs > MAXSMALLINT)
      error->one(FLERR, "Pair spg: too many neighbor pairs for the elastic Hessian's contacts");
    maxec = static_cast<int>(npairs);
    ec = static_cast<ElasticContact *>(
        memory->srealloc(ec, (bigint) maxec * sizeof(ElasticContact), "pair:ec"));
  }
  nec = 0;
  update_ghost_targets();
}

void PairSPG::end_elastic_contacts(int remote)
{
  MPI_Allreduce(&remote, &ec_remote, 1, MPI_INT, MPI_MAX, world);
  comm_mode = COMM_EBLOCK;
  if (force->newton_pair && ec_remote) comm->reverse_comm(this, 12);
  grow_vectors();
  ec_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   w_i += B u_ij, w_j -= B u_ij for every contact of H, u_ij given by
   relative(i, j, del, u); ghosts' contributions summed into their owners
------------------------------------------------------------------------- */

template <class U> void PairSPG::each_elastic_block(U &&relative, double *w)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  double *const out = ec_remote ? lz_w : w;
  const int nw = ec_remote ? nall : nlocal;
  for (int i = 0; i < 3 * nw; i++) out[i] = 0.0;
  // the contacts of each atom i are stored together: its sum stays in registers
  int icur = nec > 0 ? ec[0].i : 0;
  double wi[3] = {0.0, 0.0, 0.0};
  for (int n = 0; n < nec; n++) {
    const ElasticContact &c = ec[n];
    const int i = c.i;
    if (i != icur) {
      for (int k = 0; k < 3; k++) out[3 * icur + k] += wi[k];
      wi[0] = wi[1] = wi[2] = 0.0;
      icur = i;
    }
    const bool to_j = c.j >= 0;
    const int j = to_j ? c.j : ~c.j;
    const double *d = c.del;
    double u[3];
    relative(i, j, d, u);
    const double s = c.a * (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]);
    const double bu[3] = {s * d[0] - c.kt * u[0], s * d[1] - c.kt * u[1], s * d[2] - c.kt * u[2]};
    for (int k = 0; k < 3; k++) wi[k] += bu[k];
    if (to_j)
      for (int k = 0; k < 3; k++) out[3 * j + k] -= bu[k];
  }
  if (nec > 0)
    for (int k = 0; k < 3; k++) out[3 * icur + k] += wi[k];
  if (!ec_remote) return;
  comm_mode = COMM_VEC;
  if (force->newton_pair) comm->reverse_comm(this, 3);
  for (int i = 0; i < 3 * nlocal; i++) w[i] = lz_w[i];
}

void PairSPG::elastic_hessian_times(const double *v, double *w)
{
  const double *vv = with_ghost_values(v, ec_remote);
  each_elastic_block(
      [vv](int i, int j, const double *, double *u) {
        for (int k = 0; k < 3; k++) u[k] = vv[3 * i + k] - vv[3 * j + k];
      },
      w);
}

void PairSPG::elastic_affine_times(const double *dmat, double *w)
{
  each_elastic_block(
      [dmat](int, int, const double *del, double *u) {
        for (int k = 0; k < 3; k++)
          u[k] = dmat[3 * k + 0] * del[0] + dmat[3 * k + 1] * del[1] + dmat[3 * k + 2] * del[2];
      },
      w);
}

void PairSPG::elastic_contact_counts(const double *flag, double *w)
{
  const double *ff = with_ghost_values(flag, ec_remote);
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  double *const out = ec_remote ? lz_w : w;
  const int nw = ec_remote ? nall : nlocal;
  for (int i = 0; i < 3 * nw; i++) out[i] = 0.0;
  for (int n = 0; n < nec; n++) {
    const ElasticContact &c = ec[n];
    const bool to_j = c.j >= 0;
    const int j = to_j ? c.j : ~c.j;
    if (ff[3 * j] != 0.0) out[3 * c.i] += 1.0;
    if (to_j && ff[3 * c.i] != 0.0) out[3 * j] += 1.0;
  }
  if (!ec_remote) return;
  comm_mode = COMM_VEC;
  if (force->newton_pair) comm->reverse_comm(this, 3);
  for (int i = 0; i < 3 * nlocal; i++) w[i] = lz_w[i];
}

/* ----------------------------------------------------------------------
   largest eigenvalue of the symmetric tridiagonal matrix (alpha, beta) by
   Sturm bisection, and the last component of its unit eigenvector by
   inverse iteration (T - sigma I with sigma just above it is definite)
------------------------------------------------------------------------- */

static double tridiag_top(const std::vector<double> &a, const std::vector<double> &b,
                          double &slast)
{
  const int m = a.size();
  double lo = a[0], hi = a[0];
  for (int i = 0; i < m; i++) {
    const double off = (i > 0 ? std::fabs(b[i - 1]) : 0.0) + (i < m - 1 ? std::fabs(b[i]) : 0.0);
    lo = std::min(lo, a[i] - off);
    hi = std::max(hi, a[i] + off);
  }
  const double scale = std::max(std::fabs(lo), std::fabs(hi));
  auto below = [&](double xs) {    // number of eigenvalues < xs
    int count = 0;
    double d = 1.0;
    for (int i = 0; i < m; i++) {
      d = a[i] - xs - (i > 0 ? b[i - 1] * b[i - 1] / d : 0.0);
      if (d == 0.0) d = -1e-300;
      if (d < 0.0) count++;
    }
    return count;
  };
  double l = lo, h = hi;
  for (int it = 0; it < 200 && h - l > 1e-15 * scale; it++) {
    const double mid = 0.5 * (l + h);
    if (below(mid) == m) h = mid;
    else l = mid;
  }
  const double theta = h;

  // inverse iteration with (T - sigma I), negative definite: Thomas algorithm
  const double sigma = theta + 1e-10 * scale;
  std::vector<double> y(m, 1.0), c(m), dd(m);
  for (int sweep = 0; sweep < 3; sweep++) {
    // forward elimination
    dd[0] = a[0] - sigma;
    c[0] = y[0];
    for (int i = 1; i < m; i++) {
      const double l1 = b[i - 1] / dd[i - 1];
      dd[i] = a[i] - sigma - l1 * b[i - 1];
      c[i] = y[i] - l1 * c[i - 1];
    }
    y[m - 1] = c[m - 1] / dd[m - 1];
    for (int i = m - 2; i >= 0; i--) y[i] = (c[i] - b[i] * y[i + 1]) / dd[i];
    double norm = 0.0;
    for (int i = 0; i < m; i++) norm += y[i] * y[i];
    norm = std::sqrt(norm);
    for (int i = 0; i < m; i++) y[i] /= norm;
  }
  slast = std::fabs(y[m - 1]);
  return theta;
}

/* ----------------------------------------------------------------------
   Lanczos on the elastic Hessian from a start vector set by the atom IDs
   (the same on any number of processors). The top Ritz value theta never
   exceeds lambda_max; its residual |H y - theta y| = beta_m |s_m| bounds
   the distance to an eigenvalue, so theta + residual is an upper estimate
   of lambda_max once theta has converged to it (the residual is what keeps
   the estimate conservative while it has not). Capped by Gershgorin.
------------------------------------------------------------------------- */

double PairSPG::lambda_max_estimate(int niter)
{
  const double lam_gersh = 2.0 * max_stiffness_sum();
  if (lam_gersh <= 0.0) return 0.0;

  const int nlocal = atom->nlocal;
  grow_vectors();
  std::vector<double> prev(3 * nlocal, 0.0);

  auto dot = [&](const double *p, const double *q) {
    double sum = 0.0;
    for (int i = 0; i < 3 * nlocal; i++) sum += p[i] * q[i];
    double all;
    MPI_Allreduce(&sum, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  };

  // start vector: a hash of (atom ID, component), uniform in [-1, 1)
  const tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      uint64_t z = (uint64_t) (3 * (int64_t) tag[i] + k) + 0x9e3779b97f4a7c15ULL;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      z ^= z >> 31;
      lz_v[3 * i + k] = 2.0 * ((double) (z >> 11) * 0x1.0p-53) - 1.0;
    }
  double norm = std::sqrt(dot(lz_v, lz_v));
  for (int i = 0; i < 3 * nlocal; i++) lz_v[i] /= norm;

  std::vector<double> alpha, beta;
  double beta_prev = 0.0;
  for (int it = 0; it < niter; it++) {
    hessian_apply(lz_v, lz_w);
    const double a = dot(lz_w, lz_v);
    for (int i = 0; i < 3 * nlocal; i++) lz_w[i] -= a * lz_v[i] + beta_prev * prev[i];
    const double b = std::sqrt(dot(lz_w, lz_w));
    alpha.push_back(a);
    beta.push_back(b);
    if (!(b > 1e-14 * std::fabs(a))) break;    // invariant subspace: theta is exact
    for (int i = 0; i < 3 * nlocal; i++) {
      prev[i] = lz_v[i];
      lz_v[i] = lz_w[i] / b;
    }
    beta_prev = b;
  }

  double slast = 0.0;
  const double theta = tridiag_top(alpha, beta, slast);
  const double lam = theta + beta.back() * slast;
  return lam < lam_gersh ? lam : lam_gersh;
}

/* ---------------------------------------------------------------------- */

int PairSPG::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/, int * /*pbc*/)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    buf[m++] = lz_v[3 * j + 0];
    buf[m++] = lz_v[3 * j + 1];
    buf[m++] = lz_v[3 * j + 2];
  }
  return m;
}

void PairSPG::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    lz_v[3 * i + 0] = buf[m++];
    lz_v[3 * i + 1] = buf[m++];
    lz_v[3 * i + 2] = buf[m++];
  }
}

int PairSPG::pack_reverse_comm(int n, int first, double *buf)
{
  if (comm_mode == COMM_STIFF) {
    for (int i = 0; i < n; i++) buf[i] = stiff[first + i];
    return n;
  }
  if (comm_mode == COMM_BLOCK) {
    for (int i = 0; i < 6 * n; i++) buf[i] = kblock[6 * first + i];
    return 6 * n;
  }
  if (comm_mode == COMM_EBLOCK) {
    for (int i = 0; i < 12 * n; i++) buf[i] = eblock[12 * first + i];
    return 12 * n;
  }
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = lz_w[3 * i + 0];
    buf[m++] = lz_w[3 * i + 1];
    buf[m++] = lz_w[3 * i + 2];
  }
  return m;
}

void PairSPG::unpack_reverse_comm(int n, int *list, double *buf)
{
  if (comm_mode == COMM_STIFF) {
    for (int i = 0; i < n; i++) stiff[list[i]] += buf[i];
    return;
  }
  if (comm_mode == COMM_BLOCK) {
    for (int i = 0; i < n; i++)
      for (int k = 0; k < 6; k++) kblock[6 * list[i] + k] += buf[6 * i + k];
    return;
  }
  if (comm_mode == COMM_EBLOCK) {
    for (int i = 0; i < n; i++)
      for (int k = 0; k < 12; k++) eblock[12 * list[i] + k] += buf[12 * i + k];
    return;
  }
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    lz_w[3 * j + 0] += buf[m++];
    lz_w[3 * j + 1] += buf[m++];
    lz_w[3 * j + 2] += buf[m++];
  }
}
