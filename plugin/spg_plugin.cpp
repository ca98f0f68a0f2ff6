/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   Registers pair_style spg, fix spg/overdamped, fix spg/sample and compute
   spg/elastic.
------------------------------------------------------------------------- */

#include "lammpsplugin.h"

#include "compute_spg_elastic.h"
#include "fix_spg_overdamped.h"
#include "fix_spg_sample.h"
#include "pair_spg.h"

using namespace LAMMPS_NS;

static Pair *spg_pair_creator(LAMMPS *lmp)
{
  return new PairSPG(lmp);
}

static Fix *spg_overdamped_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPGOverdamped(lmp, argc, argv);
}

static Fix *spg_sample_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPGSample(lmp, argc, argv);
}

static Compute *spg_elastic_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeSPGElastic(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  auto register_plugin = (lammpsplugin_regfunc) regfunc;

  plugin.version = SPG_LAMMPS_VERSION;
  plugin.author = "SPG flow campaign developers";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "spg";
  plugin.info = "soft particle glass elastic + near-field pair style";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &spg_pair_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "spg/overdamped";
  plugin.info = "overdamped integrator with far-field Stokes drag: forward Euler, linearly "
                "implicit Euler, or error-controlled ROS2";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &spg_overdamped_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "spg/sample";
  plugin.info = "fix print's line on the steps a fix's value flags (the adaptive step's samples)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &spg_sample_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "spg/elastic";
  plugin.info = "affine and relaxed elastic constants, lowest Hessian eigenvalue of pair spg";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &spg_elastic_creator;
  (*register_plugin)(&plugin, lmp);
}
