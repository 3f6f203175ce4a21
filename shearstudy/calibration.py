"""What the package has measured about its own contact law, read from ``shearstudy/data/calibration.json``.

The study and the tests read these numbers at run time; none is retyped in code (a test fails if one is).
Each entry records the command and package version that measured it.  Producers:

* ``contact``: binary collisions in LAMMPS for the paper's literal constants at its δt
  (``analysis/calibration/fig11.py``, the same measurement as ``shearstudy collide --scene paper-rotational``):
  ē of disk–disk and disk–wall-disk pairs, the contact time, β₀, cot γ_c and the measured β(γ) of Fig. 11;
* ``cooling``: homogeneous cooling in LAMMPS against Haff's law with Eq. (23) as printed
  (``analysis/calibration/cooling_study.py``, as ``shearstudy cool``): the ratio of the measured cooling rate
  to Eq. (23), without friction (μ = 0) and with μ = 0.2.

``analysis/calibration/collect.py`` writes both sections from those scripts' results (:func:`update`).

Units: the paper's (times 2σ/U).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from shearstudy.errors import ShearstudyError

FORMAT = "shearstudy-calibration"


def path() -> Path:
    """The shipped calibration file (inside the installed package)."""
    return Path(str(resources.files("shearstudy").joinpath("data/calibration.json")))


def _document(p: Path, fmt: str, kind: str, missing: str, writer: str = "") -> dict:
    """The JSON document of a measurement file, refused unless it exists (``missing``, the message's start, and
    the ``writer`` that makes the file) and carries ``fmt`` as its ``format`` (else "not a shearstudy ``kind``").

    Parsed once per file version (path, modification time, size): a closure built many times, as a solver builds
    its coefficients, reads its file once.  The document is shared between callers: read it, do not change it."""
    if not p.exists():
        raise ShearstudyError(f"{missing}: {p}" + (f" ({writer} writes it)" if writer else ""))
    st = p.stat()
    doc = _parsed(str(p.resolve()), st.st_mtime_ns, st.st_size)
    if doc.get("format") != fmt:
        raise ShearstudyError(f"{p} is not a shearstudy {kind} (format {doc.get('format')!r})")
    return doc


@functools.lru_cache(maxsize=16)
def _parsed(resolved: str, mtime_ns: int, size: int) -> dict:
    return json.loads(Path(resolved).read_text())


@dataclass(frozen=True)
class Measured:
    """One measured number with its standard error and provenance."""

    value: float
    err: float
    made_by: dict

    def __float__(self) -> float:
        return float(self.value)


@dataclass(frozen=True)
class Calibration:
    """The shipped calibration (see the module docstring); ``raw`` is the whole JSON document."""

    raw: dict

    @classmethod
    def load(cls, file: str | Path | None = None) -> "Calibration":
        p = Path(file) if file is not None else path()
        return cls(_document(p, FORMAT, "calibration file", "calibration file not found"))

    def _get(self, section: str, key: str) -> Measured:
        sec = self.raw.get(section) or {}
        if key not in sec:
            raise ShearstudyError(f"calibration has no {section}.{key}")
        v = sec[key]
        return Measured(float(v["value"]), float(v.get("err", math.nan)), sec.get("made_by", {}))

    @property
    def e_pp(self) -> Measured:
        """Measured disk–disk ē of the paper's literal constants at its δt (head-on, |g| = U)."""
        return self._get("contact", "e_pp")

    @property
    def e_pw(self) -> Measured:
        """Measured disk–wall-disk ē of the same law."""
        return self._get("contact", "e_pw")

    def cooling_ratio(self, mu: float) -> Measured:
        """Measured homogeneous cooling rate over Eq. (23) as printed, for friction ``mu`` (0 or the paper's)."""
        key = "mu=0" if mu == 0 else f"mu={mu:g}"
        return self._get("cooling", key)

    @property
    def beta_table(self) -> list[dict]:
        """Measured β(γ) rows of Fig. 11 (``gamma_deg``, ``cot_gamma``, ``measured``, ``measured_err``, ``theory``)."""
        return list((self.raw.get("contact") or {}).get("beta", []))

    @property
    def contact(self) -> dict:
        return dict(self.raw.get("contact") or {})


def load(file: str | Path | None = None) -> Calibration:
    return Calibration.load(file)


