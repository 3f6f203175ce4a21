// shearstudy: the per-slab sums of the local stress measurement (measure.stress), compiled.
//
// The deck's stress measurement (shearstudy/dem/deck.py) sums, per slab and between two samples, the force
// f, its moments f*y, the per-atom virial and its energy flux; in the band's frame the same with y replaced
// by the distance ytilde from the band centreline (docs/physics.md section 8).  Written with LAMMPS atom-style
// variables and `fix ave/chunk`, each column is a separate pass over the atoms, and each variable is parsed
// and evaluated atom by atom.  This fix makes one pass per evaluation, for both frames, and gives the same
// arrays:
//
//   fix ID group shearstudy/stress/bins Nevery Nrepeat Nfreq STRESS_ATOM_ID channel Y0 H NBINS [band Y0 H NBINS]
//   fix ID2 group shearstudy/stress/band ID
//
// Nevery, Nrepeat, Nfreq as for `fix ave/chunk`: every Nevery steps, Nrepeat times before each multiple of
// Nfreq, the per-bin sums are taken, and their mean over the Nrepeat evaluations is the output (as
// `fix ave/chunk ... norm none`).  STRESS_ATOM_ID is a `compute stress/atom` (6 columns xx yy zz xy xz yz).
// Bin m (0-based) holds Y0 + m H <= y < Y0 + (m+1) H; atoms outside the NBINS bins are left out.
//
// channel: bins in y; the fix's global array has NBINS rows and 10 columns, as `fix ave/chunk` of a
//   `chunk/atom bin/1d`: bin centre, count, f_x, f_y, f_x y, f_y y, s_xx, s_yy, s_xy, -(s_xy v_x + s_yy v_y)
// band: bins in ytilde = (y - y_c - y_c' (x_u - x_0)) / sqrt(1 + y_c'^2), the centreline held per atom by
//   `fix property/atom d_sbyc d_sbsl d_sbis d_sbx0` (height, slope, 1/sqrt(1 + slope^2) and unwrapped x of the
//   atom when shearstudy last wrote them), summed in the same pass; `fix shearstudy/stress/band ID` shows them
//   as its global array of 9 columns, as `fix ave/chunk` of a chunk/atom without coordinates:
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

// one frame's bins: where they lie, and the sums of this evaluation, of all ranks, of the Nrepeat evaluations
// and of the last output ([bin][column])
struct Bins {
  double y0 = 0.0, h = 1.0, invh = 1.0;
  int n = 0;
  bool divide = false;    // the bin as the deck's variables find it: chunk/atom bin/1d multiplies by 1/H,
                          // the band variable divides by H (the two can differ in the last bit at an edge)
  double **one = nullptr, **sum = nullptr, **many = nullptr, **out = nullptr;

  void create(Memory *memory, double lo, double width, int bins, bool div)
  {
    y0 = lo;
    h = width;
    invh = 1.0 / width;
    n = bins;
    divide = div;
    memory->create(one, n, NSUM, "shearstudy/stress/bins:one");
    memory->create(sum, n, NSUM, "shearstudy/stress/bins:sum");
    memory->create(many, n, NSUM, "shearstudy/stress/bins:many");
    memory->create(out, n, NSUM, "shearstudy/stress/bins:out");
    zero(many);
    zero(out);
  }
  void destroy(Memory *memory)
  {
    memory->destroy(one);
    memory->destroy(sum);
    memory->destroy(many);
    memory->destroy(out);
  }
  void zero(double **a)
  {
    for (int m = 0; m < n; m++)
      for (int k = 0; k < NSUM; k++) a[m][k] = 0.0;
  }
  // the bin of coordinate y, or -1 outside
  int bin(double y) const
  {
    const double b = std::floor(divide ? (y - y0) / h : (y - y0) * invh);
    return (b >= 0.0 && b < n) ? (int) b : -1;
  }
  void reduce(MPI_Comm world)
  {
    MPI_Allreduce(&one[0][0], &sum[0][0], n * NSUM, MPI_DOUBLE, MPI_SUM, world);
    for (int m = 0; m < n; m++)
      for (int k = 0; k < NSUM; k++) many[m][k] += sum[m][k];
  }
  void finish(int nrepeat)
  {
    for (int m = 0; m < n; m++)
      for (int k = 0; k < NSUM; k++) out[m][k] = many[m][k] / nrepeat;
  }
};

