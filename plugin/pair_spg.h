/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_PAIR_SPG_H
#define LMP_PAIR_SPG_H

#include "pair.h"

#include "atom.h"
#include "spg_kernel.h"    // add_elastic_contact(): the laws, SPG::Contact

#include <vector>

namespace LAMMPS_NS {

class PairSPG : public Pair {
 public:
  PairSPG(class LAMMPS *);
  ~PairSPG() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;

  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;

  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // 1 if a near-field drag (ehd or mu) makes the forces depend on the velocities
  int velocity_dependent() const { return (ehd || mu > 0.0) ? 1 : 0; }

  // max over atoms of the summed contact stiffness (force/length) of each
  // atom; bounds the largest eigenvalue of the Hessian (Gershgorin)
  double max_stiffness_sum();

  // estimate of the largest eigenvalue of the elastic Hessian (force/length):
  // Lanczos with niter iterations, top Ritz value plus its residual norm,
  // capped by the Gershgorin bound
  double lambda_max_estimate(int niter);

  // The normal part of the elastic Hessian, K = sum over contacts of (df/dh) n n^T, for the
  // linearly implicit step of fix spg/overdamped. K is positive semi-definite: the tangential
  // part -(f/r) (I - n n^T), negative, is left out, so the step's matrix I + dt M K stays
  // definite. After request_contacts() the next compute() stores K's contacts and 3x3
  // diagonal blocks at the positions of its forces (at the cost of one dphi per contact).
  void request_contacts() { store_contacts = STORE_NORMAL; }
  bigint contacts_step() const { return kc_step; }    // time step they were stored at
  // diagonal block of owned atom i: xx yy zz yz xz xy
  const double *normal_block(int i) const { return kblock + 6 * i; }
  // w = K v on the owned atoms (3 values each), with the contacts last stored
  void normal_stiffness_times(const double *v, double *w);
  // w = K (a v + D x) on the owned atoms, D x the displacements of a homogeneous deformation
  // (D a 3x3 matrix, row-major) from the positions of the stored contacts: relative
  // displacements a (v_i - v_j) + D (x_i - x_j), images included; v = nullptr: K D x alone
  void normal_stiffness_affine(const double *v, double a, const double *dmat, double *w);
  // mean over the atoms with contacts (all processors) of tr K_ii = sum_j df/dh, from the
  // current positions (the stored contacts are left as they are)
  double mean_normal_stiffness();

  // The full elastic Hessian H of the pair energy, for compute spg/elastic: the elastic law
  // with its tangential pre-stress term (the near-field drag is not part of it). Per contact
  // the block B = (df/dh) n n^T - (f/r) (I - n n^T) = a del del^T - kt I, with a = (df/dh +
  // f/r) / r^2 and kt = f/r; H_ii = sum_j B_ij, H_ij = -B_ij. store_elastic_contacts() stores
  // the contacts of the current positions (the neighbor list and the ghosts must be current:
  // call it during a run, or right after one), apart from the contacts of K above.
  struct ElasticContact {
    int i, j;          // as NormalContact: ~j where only i takes the contribution
    double del[3];     // x_i - x_j
    double a, kt;      // B u = a del (del . u) - kt u
  };
  void store_elastic_contacts();
  // the same stored by the next compute(), in its force loop (the adaptive step's J at the
  // positions of LAMMPS's forces: one pass over the neighbor list instead of two), in place
  // of K's contacts
  void request_elastic_contacts() { store_contacts = STORE_ELASTIC; }
  bigint elastic_contacts_step() const { return ec_step; }    // time step they were stored at
  int elastic_contact_count() const { return nec; }
  const ElasticContact *elastic_contacts() const { return ec; }
  // of owned atom i (xx yy zz yz xz xy): the diagonal block H_ii, and the positive definite
  // sum_j |B_ij| = sum_j (df/dh) n n^T + (f/r) (I - n n^T) (preconditioners)
  const double *elastic_block(int i) const { return eblock + 12 * i; }
  const double *elastic_abs_block(int i) const { return eblock + 12 * i + 6; }
  // w = H v on the owned atoms (3 values each), with the contacts last stored
  void elastic_hessian_times(const double *v, double *w);
  // w_i = sum_j B_ij D del_ij: the force response -df/dD to the homogeneous deformation x ->
  // (I + D) x at fixed fractional coordinates (D a 3x3 matrix, row-major)
  void elastic_affine_times(const double *dmat, double *w);
  // w_i = number of contacts of owned atom i with atoms j of flag_j != 0 (flag: 3 values per
  // owned atom, the first one used; w: 3 values per atom, the count in the first)
  void elastic_contact_counts(const double *flag, double *w);

