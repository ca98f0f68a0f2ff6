/* -*- c++ -*- ----------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPG_SAMPLE_H
#define LMP_FIX_SPG_SAMPLE_H

#include "fix.h"

#include <string>

namespace LAMMPS_NS {

class FixSPGSample : public Fix {
 public:
  FixSPGSample(class LAMMPS *, int, char **);
  ~FixSPGSample() override;

  int setmask() override;
  void init() override;
  void end_of_step() override;

 private:
  std::string watch_id;    // the fix whose value decides, and its index (0-based)
  int watch_index;
  class Fix *watch;
  char *text, *copy, *work;    // the line as given, and the substitution's buffers
  int maxcopy, maxwork;
  FILE *fp;
  int screenflag;
};

}    // namespace LAMMPS_NS

#endif
