"""The agreement table solved closure by closure in processes of their own gives the rows of the serial solve, in
the same order (the measured-stress rows of the committed study's data: one steady quadrature per closure)."""

import importlib.util
import json
from pathlib import Path

from shearstudy.study import agreement

ROOT = Path(__file__).resolve().parents[2]


def test_closures_in_processes_give_the_serial_rows():
    spec = importlib.util.spec_from_file_location("closure_predict", ROOT / "analysis" / "closure" / "predict.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    x = mod.inputs("rotational")
    closures = ("enskog", "dem-calibrated", "paper")
    args = ("rotational", x["e"], x["frames"], x["early"], x["measured"], {})
    lines = []
    serial = agreement.agreement_rows(*args, closures=closures, mu=x["mu"], log=lambda *_: None)
    both = agreement.agreement_rows(*args, closures=closures, mu=x["mu"], log=lines.append, jobs=2)
    assert json.dumps(both) == json.dumps(serial) and len(serial) == 2 * len(closures)  # both frames each
    assert [line.split(" closure")[0].rsplit(" ", 1)[1] for line in lines] == list(closures)  # logged in order