 protected:
  int law;            // SPG::Law
  double nexp;        // exponent of the power law
  int ehd;            // 1 if elastohydrodynamic drag is on
  double mu;          // Coulomb-like sliding friction coefficient
  double estar;       // contact modulus E*
  double eta;         // solvent viscosity eta_s
  double maxrad;      // largest radius, sets the neighbor cutoff
  double *stiff;      // per-atom stiffness sums (owned + ghost)
  int nmax_stiff;
  double *lz_v, *lz_w;    // Lanczos vectors (owned + ghost, 3 per atom)
  int nmax_lz;
  int comm_mode;          // what pack/unpack move: COMM_STIFF, COMM_VEC, COMM_BLOCK, COMM_EBLOCK
  // contacts of K: atoms i, j, del = x_i - x_j and k = (df/dh) / r^2, so that K_ij =
  // -(df/dh) n n^T = -k del del^T. A ghost j whose owner is local is replaced by its owner;
  // j is stored as ~j where only i takes the contribution (newton off, j a ghost: its
  // owner's processor adds its own).
  struct NormalContact {
    int i, j;
    double del[3], k;
  };
  NormalContact *kc;    // nkc of them, room for maxkc (at least the pairs of the list)
  int nkc, maxkc;
  int kc_remote;         // 1 if a contact on any processor has a ghost of another one
  enum { STORE_NONE = 0, STORE_NORMAL = 1, STORE_ELASTIC = 2 };
  int store_contacts;    // what the next compute() stores: K's contacts or H's
  bigint kc_step;        // time step of the stored contacts of K
  bigint ec_step;        // and of H
  std::vector<int> ghost_target;    // per ghost: its owner if local, else itself
  bigint ghost_target_build;        // neighbor-list build they belong to
  double *kblock;    // diagonal blocks of K (owned + ghost, 6 per atom)
  int nmax_kblock;
  ElasticContact *ec;    // nec contacts of H, room for maxec
  int nec, maxec;
  int ec_remote;         // 1 if a contact of H on any processor has a ghost of another one
  double *eblock;        // H_ii and sum_j |B_ij| (owned + ghost, 12 per atom)
  int nmax_eblock;

  template <int LAW, int NEAR, int EVFLAG, int STORE = 0> void eval();
  void begin_contacts();
  void end_contacts(int remote);
  // one contact of K (see NormalContact); its block k del del^T is added to bi (atom i's,
  // summed by the caller) and to the block of j or j's owner; remote becomes 1 for a ghost
  // of another processor
  // where a contact's j-side goes: j, or the local owner of ghost j; remote = 1 if none
  inline int contact_target(int j, int nlocal, int &remote) const
  {
    if (j < nlocal) return j;
    const int target = ghost_target[j - nlocal];
    if (target >= nlocal) remote = 1;
    return target;
  }
  inline void add_contact(int i, int j, const double *del, double k, int nlocal, int newton,
                          double *bi, int &remote)
  {
    const int target = contact_target(j, nlocal, remote);
    const bool to_j = newton || j < nlocal;
    const double b[6] = {k * del[0] * del[0], k * del[1] * del[1], k * del[2] * del[2],
                         k * del[1] * del[2], k * del[0] * del[2], k * del[0] * del[1]};
    for (int m = 0; m < 6; m++) bi[m] += b[m];
    if (to_j)
      for (int m = 0; m < 6; m++) kblock[6 * target + m] += b[m];
    NormalContact &c = kc[nkc++];
    c.i = i;
    c.j = to_j ? target : ~target;
    c.del[0] = del[0];
    c.del[1] = del[1];
    c.del[2] = del[2];
    c.k = k;
  }
  // H's contact i-j (del = x_i - x_j, c its geometry) stored, and its blocks summed into
  // eblock for i and j (j's owner if local); remote: set to 1 if that is a ghost
  template <int LAW>
  inline void add_elastic_contact(int i, int j, const double *del, const SPG::Contact &c,
                                  int nlocal, int newton, int &remote)
  {
    const double pref = 4.0 / 3.0 * estar;
    const double kn = pref * c.rc * SPG::dphi<LAW>(c.eps, nexp);
    const double kt = pref * c.rc * c.rc * SPG::phi<LAW>(c.eps, nexp) / c.r;
    const double rsq = c.r * c.r;
    const int target = contact_target(j, nlocal, remote);
    const bool to_j = newton || j < nlocal;
    const double a = (kn + kt) / rsq, b = (kn - kt) / rsq;
    const double dd[6] = {del[0] * del[0], del[1] * del[1], del[2] * del[2],
                          del[1] * del[2], del[0] * del[2], del[0] * del[1]};
    double blk[12];
    for (int m = 0; m < 6; m++) {
      const double diag = m < 3 ? kt : 0.0;
      blk[m] = a * dd[m] - diag;
      blk[6 + m] = b * dd[m] + diag;
    }
    for (int m = 0; m < 12; m++) eblock[12 * i + m] += blk[m];
    if (to_j)
      for (int m = 0; m < 12; m++) eblock[12 * target + m] += blk[m];
    ElasticContact &e = ec[nec++];
    e.i = i;
    e.j = to_j ? target : ~target;
    e.del[0] = del[0];
    e.del[1] = del[1];
    e.del[2] = del[2];
    e.a = a;
    e.kt = kt;
  }
  void begin_elastic_contacts();
  void end_elastic_contacts(int remote);
  template <class F> void each_contact(F &&);
  template <int LAW> void stiffness_sum_law(bool);
  template <int LAW> void hessian_times(const double *, double *);
  template <class U> void each_normal_block(U &&, double *);
  template <class U> void each_elastic_block(U &&, double *);
  void update_ghost_targets();
  const double *with_ghost_values(const double *, int);
  void grow_vectors();
  void hessian_apply(const double *, double *);
  void allocate();
};

}    // namespace LAMMPS_NS

#endif