inline void add(double *r, const double *f, const double *v, const double *s, double y)
{
  r[0] += 1.0;
  r[1] += f[0];
  r[2] += f[1];
  r[3] += f[0] * y;
  r[4] += f[1] * y;
  r[5] += s[0];
  r[6] += s[1];
  r[7] += s[3];
  r[8] += -(s[3] * v[0] + s[1] * v[1]);
}

class FixStressBins : public Fix {
 public:
  FixStressBins(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 11 && narg != 15)
      error->all(FLERR, "fix shearstudy/stress/bins: ID group shearstudy/stress/bins Nevery Nrepeat Nfreq "
                        "STRESS_ATOM_ID channel Y0 H NBINS [band Y0 H NBINS]");
    nevery = utils::inumeric(FLERR, arg[3], false, lmp);
    nrepeat = utils::inumeric(FLERR, arg[4], false, lmp);
    nfreq = utils::inumeric(FLERR, arg[5], false, lmp);
    if (nevery <= 0 || nrepeat <= 0 || nfreq <= 0 || nfreq % nevery || (bigint) nrepeat * nevery > nfreq)
      error->all(FLERR, "fix shearstudy/stress/bins: Nevery, Nrepeat, Nfreq as for fix ave/chunk");
    stress_id = arg[6];
    if (strcmp(arg[7], "channel") != 0) error->all(FLERR, "fix shearstudy/stress/bins: expected 'channel Y0 H NBINS'");
    frame_bins(channel, arg + 8, false);
    has_band = (narg == 15);
    if (has_band) {
      if (strcmp(arg[11], "band") != 0) error->all(FLERR, "fix shearstudy/stress/bins: expected 'band Y0 H NBINS'");
      frame_bins(band, arg + 12, true);
    }
    array_flag = 1;
    size_array_rows = channel.n;
    size_array_cols = NSUM + 1;
    extarray = 0;
    global_freq = nfreq;
    irepeat = 0;
    nvalid = nextvalid();
    modify->addstep_compute_all(nvalid);
  }

  ~FixStressBins() override
  {
    channel.destroy(memory);
    if (has_band) band.destroy(memory);
  }

  int setmask() override { return END_OF_STEP; }

  void init() override
  {
    stress = modify->get_compute_by_id(stress_id);
    if (!stress || !stress->peratom_flag || stress->size_peratom_cols < 4)
      error->all(FLERR, "fix shearstudy/stress/bins: {} is not a compute stress/atom", stress_id);
    if (has_band) {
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
    if (irepeat == 0) {
      channel.zero(channel.many);
      if (has_band) band.zero(band.many);
    }
    accumulate();
    irepeat++;
    if (irepeat < nrepeat) {
      nvalid += nevery;
      modify->addstep_compute(nvalid);
      return;
    }
    irepeat = 0;
    channel.finish(nrepeat);
    if (has_band) band.finish(nrepeat);
    nvalid = ntimestep + nfreq - ((bigint) nrepeat - 1) * nevery;
    modify->addstep_compute(nvalid);
  }

  double compute_array(int i, int j) override
  {
    if (i < 0 || i >= channel.n) return 0.0;
    if (j == 0) return channel.y0 + (i + 0.5) * channel.h;
    return (j >= 1 && j <= NSUM) ? channel.out[i][j - 1] : 0.0;
  }

  double memory_usage() override { return 4.0 * (channel.n + band.n) * NSUM * sizeof(double); }

  // the band frame's output, for fix shearstudy/stress/band
  bool band_measured() const { return has_band; }
  int band_rows() const { return band.n; }
  int frequency() const { return nfreq; }
  double band_value(int i, int j) const
  {
    return (i >= 0 && i < band.n && j >= 0 && j < NSUM) ? band.out[i][j] : 0.0;
  }

 private:
  int nrepeat = 1, nfreq = 1, irepeat = 0;
  bigint nvalid = 0;
  std::string stress_id;
  Compute *stress = nullptr;
  Bins channel, band;
  bool has_band = false;
  int frame[4] = {-1, -1, -1, -1};

  void frame_bins(Bins &b, char **a, bool divide)
  {
    const double lo = utils::numeric(FLERR, a[0], false, lmp);
    const double width = utils::numeric(FLERR, a[1], false, lmp);
    const int n = utils::inumeric(FLERR, a[2], false, lmp);
    if (!(width > 0.0) || n <= 0) error->all(FLERR, "fix shearstudy/stress/bins: H > 0 and NBINS > 0");
    b.create(memory, lo, width, n, divide);
  }

  bigint nextvalid()
  {
    bigint nv = (update->ntimestep / nfreq) * nfreq + nfreq;
    if (nv - nfreq == update->ntimestep && nrepeat == 1) nv = update->ntimestep;
    else nv -= ((bigint) nrepeat - 1) * nevery;
    if (nv < update->ntimestep) nv += nfreq;
    return nv;
  }

  // one evaluation: this step's per-bin sums of both frames in one pass over the atoms, summed over all ranks
  void accumulate()
  {
    if (!(stress->invoked_flag & Compute::INVOKED_PERATOM)) {
      stress->compute_peratom();
      stress->invoked_flag |= Compute::INVOKED_PERATOM;
    }
    channel.zero(channel.one);
    if (has_band) band.zero(band.one);
    double **s = stress->array_atom;
    double **x = atom->x, **f = atom->f, **v = atom->v;
    imageint *image = atom->image;
    int *mask = atom->mask;
    const int n = atom->nlocal;
    const double *yc = nullptr, *sl = nullptr, *is = nullptr, *x0 = nullptr;
    if (has_band) {
      yc = atom->dvector[frame[0]];
      sl = atom->dvector[frame[1]];
      is = atom->dvector[frame[2]];
      x0 = atom->dvector[frame[3]];
    }
    for (int i = 0; i < n; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double y = x[i][1];
      int b = channel.bin(y);
      if (b >= 0) add(channel.one[b], f[i], v[i], s[i], y);
      if (has_band) {
        double xu[3];
        domain->unmap(x[i], image[i], xu);
        const double yt = (y - yc[i] - sl[i] * (xu[0] - x0[i])) * is[i];
        b = band.bin(yt);
        if (b >= 0) add(band.one[b], f[i], v[i], s[i], yt);
      }
    }
    channel.reduce(world);
    if (has_band) band.reduce(world);
  }
};

