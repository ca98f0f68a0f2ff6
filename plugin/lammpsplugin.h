/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   The LAMMPS plugin ABI. The headers installed by the PyPI `lammps`
   wheel do not include lammpsplugin.h, so the (stable, C-linkage) ABI
   that LAMMPS's PLUGIN package expects is declared here.
------------------------------------------------------------------------- */

#ifndef SPG_LAMMPSPLUGIN_H
#define SPG_LAMMPSPLUGIN_H

#ifdef __cplusplus
extern "C" {
#endif

typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);

typedef struct {
  const char *version;    // LAMMPS version the plugin was built for
  const char *style;      // "pair", "fix", ...
  const char *name;       // style name as used in input scripts
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;    // pair, command, bond, ... styles
    lammpsplugin_factory2 *v2;    // fix, compute, region styles
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);

#ifdef __cplusplus
}
#endif

#endif