def update(file: str | Path, section: str, values: dict, made_by: dict) -> Path:
    """Replace one section of a calibration file (created if absent) with ``values`` and its provenance."""
    p = Path(file)
    doc = json.loads(p.read_text()) if p.exists() else {"format": FORMAT, "format_version": 1}
    doc[section] = {**values, "made_by": made_by}
    p.write_text(json.dumps(doc, indent=1) + "\n")
    return p


# -- the closure measured in homogeneous shear (``shearstudy/data/closure-dem.json``) ------------------------------
CLOSURE_FORMAT = "shearstudy-closure-dem"
#: the ratios the file holds, measured over the ``enskog`` closure's at the measured ν and θ
CLOSURE_RATIOS = ("p", "eta", "loss")
#: the ratios it holds only for a contact law where they were determined, from the heat flux of sheared channels
#: (``analysis/closure/conductivity.py``): κ/κ_E and λ/λ_E of Eq. (22); where absent the closure keeps enskog's
CLOSURE_OPTIONAL = ("kappa", "lam")


def closure_path() -> Path:
    """The shipped fits of the ``dem-calibrated`` closure (written by ``analysis/closure/calibrate.py``)."""
    return Path(str(resources.files("shearstudy").joinpath("data/closure-dem.json")))


@dataclass(frozen=True)
class RatioFit:
    """A measured ratio to the ``enskog`` closure as a smooth function r(ν): the shape-preserving piecewise cubic
    (PCHIP, Fritsch & Carlson, SIAM J. Numer. Anal. 17, 238 (1980); continuous slope, no overshoot between knots)
    through the knots ``nu``, ``r``, the first knot (0, 1), the dilute limit fixed to Enskog's (Chapman–Enskog);
    held at its last value beyond the densest knot.  ``err`` the knots' standard errors (0 at ν = 0), interpolated
    linearly for the uncertainty band."""

    nu: tuple[float, ...]
    r: tuple[float, ...]
    err: tuple[float, ...]

    @property
    def nu_max(self) -> float:
        return float(self.nu[-1])

    @functools.cached_property
    def _spline(self):
        from scipy.interpolate import PchipInterpolator

        return PchipInterpolator(self.nu, self.r, extrapolate=False)

    @functools.cached_property
    def _slope(self):
        """dr/dν as its own piecewise polynomial, built once (the closure asks for it at every quadrature point)."""
        return self._spline.derivative()

    def __call__(self, nu):
        import numpy as np

        x = np.clip(np.asarray(nu, float), 0.0, self.nu_max)
        return self._spline(x)

    def derivative(self, nu):
        import numpy as np

        nu = np.asarray(nu, float)
        d = self._slope(np.clip(nu, 0.0, self.nu_max))
        return np.where((nu > self.nu_max) | (nu < 0.0), 0.0, d)

    def error(self, nu):
        """Standard error of r(ν): the knots' errors interpolated linearly (the uncertainty band)."""
        import numpy as np

        return np.interp(np.asarray(nu, float), self.nu, self.err)


def closure_fits(mu: float, file: str | Path | None = None) -> dict[str, RatioFit]:
    """The ``dem-calibrated`` ratio fits of the contact law with friction ``mu``: every one of
    :data:`CLOSURE_RATIOS`, and those of :data:`CLOSURE_OPTIONAL` the file holds for that law."""
    p = Path(file) if file is not None else closure_path()
    doc = _document(p, CLOSURE_FORMAT, "closure calibration", "closure calibration file not found",
                    writer="analysis/closure/calibrate.py")
    key = "mu=0" if mu == 0 else f"mu={mu:g}"
    law = (doc.get("laws") or {}).get(key)
    if law is None:
        raise ShearstudyError(f"closure calibration has no contact law {key} (it holds {', '.join(doc.get('laws', {}))})")
    return {name: _ratio_fit(tuple(law[name]["nu"]), tuple(law[name]["r"]), tuple(law[name]["err"]))
            for name in CLOSURE_RATIOS + CLOSURE_OPTIONAL if name in CLOSURE_RATIOS or name in law}


@functools.lru_cache(maxsize=64)
def _ratio_fit(nu: tuple, r: tuple, err: tuple) -> RatioFit:
    """One RatioFit per set of knots, so its spline is built once however often the closure is made."""
    return RatioFit(nu, r, err)
