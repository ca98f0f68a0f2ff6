/* ----------------------------------------------------------------------
   SPG plugin for LAMMPS. GPL-2.0-or-later.

   fix ID group spg/sample f_FIX[i] "line" keyword value ...
     keywords: file <path> | append <path>, screen yes|no, title "<first line>"

   fix print's line, printed at the end of the steps on which the global
   value f_FIX[i] is non-zero, and only on those (docs/plugin.md). The
   adaptive step of fix spg/overdamped ends steps on the sample times, f_ID[4]
   1 on them, at no fixed step interval: fix print would print every step
   and leave the selection to the reader, which costs 40% of the loop time
   at N = 200 (the line's variables and the write, not the forces). The
   line's computes are requested for every step, so that whichever step
   ends on a sample finds its energy and virial tallied.
------------------------------------------------------------------------- */

#include "fix_spg_sample.h"

#include "comm.h"
#include "error.h"
#include "input.h"
#include "modify.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixSPGSample::FixSPGSample(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), watch(nullptr), text(nullptr), copy(nullptr), work(nullptr),
    fp(nullptr), screenflag(1)
{
  if (narg < 5) utils::missing_cmd_args(FLERR, "fix spg/sample", error);
  const std::string ref = arg[3];
  const auto open = ref.find('['), close = ref.rfind(']');
  if (ref.rfind("f_", 0) != 0 || open == std::string::npos || close != ref.size() - 1)
    error->all(FLERR, "Fix spg/sample: '{}' is not a fix value f_ID[i]", ref);
  watch_id = ref.substr(2, open - 2);
  watch_index = utils::inumeric(FLERR, ref.substr(open + 1, close - open - 1), false, lmp) - 1;
  if (watch_index < 0) error->all(FLERR, "Fix spg/sample: the index of '{}' must be >= 1", ref);
  text = utils::strdup(arg[4]);
  maxcopy = maxwork = static_cast<int>(strlen(text)) + 1;
  copy = new char[maxcopy];
  work = new char[maxwork];

  std::string title;
  bool has_title = false;
  for (int iarg = 5; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg)
      utils::missing_cmd_args(FLERR, "fix spg/sample " + std::string(arg[iarg]), error);
    const std::string key = arg[iarg], val = arg[iarg + 1];
    if (key == "file" || key == "append") {
      if (comm->me == 0) {
        if (fp) fclose(fp);
        fp = fopen(val.c_str(), key == "file" ? "w" : "a");
        if (!fp)
          error->one(FLERR, "Fix spg/sample: cannot open file {}: {}", val,
                     utils::getsyserror());
      }
    } else if (key == "screen") {
      screenflag = utils::logical(FLERR, val, false, lmp);
    } else if (key == "title") {
      title = val;
      has_title = true;
    } else {
      error->all(FLERR, "Fix spg/sample: unknown keyword '{}' (file, append, screen, title)", key);
    }
  }
  if (fp && comm->me == 0) {
    if (!has_title) title = "# Fix spg/sample output for fix " + std::string(id);
    fputs((title + "\n").c_str(), fp);
    fflush(fp);
  }
}

/* ---------------------------------------------------------------------- */

FixSPGSample::~FixSPGSample()
{
  delete[] text;
  delete[] copy;
  delete[] work;
  if (fp && comm->me == 0) fclose(fp);
}

/* ---------------------------------------------------------------------- */

int FixSPGSample::setmask()
{
  return END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixSPGSample::init()
{
  watch = modify->get_fix_by_id(watch_id);
  if (!watch) error->all(FLERR, "Fix spg/sample: no fix with ID {}", watch_id);
  if (!watch->vector_flag || watch_index >= watch->size_vector)
    error->all(FLERR, "Fix spg/sample: fix {} has no global value [{}]", watch_id,
               watch_index + 1);
  if (watch->global_freq != 1)
    error->all(FLERR, "Fix spg/sample: fix {} does not update its values every step", watch_id);
  // the line's computes are current on the run's first step
  modify->addstep_compute_all(update->ntimestep + 1);
}

/* ---------------------------------------------------------------------- */

void FixSPGSample::end_of_step()
{
  if (watch->compute_vector(watch_index) != 0.0) {
    modify->clearstep_compute();
    strcpy(copy, text);
    input->substitute(copy, work, maxcopy, maxwork, 0);
    if (comm->me == 0) {
      if (screenflag) utils::logmesg(lmp, std::string(copy) + "\n");
      if (fp) {
        fputs(copy, fp);
        fputc('\n', fp);
        fflush(fp);
      }
    }
  }
  modify->addstep_compute(update->ntimestep + 1);
}
