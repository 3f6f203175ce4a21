"""The DEM's box-length series: the dense band's wavelength, undulation amplitude and drift against L.

    python analysis/band2d/dem_series.py --run L=RUN_DIR [--run L=RUN_DIR ...] [--out analysis/band2d/dem_series.json]

Each RUN_DIR is a run of a paper case at box length L (σ) with the band measurement (``measure.band``); a run
that is not steady is summarised over its last two blocks and marked ``"steady": false``; the
L = 180σ entry of each case comes from the committed study (``analysis/study/results.json``, four cold-start
seeds per case), measured by the same function.  Every run is judged steady by the study's criterion
(``shearstudy.study.steadystate.case_steadiness``) and its band is summarised over the steady windows by the
study's own ``band_statistics`` (the numbers of ``cases[case]["band"]``):

* ``wavelength`` (σ): median over the steady samples of L / the dominant Fourier mode of the fitted centreline;
* ``amplitude`` (σ): mean over the steady samples of ½(max − min) of the fitted centreline (one sample's fit,
  so it includes the fit's own noise: a flat band of finite N has a nonzero amplitude);
* ``drift`` (σ per 2σ/U): OLS slope of the centreline's mean height with its correlated error (motion across
  the channel; the band measurement keeps each sample's amplitude and wavelength, not its phase, so a travel
  of the undulation along x is not measured); ``centre_std`` (σ) and ``diffusion`` (σ²/(2σ/U)) its wander.

* ``amplitude_relaxation`` (2σ/U): the relaxation time of the per-sample amplitude
  (:func:`shearstudy.stats.relaxation_time`, from lag one, so the fit's sample-to-sample noise drops out), over
  the steady windows by default.  A steady window of a few hundred time units is too short for a relaxation of
  100–500 units (the estimate is biased low), and the committed study keeps no per-sample amplitudes, so
  ``--relaxation-run L=RUN_DIR:T0`` takes it from RUN_DIR's amplitude series from t = T0 on instead (a stretch
  over which the estimate no longer moves with T0: the amplitude is stationary there, whether or not the
  criterion has called the run steady), named in ``amplitude_relaxation_run``; its error is τ√(2τ/T), the
  scatter of an exponential autocorrelation's estimate over a series of length T.

Writes the JSON (every number, the runs, the command and the package version) and prints a table.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy import stats
from shearstudy.runfolder import BAND_LINE, RunFolder
from shearstudy.study import measurements as meas
from shearstudy.study import steadystate

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "analysis" / "study" / "results.json"
KEYS = ("wavelength", "amplitude", "amplitude_err", "drift", "drift_err", "centre_std", "diffusion", "diffusion_err",
        "peak_nu_band", "width_band", "n_seeds", "amplitude_relaxation", "amplitude_relaxation_err")
UNITS = {"L": "sigma", "wavelength": "sigma", "amplitude": "sigma", "drift": "sigma per 2sigma/U",
         "centre_std": "sigma", "diffusion": "sigma^2 per 2sigma/U", "t_steady": "2sigma/U", "peak_nu_band": "1",
         "width_band": "sigma", "amplitude_relaxation": "2sigma/U"}


def of_run(path: Path, runs: list) -> dict:
    """The band statistics of one run folder (``runs``: it, loaded)."""
    steady = steadystate.case_steadiness(runs)
    s = steady.seeds[0]  # not steady: its last two blocks, marked so
    xavg = meas.steady_ensemble(runs, steady)
    band = steadystate.steady_band_ensemble(runs, steady)
    b = steadystate.band_statistics(runs, steady, xavg, band).as_dict()
    out = {"run": path.name, "steady": bool(s.steady), "t_steady": s.t_steady, "t_from": s.t_from, "t_end": s.t_end,
           "N": runs[0].scene.particles.n, **{k: b[k] for k in KEYS}}
    if not s.steady:  # a relaxation time needs a stationary amplitude: none from a run still changing
        out["amplitude_relaxation"] = out["amplitude_relaxation_err"] = math.nan
    return out


def relaxation(path: Path, t0: float) -> dict:
    """The amplitude's relaxation time (2σ/U) of the run at ``path`` from t = ``t0`` on (module docstring)."""
    line = np.load(path / BAND_LINE, allow_pickle=False)
    t, amp = np.asarray(line["t"], float).ravel(), np.asarray(line["amplitude"], float).ravel()
    keep = (t >= t0) & (np.asarray(line["has_band"]).ravel() > 0) & np.isfinite(amp)
    t, amp = t[keep], amp[keep]
    tau = stats.relaxation_time(amp, float(np.median(np.diff(t))))
    span = float(t[-1] - t[0])
    return {"amplitude_relaxation": tau, "amplitude_relaxation_err": tau * math.sqrt(2 * tau / span),
            "amplitude_relaxation_run": f"{path.name}, t = {t[0]:g}-{t[-1]:g}"}


def case_of(scene) -> str:
    """The paper case a run's scene is: rotational when its contacts are tangential."""
    return "rotational" if scene.contact.tangential else "nonrotational"


def committed(case: str) -> dict:
    b = json.loads(STUDY.read_text())["cases"][case]["band"]
    return {"run": "analysis/study (committed, 4 cold-start seeds)", "steady": True, **{k: b.get(k) for k in KEYS}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/band2d/dem_series.py")
    ap.add_argument("--run", action="append", default=[], help="L=RUN_DIR (L in σ); the case is read from the run")
    ap.add_argument("--relaxation-run", action="append", default=[],
                    help="L=RUN_DIR:T0: the amplitude relaxation time at L from RUN_DIR's amplitude from t = T0 on")
    ap.add_argument("--out", type=Path, default=ROOT / "analysis" / "band2d" / "dem_series.json")
    a = ap.parse_args(argv)
    out: dict = {}
    for spec in a.run:
        L, path = spec.split("=", 1)
        path = Path(path)
        runs = meas.load_runs([path])
        out.setdefault(case_of(runs[0].scene), {})[str(float(L))] = of_run(path, runs)
    for case in list(out):
        out[case].setdefault("180.0", committed(case))
    for spec in a.relaxation_run:
        L, rest = spec.split("=", 1)
        path, _, t0 = rest.rpartition(":") if ":" in rest else (rest, "", "0")
        path = Path(path)
        case = case_of(RunFolder(path).scene())  # only the amplitude series is read: no need to load the run
        row = out.setdefault(case, {}).setdefault(str(float(L)), committed(case))
        row.update(relaxation(path, float(t0)))
    for case in list(out):
        out[case] = dict(sorted(out[case].items(), key=lambda kv: float(kv[0])))
    res = {"units": UNITS, "dem": out,
           "made_by": {"command": " ".join(["python", "analysis/band2d/dem_series.py",
                                            *(argv if argv is not None else sys.argv[1:])]),
                       "version": shearstudy.__version__}}
    a.out.write_text(json.dumps(res, indent=1, default=float) + "\n")
    for case, rows in out.items():
        print(f"{case}:")
        for L, r in rows.items():
            f = lambda k: r.get(k) if r.get(k) is not None else math.nan  # noqa: E731
            print(f"  L = {float(L):5.0f}: wavelength {f('wavelength'):6.1f}  amplitude {f('amplitude'):.2f} ± "
                  f"{f('amplitude_err'):.2f}  drift {f('drift'):+.2e} ± {f('drift_err'):.1e}  centre std "
                  f"{f('centre_std'):.2f}  relaxation {f('amplitude_relaxation'):.0f}  ({r['run']}{'' if r.get('steady') else ', NOT steady: its last two blocks'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
