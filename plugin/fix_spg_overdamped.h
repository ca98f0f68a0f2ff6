/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPG_OVERDAMPED_H
#define LMP_FIX_SPG_OVERDAMPED_H

#include "fix.h"

namespace LAMMPS_NS {

class FixSPGOverdamped : public Fix {
 public:
  FixSPGOverdamped(class LAMMPS *, int, char **);

  int setmask() override;
  void init() override;
  void setup_pre_exchange() override;
  void pre_exchange() override {}
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void end_of_step() override;
  void reset_dt() override;
  double compute_scalar() override;

  // time step (in time units) that the stiffness bound allows now
  double stable_dt();

 protected:
  int shear;           // 1 if the affine flow of fix deform is imposed
  double fphi;         // hindered-settling factor
  double eta;          // solvent viscosity
  double radius;       // radius in the Stokes drag (<= 0: the group's mean)
  double safety;       // fraction of the stability bound used as time step
  double mobility;     // M = fphi / (6 pi R eta)
  double dt;
  int first_run;       // 1 until the first run of this fix has been set up
  // box of the last force evaluation (shear only): the affine step maps positions from it
  double boxlo_force[3], h_inv_force[6];

  void set_velocities();
  void stream_velocity(const double *, double *);
  void hold_box();
  double mean_radius();
};

}    // namespace LAMMPS_NS

#endif
