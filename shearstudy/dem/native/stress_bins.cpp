// shearstudy: the per-slab sums of the local stress measurement (measure.stress), compiled.
//
// The deck's stress measurement (shearstudy/dem/deck.py) sums, per slab and between two samples, the force
// f, its moments f*y, the per-atom virial and its energy flux; in the band's frame the same with y replaced
// by the distance ytilde from the band centreline (docs/physics.md section 8).  Written with LAMMPS atom-style
// variables and `fix ave/chunk`, each column is a separate pass over the atoms, and each variable is parsed
// and evaluated atom by atom.  This fix makes one pass per evaluation and gives the same array:
//
//   fix ID group shearstudy/stress/bins Nevery Nrepeat Nfreq STRESS_ATOM_ID channel Y0 H NBINS
//   fix ID group shearstudy/stress/bins Nevery Nrepeat Nfreq STRESS_ATOM_ID band Y0 H NBINS
//
// Nevery, Nrepeat, Nfreq as for `fix ave/chunk`: every Nevery steps, Nrepeat times before each multiple of
// Nfreq, the per-bin sums are taken, and their mean over the Nrepeat evaluations is the output (as
// `fix ave/chunk ... norm none`).  STRESS_ATOM_ID is a `compute stress/atom` (6 columns xx yy zz xy xz yz).
// Bin m (0-based) holds Y0 + m H <= y < Y0 + (m+1) H; atoms outside the NBINS bins are left out.
//
// channel: bins in y; global array of NBINS rows and 10 columns, as `fix ave/chunk` of a `chunk/atom bin/1d`:
//   bin centre, count, f_x, f_y, f_x y, f_y y, s_xx, s_yy, s_xy, -(s_xy v_x + s_yy v_y)
// band: bins in ytilde = (y - y_c - y_c' (x_u - x_0)) / sqrt(1 + y_c'^2), the centreline held per atom by
//   `fix property/atom d_sbyc d_sbsl d_sbis d_sbx0` (height, slope, 1/sqrt(1 + slope^2) and unwrapped x of the
//   atom when shearstudy last wrote them); 9 columns, as `fix ave/chunk` of a chunk/atom without coordinates:
//   count, f_x, f_y, f_x ytilde, f_y ytilde, s_xx, s_yy, s_xy, -(s_xy v_x + s_yy v_y)

#include "atom.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

const char *const FRAME[4] = {"sbyc", "sbsl", "sbis", "sbx0"};
constexpr int NSUM = 9;    // count and the eight sums

class FixStressBins : public Fix {
 public:
  FixStressBins(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 11)
      error->all(FLERR, "fix shearstudy/stress/bins: ID group shearstudy/stress/bins Nevery Nrepeat Nfreq "
                        "STRESS_ATOM_ID channel|band Y0 H NBINS");
    nevery = utils::inumeric(FLERR, arg[3], false, lmp);
    nrepeat = utils::inumeric(FLERR, arg[4], false, lmp);
    nfreq = utils::inumeric(FLERR, arg[5], false, lmp);
    if (nevery <= 0 || nrepeat <= 0 || nfreq <= 0 || nfreq % nevery || (bigint) nrepeat * nevery > nfreq)
      error->all(FLERR, "fix shearstudy/stress/bins: Nevery, Nrepeat, Nfreq as for fix ave/chunk");
    stress_id = arg[6];
    if (strcmp(arg[7], "channel") == 0) band = false;
    else if (strcmp(arg[7], "band") == 0) band = true;
    else error->all(FLERR, "fix shearstudy/stress/bins: frame must be channel or band");
    y0 = utils::numeric(FLERR, arg[8], false, lmp);
    h = utils::numeric(FLERR, arg[9], false, lmp);
    nbins = utils::inumeric(FLERR, arg[10], false, lmp);
    if (!(h > 0.0) || nbins <= 0) error->all(FLERR, "fix shearstudy/stress/bins: H > 0 and NBINS > 0");
    invh = 1.0 / h;