// the band frame's sums of a fix shearstudy/stress/bins, as a global array of their own (the deck reads each
// frame from its own fix)
class FixStressBand : public Fix {
 public:
  FixStressBand(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 4) error->all(FLERR, "fix shearstudy/stress/band: ID group shearstudy/stress/band BINS_FIX_ID");
    source = dynamic_cast<FixStressBins *>(modify->get_fix_by_id(arg[3]));
    if (!source || !source->band_measured())
      error->all(FLERR, "fix shearstudy/stress/band: {} is not a fix shearstudy/stress/bins with a band frame", arg[3]);
    array_flag = 1;
    size_array_rows = source->band_rows();
    size_array_cols = NSUM;
    extarray = 0;
    global_freq = source->frequency();
  }

  int setmask() override { return 0; }

  double compute_array(int i, int j) override { return source->band_value(i, j); }

 private:
  FixStressBins *source = nullptr;
};

Fix *bins_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixStressBins(lmp, narg, arg);
}

Fix *band_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixStressBand(lmp, narg, arg);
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
  plugin.creator.v2 = (lammpsplugin_factory2 *) &bins_creator;
  plugin.handle = handle;
  ((lammpsplugin_regfunc) regfunc)(&plugin, lmp);
  plugin.name = "shearstudy/stress/band";
  plugin.info = "shearstudy: the band frame's sums of a fix shearstudy/stress/bins";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &band_creator;
  ((lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}
}
