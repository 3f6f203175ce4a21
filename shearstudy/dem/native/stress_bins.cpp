// shearstudy: the per-slab sums of the local stress (measure.stress) and dissipation (measure.dissipation)
// measurements, compiled.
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
// `fix ave/chunk ... norm none`).  STRESS_ATOM_ID is a `compute stress/atom NULL virial` (6 columns xx yy zz
// xy xz yz) that serves this fix alone: the fix schedules it, so the per-atom virial is tallied at its
// evaluations only.  On one process, with the pair style the only source of per-atom virial, the fix does not
// invoke the compute: it reads the pair style's per-atom virial itself, adds each ghost image's share to the
// disk it images (as the compute's reverse communication does) and scales it by -nktv2p, the compute's
// arithmetic on the same numbers, in the pass that bins them.  That leaves out the compute's own passes over
// every atom (clear, copy, communicate, scale), which cost about as much as the binning.  Otherwise (several
// processes, bonds, k-space, a fix with a per-atom virial, a disk with two ghost images) it invokes the compute.
// The fix's global scalar counts the evaluations that read the per-atom virial directly.
// Bin m (0-based) holds Y0 + m H <= y < Y0 + (m+1) H; atoms outside the NBINS bins are left out.
//
// channel: bins in y; the fix's global array has NBINS rows and 10 columns, as `fix ave/chunk` of a
//   `chunk/atom bin/1d`: bin centre, count, f_x, f_y, f_x y, f_y y, s_xx, s_yy, s_xy, -(s_xy v_x + s_yy v_y)
// band: bins in ytilde = (y - y_c - y_c' (x_u - x_0)) / sqrt(1 + y_c'^2), the centreline held per atom by
//   `fix property/atom d_sbyc d_sbsl d_sbis d_sbx0` (height, slope, 1/sqrt(1 + slope^2) and unwrapped x of the
//   atom when shearstudy last wrote them), summed in the same pass; `fix shearstudy/stress/band ID` shows them
//   as its global array of 9 columns, as `fix ave/chunk` of a chunk/atom without coordinates:
//   count, f_x, f_y, f_x ytilde, f_y ytilde, s_xx, s_yy, s_xy, -(s_xy v_x + s_yy v_y)
//
// The dissipation measurement's Python side reads every contact at the sample instants only.  This fix
// evaluates the same losses at every evaluation (Nevery, Nrepeat, Nfreq as above) from the pair style's own
// neighbour list (passing over disks without force, which touch nothing: see init()), so their time average
// between samples is not an instantaneous value:
//
//   fix ID MOBILE shearstudy/dissipation/bins Nevery Nrepeat Nfreq GAMMA_N K_N TANGENTIAL channel Y0 H NBINS
//       [band Y0 H NBINS]
//
// For every pair in contact (r < r_i + r_j) it takes the normal dashpot m_eff GAMMA_N v_n^2 of Eq. (3)
// (v_n = (v_i - v_j).(x_i - x_j)/r, m_eff = m_i m_j/(m_i + m_j)) and with TANGENTIAL = 1 the tangential loss
// -F_t.v_t of the pair style's own tangential force and sliding velocity (its single(): p1 p2 and p8 p9 of
// `compute pair/local`); velocities and positions are those of the owned atoms at the end of the step, the
// separation on the nearest periodic image.  Pairs with both atoms in MOBILE are the bulk; the others are the
// wall pairs.  The global array has NBINS (+ band NBINS) rows and 2 columns: the bulk power (normal + tangential)
// and its tangential part per bin of the pair midpoint's y (then of its ytilde, from atom i's stored centreline
// continued along its tangent to the midpoint; bins as above, but a midpoint outside them counts in the first
// or last bin), mean over the Nrepeat evaluations.  The global vector holds the bulk and wall powers
// D_pp, D_pw, Dt_pp, Dt_pw (means over the evaluations), and at the last evaluation (the sample step) the
// elastic energy sum 1/2 K_N delta^2 and the numbers of bulk and wall contacts.  LAMMPS units throughout.
// One process only (the owned copies of a pair's atoms must both be on it).

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair.h"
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
  int n = 0, cols = NSUM;
  bool divide = false;    // the bin as the deck's variables find it: chunk/atom bin/1d multiplies by 1/H,
                          // the band variable divides by H (the two can differ in the last bit at an edge)
  double **one = nullptr, **sum = nullptr, **many = nullptr, **out = nullptr;

  void create(Memory *memory, double lo, double width, int bins, bool div, int columns = NSUM)
  {
    cols = columns;
    y0 = lo;
    h = width;
    invh = 1.0 / width;
    n = bins;
    int exponent;
    // H a power of two (1 sigma in every shipped scene): 1/H is exact, and (y - Y0) * (1/H) is the quotient
    // (y - Y0) / H to the last bit, so the division is only needed for other widths
    divide = div && std::frexp(width, &exponent) != 0.5;
    memory->create(one, n, cols, "shearstudy/bins:one");
    memory->create(sum, n, cols, "shearstudy/bins:sum");
    memory->create(many, n, cols, "shearstudy/bins:many");
    memory->create(out, n, cols, "shearstudy/bins:out");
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
      for (int k = 0; k < cols; k++) a[m][k] = 0.0;
  }
  // (y - Y0) / H, the coordinate in bin widths
  double scaled(double y) const { return divide ? (y - y0) / h : (y - y0) * invh; }
  // the bin of coordinate y, or -1 outside (for 0 <= t < n the truncation (int) t is floor(t))
  int bin(double y) const
  {
    const double t = scaled(y);
    return (t >= 0.0 && t < n) ? (int) t : -1;
  }
  // the bin of coordinate y, the first or last one outside them
  int clipped(double y) const
  {
    const double t = scaled(y);
    return t >= 0.0 ? (t < n ? (int) t : n - 1) : 0;
  }
  void reduce(MPI_Comm world)
  {
    MPI_Allreduce(&one[0][0], &sum[0][0], n * cols, MPI_DOUBLE, MPI_SUM, world);
    for (int m = 0; m < n; m++)
      for (int k = 0; k < cols; k++) many[m][k] += sum[m][k];
  }
  void finish(int nrepeat)
  {
    for (int m = 0; m < n; m++)
      for (int k = 0; k < cols; k++) out[m][k] = many[m][k] / nrepeat;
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

// the schedule both fixes share, as `fix ave/chunk`'s Nevery Nrepeat Nfreq (arguments 3-5): evaluate() every
// Nevery steps, Nrepeat times before each multiple of Nfreq, with start() before the first and finish() after
// the last of each output
class Averaged : public Fix {
 public:
  Averaged(LAMMPS *lmp, int narg, char **arg, const char *style) : Fix(lmp, narg, arg)
  {
    if (narg < 6) error->all(FLERR, "fix {}: Nevery Nrepeat Nfreq expected", style);
    nevery = utils::inumeric(FLERR, arg[3], false, lmp);
    nrepeat = utils::inumeric(FLERR, arg[4], false, lmp);
    nfreq = utils::inumeric(FLERR, arg[5], false, lmp);
    if (nevery <= 0 || nrepeat <= 0 || nfreq <= 0 || nfreq % nevery || (bigint) nrepeat * nevery > nfreq)
      error->all(FLERR, "fix {}: Nevery, Nrepeat, Nfreq as for fix ave/chunk", style);
    global_freq = nfreq;
    irepeat = 0;
    nvalid = nextvalid();
  }

  int setmask() override { return END_OF_STEP; }

  // called by the fixes' init(), once their computes are found
  void init() override
  {
    // a run that starts past the next evaluation (a restart, a reset timestep) evaluates from the next one
    if (nvalid < update->ntimestep) {
      irepeat = 0;
      nvalid = nextvalid();
    }
    schedule(nvalid);
  }

  void setup(int) override { end_of_step(); }

  void end_of_step() override
  {
    const bigint ntimestep = update->ntimestep;
    if (ntimestep != nvalid) return;
    modify->clearstep_compute();
    if (irepeat == 0) start();
    evaluate(irepeat == nrepeat - 1);
    irepeat++;
    if (irepeat < nrepeat) {
      nvalid += nevery;
      schedule(nvalid);
      return;
    }
    irepeat = 0;
    finish(nrepeat);
    nvalid = ntimestep + nfreq - ((bigint) nrepeat - 1) * nevery;
    schedule(nvalid);
  }

  int frequency() const { return nfreq; }

 protected:
  // ask the computes that evaluate() invokes to be current at `step` (none by default)
  virtual void schedule(bigint) {}
  virtual void start() = 0;
  virtual void evaluate(bool last) = 0;
  virtual void finish(int nrepeat) = 0;

 private:
  int nrepeat = 1, nfreq = 1, irepeat = 0;
  bigint nvalid = 0;

  bigint nextvalid()
  {
    bigint nv = (update->ntimestep / nfreq) * nfreq + nfreq;
    if (nv - nfreq == update->ntimestep && nrepeat == 1) nv = update->ntimestep;
    else nv -= ((bigint) nrepeat - 1) * nevery;
    if (nv < update->ntimestep) nv += nfreq;
    return nv;
  }
};

// the y bins of a frame from "Y0 H NBINS" at a
void frame_bins(LAMMPS *lmp, Bins &b, char **a, bool divide, const char *style, int columns = NSUM)
{
  const double lo = utils::numeric(FLERR, a[0], false, lmp);
  const double width = utils::numeric(FLERR, a[1], false, lmp);
  const int n = utils::inumeric(FLERR, a[2], false, lmp);
  if (!(width > 0.0) || n <= 0) lmp->error->all(FLERR, "fix {}: H > 0 and NBINS > 0", style);
  b.create(lmp->memory, lo, width, n, divide, columns);
}

// a fix's two frames: the channel's y bins and, when asked for, the band's ytilde bins with the centreline every
// atom holds (fix property/atom d_sbyc d_sbsl d_sbis d_sbx0), set up, cleared, reduced and averaged together
struct Frames {
  Bins channel, band;
  bool has_band = false;
  int index[4] = {-1, -1, -1, -1};
  // this evaluation's centreline vectors (load() at each evaluation: the arrays move as atoms are added)
  const double *yc = nullptr, *sl = nullptr, *is = nullptr, *x0 = nullptr;
  bool orthogonal = true;
  double xprd = 0.0;

  // "channel Y0 H NBINS [band Y0 H NBINS]" at a[0 .. nleft-1] (nleft 4 or 8, the caller has checked which)
  void parse(LAMMPS *lmp, int nleft, char **a, const char *style, int columns)
  {
    if (strcmp(a[0], "channel") != 0) lmp->error->all(FLERR, "fix {}: expected 'channel Y0 H NBINS'", style);
    frame_bins(lmp, channel, a + 1, false, style, columns);
    has_band = (nleft == 8);
    if (has_band) {
      if (strcmp(a[4], "band") != 0) lmp->error->all(FLERR, "fix {}: expected 'band Y0 H NBINS'", style);
      frame_bins(lmp, band, a + 5, true, style, columns);
    }
  }
  // the indices of the centreline vectors (at init: fix property/atom may come after this fix)
  void find(LAMMPS *lmp, const char *style)
  {
    if (!has_band) return;
    for (int k = 0; k < 4; k++) {
      int flag, cols;
      index[k] = lmp->atom->find_custom(FRAME[k], flag, cols);
      if (index[k] < 0 || flag != 1 || cols != 0)
        lmp->error->all(FLERR, "fix {}: band needs fix property/atom d_{}", style, FRAME[k]);
    }
  }
  void destroy(Memory *memory)
  {
    channel.destroy(memory);
    if (has_band) band.destroy(memory);
  }
  int rows() const { return channel.n + (has_band ? band.n : 0); }
  void start()
  {
    channel.zero(channel.many);
    if (has_band) band.zero(band.many);
  }
  // before one evaluation: its sums cleared and the centreline vectors of this step
  void load(Atom *atom, Domain *domain)
  {
    channel.zero(channel.one);
    if (!has_band) return;
    band.zero(band.one);
    yc = atom->dvector[index[0]];
    sl = atom->dvector[index[1]];
    is = atom->dvector[index[2]];
    x0 = atom->dvector[index[3]];
    orthogonal = (domain->triclinic == 0);
    xprd = domain->xprd;
  }
  // the unwrapped x of an atom as Domain::unmap gives it, inline in an orthogonal box (the call per atom was a
  // measurable part of the pass)
  double unwrapped_x(Domain *domain, const double *x, imageint image) const
  {
    if (orthogonal) return x[0] + ((image & IMGMASK) - IMGMAX) * xprd;
    double xu[3];
    domain->unmap(x, image, xu);
    return xu[0];
  }
  // ytilde of the point (x_u, y) in atom i's stored centreline, continued along its tangent from x0
  double ytilde(int i, double xu, double y) const { return (y - yc[i] - sl[i] * (xu - x0[i])) * is[i]; }
  void reduce(MPI_Comm world)
  {
    channel.reduce(world);
    if (has_band) band.reduce(world);
  }
  void finish(int nrepeat)
  {
    channel.finish(nrepeat);
    if (has_band) band.finish(nrepeat);
  }
};

class FixStressBins : public Averaged {
 public:
  FixStressBins(LAMMPS *lmp, int narg, char **arg) : Averaged(lmp, narg, arg, STYLE)
  {
    if (narg != 11 && narg != 15)
      error->all(FLERR, "fix shearstudy/stress/bins: ID group shearstudy/stress/bins Nevery Nrepeat Nfreq "
                        "STRESS_ATOM_ID channel Y0 H NBINS [band Y0 H NBINS]");
    stress_id = arg[6];
    frames.parse(lmp, narg - 7, arg + 7, STYLE, NSUM);
    array_flag = 1;
    size_array_rows = frames.channel.n;
    size_array_cols = NSUM + 1;
    extarray = 0;
    scalar_flag = 1;    // the number of evaluations that read the pair style's per-atom virial directly
    extscalar = 0;
  }

  ~FixStressBins() override
  {
    frames.destroy(memory);
    memory->destroy(image_of);
  }

  void init() override
  {
    stress = modify->get_compute_by_id(stress_id);
    if (!stress || !stress->peratom_flag || stress->size_peratom_cols < 4 || !(stress->pressatomflag & 1))
      error->all(FLERR, "fix shearstudy/stress/bins: {} is not a compute stress/atom", stress_id);
    // This fix alone decides when the per-atom virial is tallied.  LAMMPS tallies it at every step on which
    // any per-atom-virial compute is scheduled, and LAMMPS 2025's Modify::addstep_compute schedules every
    // compute that keeps a time list whenever any fix schedules its own next step: the wall forces' fix
    // ave/time, every 2 steps, would have the pair style tally and zero the per-atom virial 10 times as
    // often as this fix reads it.  Taken off that list (timeflag 0), the compute is scheduled by schedule()
    // below at this fix's evaluations only; it must serve this fix alone.
    stress->timeflag = 0;
    if (strcmp(stress->style, "stress/atom") != 0)
      error->all(FLERR, "fix shearstudy/stress/bins: {} is not a compute stress/atom", stress_id);
    frames.find(lmp, STYLE);
    Averaged::init();
  }

  double compute_array(int i, int j) override
  {
    const Bins &channel = frames.channel;
    if (i < 0 || i >= channel.n) return 0.0;
    if (j == 0) return channel.y0 + (i + 0.5) * channel.h;
    return (j >= 1 && j <= NSUM) ? channel.out[i][j - 1] : 0.0;
  }

  double compute_scalar() override { return (double) direct_evaluations; }

  double memory_usage() override { return 4.0 * (frames.channel.n + frames.band.n) * NSUM * sizeof(double); }

  // the band frame's output, for fix shearstudy/stress/band
  bool band_measured() const { return frames.has_band; }
  int band_rows() const { return frames.band.n; }
  double band_value(int i, int j) const
  {
    return (i >= 0 && i < frames.band.n && j >= 0 && j < NSUM) ? frames.band.out[i][j] : 0.0;
  }

 protected:
  void start() override { frames.start(); }

  void finish(int nrepeat) override { frames.finish(nrepeat); }

  void schedule(bigint step) override { stress->addstep(step); }

  // one evaluation: this step's per-bin sums of both frames in one pass over the atoms, summed over all ranks
  void evaluate(bool) override
  {
    const bool direct = read_directly();
    if (direct) direct_evaluations++;
    if (!direct && !(stress->invoked_flag & Compute::INVOKED_PERATOM)) {
      stress->compute_peratom();
      stress->invoked_flag |= Compute::INVOKED_PERATOM;
    }
    frames.load(atom, domain);
    // the rows of LAMMPS's per-atom arrays lie one after the other (Memory::create): read as one block each
    const double *x = &atom->x[0][0], *f = &atom->f[0][0], *v = &atom->v[0][0];
    const imageint *image = atom->image;
    const int *mask = atom->mask;
    const int n = atom->nlocal;
    const bool has_band = frames.has_band;
    Bins &channel = frames.channel, &band = frames.band;
    // In blocks of disks: first each disk's bins (and ytilde), then its sums.  Were a disk's band bin found in
    // the pass that adds to it, every store would wait for that bin and the next disk's loads for the stores;
    // found beforehand, the stores' addresses are known as the loop reaches them.  Each bin receives the same
    // terms in the same order as in one pass.
    constexpr int BLOCK = 256;
    int chan_bin[BLOCK], band_bin[BLOCK];
    double ytilde[BLOCK];
    for (int start = 0; start < n; start += BLOCK) {
      const int end = start + BLOCK < n ? start + BLOCK : n;
      for (int i = start; i < end; i++) {
        const int k = i - start;
        chan_bin[k] = band_bin[k] = -1;
        if (!(mask[i] & groupbit)) continue;
        const double y = x[3 * i + 1];
        chan_bin[k] = channel.bin(y);
        if (!has_band) continue;
        ytilde[k] = frames.ytilde(i, frames.unwrapped_x(domain, x + 3 * i, image[i]), y);
        band_bin[k] = band.bin(ytilde[k]);
      }
      for (int i = start; i < end; i++) {
        const int k = i - start, bc = chan_bin[k], bb = band_bin[k];
        if (bc < 0 && bb < 0) continue;
        double own[4];    // with direct: disk i's stress*volume xx yy (zz) xy, compute stress/atom's 0 1 (2) 3
        const double *s = direct ? virial_of(i, mask[i], own) : stress->array_atom[i];
        if (bc >= 0) add(channel.one[bc], f + 3 * i, v + 3 * i, s, x[3 * i + 1]);
        if (bb >= 0) add(band.one[bb], f + 3 * i, v + 3 * i, s, ytilde[k]);
      }
    }
    frames.reduce(world);
  }

 private:
  int *image_of = nullptr;    // per owned disk, the index of its ghost image, or -1 (read_directly())
  int nimage = 0;             // the length of image_of
  double **vatom = nullptr;   // the pair style's per-atom virial of this step (read_directly())
  double nktv2p = 0.0;        // -force->nktv2p, the compute's conversion to stress*volume
  int stress_bit = 0;         // the compute's group: its stress is zero outside it
  bigint direct_evaluations = 0;    // the fix's global scalar

  // Whether this step's per-atom stress can be read from the pair style as compute stress/atom NULL virial
  // would give it, and if so the ghost image of every owned disk (image_of) for virial_of()
  bool read_directly()
  {
    Pair *pair = force->pair;
    if (comm->nprocs > 1 || !pair || !pair->vatom || !pair->vflag_atom || update->vflag_atom != update->ntimestep ||
        force->bond || force->angle || force->dihedral || force->improper || force->kspace)
      return false;
    for (int k = 0; k < modify->nfix; k++)
      if (modify->fix[k]->virial_peratom_flag) return false;
    vatom = pair->vatom;
    nktv2p = -force->nktv2p;
    stress_bit = stress->groupbit;
    const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
    if (nimage < atom->nmax) {
      memory->grow(image_of, atom->nmax, "shearstudy/stress/bins:image_of");
      nimage = atom->nmax;
    }
    for (int i = 0; i < nlocal; i++) image_of[i] = -1;
    // with newton on, the pair style tallies ghosts' shares, which the compute adds to the disk they image
    if (!force->newton) return true;
    const tagint *tag = atom->tag;
    for (int g = nlocal; g < nall; g++) {
      const int owner = atom->map(tag[g]);    // the owned copy on one process (Atom::map prefers it)
      if (owner < 0 || owner >= nlocal || image_of[owner] >= 0) return false;    // two images: order matters
      image_of[owner] = g;
    }
    return true;
  }

  // disk i's stress*volume (columns xx yy zz xy) from the pair style's per-atom virial: its own share plus its
  // ghost image's, times -nktv2p, each column summed and scaled in the order compute stress/atom uses
  const double *virial_of(int i, int imask, double *own) const
  {
    if (!(imask & stress_bit)) {
      own[0] = own[1] = own[2] = own[3] = 0.0;
      return own;
    }
    const double *vi = vatom[i];
    const int g = image_of[i];
    for (int k = 0; k < 4; k++) {
      double sum = 0.0 + vi[k];    // the compute clears its array and adds the pair's share to it
      if (g >= 0) sum += vatom[g][k];
      own[k] = sum * nktv2p;
    }
    return own;
  }

  static constexpr const char *STYLE = "shearstudy/stress/bins";
  std::string stress_id;
  Compute *stress = nullptr;
  Frames frames;
};

// the dissipation measurement's losses of every contact, evaluated inside LAMMPS (the file's header says what)
class FixDissipationBins : public Averaged {
 public:
  FixDissipationBins(LAMMPS *lmp, int narg, char **arg) : Averaged(lmp, narg, arg, STYLE)
  {
    if (narg != 13 && narg != 17)
      error->all(FLERR, "fix shearstudy/dissipation/bins: ID MOBILE shearstudy/dissipation/bins Nevery Nrepeat Nfreq "
                        "GAMMA_N K_N TANGENTIAL channel Y0 H NBINS [band Y0 H NBINS]");
    gamma_n = utils::numeric(FLERR, arg[6], false, lmp);
    kn = utils::numeric(FLERR, arg[7], false, lmp);
    tangential = utils::inumeric(FLERR, arg[8], false, lmp) != 0;
    frames.parse(lmp, narg - 9, arg + 9, STYLE, 2);
    array_flag = 1;
    size_array_rows = frames.rows();
    size_array_cols = 2;
    extarray = 0;
    vector_flag = 1;
    size_vector = NTOTAL;
    extvector = 0;
    for (double &t : totals) t = 0.0;
  }

  ~FixDissipationBins() override { frames.destroy(memory); }

  void init() override
  {
    if (comm->nprocs > 1) error->all(FLERR, "fix {}: one process only (measure.dissipation needs --np 1)", STYLE);
    pair = force->pair;
    if (!pair || !pair->single_enable) error->all(FLERR, "fix {}: the pair style must have single()", STYLE);
    if (tangential && pair->single_extra < 9)
      error->all(FLERR, "fix {}: the pair style's single() gives no tangential force and sliding velocity", STYLE);
    if (!atom->radius_flag || !atom->rmass_flag) error->all(FLERR, "fix {}: needs atom_style sphere", STYLE);
    if (atom->map_style == Atom::MAP_NONE) error->all(FLERR, "fix {}: needs atom_modify map", STYLE);
    // Only a handful of the list's pairs touch at a time in a granular gas, and a disk that touches nothing feels
    // no contact force: the scan skips the pairs of disks whose force is exactly zero, which halves its time.
    // A touching disk could be skipped only if its contact forces cancelled to the last bit in every component
    // (a set of measure zero), or if a fix set forces after the pair style (fix setforce, freeze, ...: any
    // post_force fix but enforce2d, which zeroes f_z alone); with such a fix the scan reads every disk.
    skip_forceless = true;
    for (int k = 0; k < modify->nfix; k++)
      if ((modify->fmask[k] & (POST_FORCE | POST_FORCE_RESPA)) && strcmp(modify->fix[k]->style, "enforce2d") != 0)
        skip_forceless = false;
    frames.find(lmp, STYLE);
    Averaged::init();
  }

  double compute_array(int i, int j) override
  {
    const Bins &channel = frames.channel, &band = frames.band;
    if (j < 0 || j >= 2) return 0.0;
    if (i >= 0 && i < channel.n) return channel.out[i][j];
    i -= channel.n;
    return (frames.has_band && i >= 0 && i < band.n) ? band.out[i][j] : 0.0;
  }

  double compute_vector(int i) override { return (i >= 0 && i < NTOTAL) ? totals[i] : 0.0; }

  double memory_usage() override { return 4.0 * (frames.channel.n + frames.band.n) * 2 * sizeof(double); }

 protected:
  void start() override
  {
    frames.start();
    for (int k = 0; k < 4; k++) power[k] = 0.0;
  }

  void finish(int nrepeat) override
  {
    frames.finish(nrepeat);
    for (int k = 0; k < 4; k++) totals[k] = power[k] / nrepeat;
    for (int k = 4; k < NTOTAL; k++) totals[k] = last[k - 4];
  }

  // one evaluation: every pair of the pair style's list in contact, its losses summed per bin and in total
  void evaluate(bool is_last) override
  {
    frames.load(atom, domain);
    Bins &channel = frames.channel, &band = frames.band;
    double **x = atom->x, **v = atom->v;
    const double *radius = atom->radius, *rmass = atom->rmass;
    const int *type = atom->type, *mask = atom->mask;
    const tagint *tag = atom->tag;
    imageint *image = atom->image;
    const double lx = domain->xprd;
    const NeighList *list = pair->list;    // set up after the fixes' init(), so looked up here
    if (!list) error->all(FLERR, "fix {}: the pair style has no neighbour list", STYLE);
    double sums[4] = {0.0, 0.0, 0.0, 0.0}, elastic = 0.0, n_pp = 0.0, n_pw = 0.0;
    double **f = atom->f;
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      if (skip_forceless && f[i][0] == 0.0 && f[i][1] == 0.0 && f[i][2] == 0.0) continue;
      const int *jlist = list->firstneigh[i];
      for (int jj = 0; jj < list->numneigh[i]; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double rx = x[i][0] - x[j][0], ry = x[i][1] - x[j][1], rz = x[i][2] - x[j][2];
        const double rsq = rx * rx + ry * ry + rz * rz;
        const double radsum = radius[i] + radius[j];
        if (rsq >= radsum * radsum) continue;
        const double r = std::sqrt(rsq);
        // the owned copies (a ghost's velocity is the half step's at the end of a step)
        const int a = atom->map(tag[i]), b = atom->map(tag[j]);
        double dx = x[a][0] - x[b][0];
        dx -= lx * std::round(dx / lx);    // the periodic image the pair style used
        const double dy = x[a][1] - x[b][1];
        const double vn = ((v[a][0] - v[b][0]) * dx + (v[a][1] - v[b][1]) * dy) / (r > 0.0 ? r : 1.0);
        const double meff = rmass[a] * rmass[b] / (rmass[a] + rmass[b]);
        const double normal = meff * gamma_n * vn * vn;
        double tang = 0.0;
        if (tangential) {
          double fforce;
          pair->single(i, j, type[i], type[j], rsq, 1.0, 1.0, fforce);
          const double *s = pair->svector;
          tang = -(s[0] * s[7] + s[1] * s[8]);
        }
        const double overlap = radsum - r;
        elastic += 0.5 * kn * overlap * overlap;
        const bool bulk = (mask[a] & groupbit) && (mask[b] & groupbit);
        if (!bulk) {
          sums[1] += normal;
          sums[3] += tang;
          n_pw += 1.0;
          continue;
        }
        sums[0] += normal;
        sums[2] += tang;
        n_pp += 1.0;
        const double ymid = 0.5 * (x[a][1] + x[b][1]);
        double *row = channel.one[channel.clipped(ymid)];
        row[0] += normal + tang;
        row[1] += tang;
        if (frames.has_band) {
          const double xmid = frames.unwrapped_x(domain, x[a], image[a]) - 0.5 * dx;
          row = band.one[band.clipped(frames.ytilde(a, xmid, ymid))];
          row[0] += normal + tang;
          row[1] += tang;
        }
      }
    }
    frames.reduce(world);
    for (int k = 0; k < 4; k++) power[k] += sums[k];
    if (is_last) {
      last[0] = elastic;
      last[1] = n_pp;
      last[2] = n_pw;
    }
  }

 private:
  static constexpr const char *STYLE = "shearstudy/dissipation/bins";
  static constexpr int NTOTAL = 7;    // D_pp D_pw Dt_pp Dt_pw (means), E_el n_pp n_pw (at the last evaluation)
  double gamma_n = 0.0, kn = 0.0;
  bool tangential = false;
  bool skip_forceless = false;    // the scan passes over disks without force (init())
  Pair *pair = nullptr;
  Frames frames;
  double power[4] = {0.0, 0.0, 0.0, 0.0}, last[3] = {0.0, 0.0, 0.0}, totals[NTOTAL];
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

Fix *dissipation_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixDissipationBins(lmp, narg, arg);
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
  plugin.name = "shearstudy/dissipation/bins";
  plugin.info = "shearstudy: every contact's losses per slab, evaluated between samples";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &dissipation_creator;
  ((lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}
}