    array_flag = 1;
    size_array_rows = nbins;
    size_array_cols = band ? NSUM : NSUM + 1;
    extarray = 0;
    global_freq = nfreq;
    memory->create(one, nbins, NSUM, "shearstudy/stress/bins:one");
    memory->create(sum, nbins, NSUM, "shearstudy/stress/bins:sum");
    memory->create(many, nbins, NSUM, "shearstudy/stress/bins:many");
    memory->create(out, nbins, NSUM, "shearstudy/stress/bins:out");
    zero(many);
    zero(out);
    irepeat = 0;
    nvalid = nextvalid();
    modify->addstep_compute_all(nvalid);
  }

  ~FixStressBins() override
  {
    memory->destroy(one);
    memory->destroy(sum);
    memory->destroy(many);
    memory->destroy(out);
  }

  int setmask() override { return END_OF_STEP; }

  void init() override
  {
    stress = modify->get_compute_by_id(stress_id);
    if (!stress || !stress->peratom_flag || stress->size_peratom_cols < 4)
      error->all(FLERR, "fix shearstudy/stress/bins: {} is not a compute stress/atom", stress_id);
    if (band) {
      for (int k = 0; k < 4; k++) {
        int flag, cols;
        frame[k] = atom->find_custom(FRAME[k], flag, cols);
        if (frame[k] < 0 || flag != 1 || cols != 0)
          error->all(FLERR, "fix shearstudy/stress/bins: band needs fix property/atom d_{}", FRAME[k]);
      }
    }
    // a run that starts past the next evaluation (a restart, a reset timestep) evaluates from the next one
    if (nvalid < update->ntimestep) {
      irepeat = 0;
      nvalid = nextvalid();
      modify->addstep_compute_all(nvalid);
    }
  }

  void setup(int) override { end_of_step(); }

  void end_of_step() override
  {
    const bigint ntimestep = update->ntimestep;
    if (ntimestep != nvalid) return;
    modify->clearstep_compute();
    if (irepeat == 0) zero(many);
    accumulate();
    irepeat++;
    if (irepeat < nrepeat) {
      nvalid += nevery;
      modify->addstep_compute(nvalid);
      return;
    }
    irepeat = 0;
    for (int m = 0; m < nbins; m++)
      for (int k = 0; k < NSUM; k++) out[m][k] = many[m][k] / nrepeat;
    nvalid = ntimestep + nfreq - ((bigint) nrepeat - 1) * nevery;
    modify->addstep_compute(nvalid);
  }

  double compute_array(int i, int j) override
  {
    if (i < 0 || i >= nbins) return 0.0;
    if (!band) {
      if (j == 0) return y0 + (i + 0.5) * h;
      j -= 1;
    }
    return (j >= 0 && j < NSUM) ? out[i][j] : 0.0;
  }

  double memory_usage() override { return 4.0 * nbins * NSUM * sizeof(double); }

 private:
  int nrepeat = 1, nfreq = 1, irepeat = 0, nbins = 1;
  bigint nvalid = 0;
  std::string stress_id;
  Compute *stress = nullptr;
  bool band = false;
  double y0 = 0.0, h = 1.0, invh = 1.0;
  int frame[4] = {-1, -1, -1, -1};
  double **one = nullptr, **sum = nullptr, **many = nullptr, **out = nullptr;    // [bin][column]

  void zero(double **a)
  {
    for (int m = 0; m < nbins; m++)
      for (int k = 0; k < NSUM; k++) a[m][k] = 0.0;
  }

  bigint nextvalid()
  {
    bigint nv = (update->ntimestep / nfreq) * nfreq + nfreq;
    if (nv - nfreq == update->ntimestep && nrepeat == 1) nv = update->ntimestep;
    else nv -= ((bigint) nrepeat - 1) * nevery;
    if (nv < update->ntimestep) nv += nfreq;
    return nv;
  }

  // one evaluation: this step's per-bin sums, summed over all ranks, added to `many`
  void accumulate()
  {
    if (!(stress->invoked_flag & Compute::INVOKED_PERATOM)) {
      stress->compute_peratom();
      stress->invoked_flag |= Compute::INVOKED_PERATOM;
    }
    zero(one);
    double **s = stress->array_atom;
    double **x = atom->x, **f = atom->f, **v = atom->v;
    imageint *image = atom->image;
    int *mask = atom->mask;
    const int n = atom->nlocal;
    const double *yc = nullptr, *sl = nullptr, *is = nullptr, *x0 = nullptr;
    if (band) {
      yc = atom->dvector[frame[0]];
      sl = atom->dvector[frame[1]];
      is = atom->dvector[frame[2]];
      x0 = atom->dvector[frame[3]];
    }
    for (int i = 0; i < n; i++) {
      if (!(mask[i] & groupbit)) continue;
      double y = x[i][1];
      if (band) {
        double xu[3];
        domain->unmap(x[i], image[i], xu);
        y = (y - yc[i] - sl[i] * (xu[0] - x0[i])) * is[i];
      }
      // the bin as LAMMPS finds it: chunk/atom bin/1d multiplies by the inverse width, the deck's band
      // variable divided by the width (they can differ in the last bit at a bin edge)
      const double b = std::floor(band ? (y - y0) / h : (y - y0) * invh);
      if (!(b >= 0.0 && b < nbins)) continue;
      double *r = one[(int) b];
      r[0] += 1.0;
      r[1] += f[i][0];
      r[2] += f[i][1];
      r[3] += f[i][0] * y;
      r[4] += f[i][1] * y;
      r[5] += s[i][0];
      r[6] += s[i][1];
      r[7] += s[i][3];
      r[8] += -(s[i][3] * v[i][0] + s[i][1] * v[i][1]);
    }
    MPI_Allreduce(&one[0][0], &sum[0][0], nbins * NSUM, MPI_DOUBLE, MPI_SUM, world);
    for (int m = 0; m < nbins; m++)
      for (int k = 0; k < NSUM; k++) many[m][k] += sum[m][k];
  }
};


Fix *creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixStressBins(lmp, narg, arg);
}

}    // namespace

// LAMMPS's plugin registration (src/PLUGIN/lammpsplugin.h, which the Python wheel does not ship): the
// layout of its lammpsplugin_t, declared here.
extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  plugin.version = ((LAMMPS *) lmp)->version;
  plugin.style = "fix";
  plugin.name = "shearstudy/stress/bins";
  plugin.info = "shearstudy: per-slab sums of the local stress measurement, one pass per evaluation";
  plugin.author = "shearstudy";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &creator;
  plugin.handle = handle;
  ((lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}
}
