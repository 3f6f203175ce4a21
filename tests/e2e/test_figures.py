"""Every figure of a real quick study, drawn and measured: labels with units, nothing off the canvas, legends off
the data, at most two-line titles, error bars on DEM means; the ``ax=`` form; tables that never print NaN."""

import copy
import re
import subprocess
import sys

import matplotlib
import numpy as np
import pytest
from matplotlib.container import BarContainer, ErrorbarContainer

from shearstudy.study import figures as F

#: figures whose curves are single runs or theory, not means (no error bar expected)
NO_MEANS = {"fig03_energy", "fig02_snapshots"}


@pytest.fixture(scope="module")
def res(quick_study):
    return F.Results.load(quick_study[0])


@pytest.fixture(scope="module")
def drawn(res):
    """Every figure of the study, drawn on Agg: name -> (figure, renderer)."""
    out = {}
    with F.agg_backend():
        import matplotlib.pyplot as plt

        for name, fn in F.FIGURES.items():
            fig = fn(res)
            fig.canvas.draw()
            out[name] = (fig, fig.canvas.get_renderer())
        yield out
        for fig, _ in out.values():
            plt.close(fig)


def _data_axes(fig):
    """The Axes that show data (a deliberately empty panel has its axis switched off)."""
    return [a for a in fig.axes if a.axison]


def _inside(inner, outer, tol=1.0) -> bool:
    return (inner.x0 >= outer.x0 - tol and inner.y0 >= outer.y0 - tol and inner.x1 <= outer.x1 + tol
            and inner.y1 <= outer.y1 + tol)


def test_every_panel_names_its_quantity_and_unit(drawn):
    for name, (fig, _) in drawn.items():
        axes = _data_axes(fig)
        assert axes, f"{name}: no panel with data"
        for a in axes:
            for which, label in (("x", a.get_xlabel()), ("y", a.get_ylabel())):
                assert label.strip(), f"{name}: a panel without a {which} label"
                # a unit in brackets ([1] for a pure number), or a categorical axis
                assert re.search(r"\[.+\]", label) or label == F.AXIS["case"], f"{name}: {which} label {label!r} has no unit"


def _off_canvas(fig, r) -> list[str]:
    """What of a drawn figure reaches outside its canvas."""
    canvas, out = fig.bbox, []
    for i, a in enumerate(fig.axes):  # the panel with all drawn around it: ticks, labels, title, its legend, texts
        if not _inside(a.get_tightbbox(r), canvas):
            out.append(f"panel {i} ({a.get_ylabel() or a.get_title()})")
    for t in fig.texts:  # the suptitle and any figure text
        if t.get_visible() and t.get_text().strip() and not _inside(t.get_window_extent(r), canvas):
            out.append(f"text {t.get_text()[:40]!r}")
    out += [f"figure legend {j}" for j, leg in enumerate(fig.legends) if not _inside(leg.get_window_extent(r), canvas)]
    return out


def test_nothing_falls_off_the_canvas(drawn):
    for name, (fig, r) in drawn.items():
        assert not _off_canvas(fig, r), f"{name}: {_off_canvas(fig, r)}"


def test_the_canvas_check_sees_a_cut_title_and_label():
    with F.agg_backend():
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(3, 2))  # no layout engine: a long label runs off the left edge
        ax.set_ylabel("a label long enough\nto need\nthree lines\nand a wide margin", fontsize=14)
        fig.suptitle("a title far too long for a three-inch-wide figure to hold on one line", fontsize=14)
        fig.canvas.draw()
        cut = _off_canvas(fig, fig.canvas.get_renderer())
        plt.close(fig)
    assert any(c.startswith("panel 0") for c in cut) and any(c.startswith("text") for c in cut)


def test_titles_are_at_most_two_lines(drawn):
    for name, (fig, _) in drawn.items():
        titles = [fig._suptitle] if fig._suptitle is not None else []
        titles += [a.title for a in fig.axes]
        for t in titles:
            assert t.get_text().count("\n") <= 1, f"{name}: title {t.get_text()!r}"


def test_legends_sit_off_the_data(drawn):
    for name, (fig, r) in drawn.items():
        legends = list(fig.legends) + [a.get_legend() for a in fig.axes if a.get_legend() is not None]
        for leg in legends:
            box = leg.get_window_extent(r)
            for a in _data_axes(fig):
                assert not box.overlaps(a.get_window_extent(r)), f"{name}: a legend covers a panel"


def test_every_plotted_mean_has_its_error_bar(drawn):
    for name, (fig, _) in drawn.items():
        if name in NO_MEANS:
            continue
        for a in _data_axes(fig):
            bars = [c for c in a.containers if isinstance(c, ErrorbarContainer)
                    or (isinstance(c, BarContainer) and c.errorbar is not None)]
            assert bars, f"{name}: a panel with no error bar ({a.get_ylabel()})"
            for c in bars:
                eb = c if isinstance(c, ErrorbarContainer) else c.errorbar
                segs = [s for coll in eb.lines[2] for s in coll.get_segments()]
                assert segs and any(np.ptp(np.asarray(s)[:, 1]) > 0 for s in segs), f"{name}: empty error bars"


def test_figures_draw_into_given_axes(res):
    with F.agg_backend():
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 3)
        assert F.plot_steady(res, "rotational", "10", ax=axes[1]) is fig
        assert all(a.lines for a in axes[1]) and not any(a.lines for a in axes[0])
        assert F.plot_energy(res, ax=axes[0, 0]) is axes[0, 0] and axes[0, 0].lines
        with pytest.raises(ValueError, match="3 panel"):
            F.plot_steady(res, "rotational", "10", ax=axes[0, :2])
        plt.close(fig)


def test_importing_figures_selects_no_backend_and_rendering_restores_it(res, tmp_path):
    # one fresh process: importing selects no backend; then, with the caller's own (svg), rendering a figure
    # (render_figures, which render_all runs over every figure; the study wrote those, test_report.py checks
    # them) leaves it in place
    probe = ("import matplotlib, sys; import shearstudy.study.figures as F; print(F._current_backend()); "
             "import matplotlib.pyplot as plt; plt.switch_backend('svg'); r = F.Results.load(sys.argv[1]); "
             "F.render_figures(r, sys.argv[2], {'fig03_energy': F.FIGURES['fig03_energy']}); "
             "print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", probe, str(res.path), str(tmp_path)], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and out.stdout.split() == ["None", "svg"], out.stdout + out.stderr
    pngs = {p.stem: p for p in tmp_path.glob("*.png")}
    assert set(pngs) == {"fig03_energy"}
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs.values())


def _all_text(res) -> str:
    return "\n".join([F.results_table(res), *F.verdicts(res), *(t(res) for t in F.TABLES.values())])


def test_tables_and_verdicts_state_the_factor_and_never_print_nan(res):
    text = _all_text(res)
    assert not re.search(r"\bnan\b|\bNone\b|\binf\b", text, re.I), re.findall(r".{30}(?:nan|None|inf).{10}", text)[:3]
    assert F.verdicts(res)[0].startswith("Rule:") and f"{F.AGREE_FACTOR:g} ×" in F.verdicts(res)[0]
    for c in res.cases:
        assert f"within {F.AGREE_FACTOR:g} × the DEM error" in F.steady_table(res, c)


def test_missing_numbers_are_named_not_printed_as_nan(res):
    """A study whose runs lack measurements (single seed: no errors; no direct dissipation; a theory with no
    solution) still gives tables that say what is missing."""
    data = copy.deepcopy(res.data)
    c = data["cases"]["rotational"]
    for k in list(c["stress"]):
        if k.endswith("_err"):
            c["stress"][k] = None
    for k in ("D_bulk", "D_bulk_err", "residual", "residual_err"):
        c["energy"][k] = None
    c["bagnold"]["B_spread_90_10"] = None
    c["theory"]["jj"] = {"error": "NoSteadyProfile: no profile", "profiles": None}
    c["theory"]["fit"]["agreement"]["theta"]["err_rms"] = None
    broken = F.Results(path=res.path, data=data)
    text = _all_text(broken)
    assert not re.search(r"\bnan\b|\bNone\b", text, re.I)
    assert "not measured" in text and "not recorded" in text and "no solution" in text
    fit_row = next(r for r in F.table_rows(broken) if r[0].startswith("steady fit:") and r[1] == "rotational")
    assert "not judged" in fit_row[2] or "fails" in fit_row[2]  # θ's DEM error is gone: cannot agree
    assert "agrees" not in fit_row[2].replace("not judged", "")


def test_a_fit_of_the_wrong_sign_fails_whatever_its_rms(res):
    data = copy.deepcopy(res.data)
    c = data["cases"]["nonrotational"]
    fit = c["theory"]["fit"]
    fit.pop("failed", None)  # start from a fit with no sign verdict of its own
    for d in (fit, fit.get("fit") or {}, fit.get("summary") or {}):
        for k in [k for k in d if "sign" in k]:
            d.pop(k)
    for k in ("nu", "theta", "ux"):  # make the RMS agree perfectly ...
        fit["agreement"][k] = {"rms": 0.0, "err_rms": 1.0, "rel": 0.0}
    fit["summary"]["tau"] = -c["stress"]["tau"]  # ... with the wrong sign of τ
    assert F.steady_verdict(F.Results(res.path, data), "nonrotational", "fit")[0] == "fails"
    fit["summary"]["tau"] = c["stress"]["tau"]
    assert F.steady_verdict(F.Results(res.path, data), "nonrotational", "fit")[0] == "agrees"
    fit["fit"]["sign_ok"] = False  # the theory's own flag (SteadyFit.sign_ok) wins
    verdict = F.steady_verdict(F.Results(res.path, data), "nonrotational", "fit")
    assert verdict[0] == "fails" and "sign_ok" in verdict[1]
    assert "**fails**" in F.steady_table(F.Results(res.path, data), "nonrotational")


def test_the_png_files_of_the_study_are_the_figures(quick_study):
    out, _ = quick_study
    with F.agg_backend():
        import matplotlib.pyplot as plt

        for name, fn in F.FIGURES.items():
            fig = fn(F.Results.load(out))
            w, h = fig.get_size_inches() * 110
            plt.close(fig)
            png = matplotlib.image.imread(out / "figures" / f"{name}.png")
            # written by render_all at 110 dpi from this very function (the size of each figure is its own)
            assert abs(png.shape[0] - h) <= 1 and abs(png.shape[1] - w) <= 1, name
            assert png[..., :3].std() > 0.01, f"{name}: a blank image"


def test_the_agreement_bars_share_one_order_one_log_axis_and_show_every_value(res):
    """agreement.png: the quick study's steady rows and a band frame made from them with scores ten times larger
    (the full study's band frame reaches 50; bars were cut at 20), one row without a solution.  Every panel lists
    the rows in one order (method, wall law, closure), on one log axis, each bar ending at its score and labelled
    with it."""
    from shearstudy.study import figures_band as FB

    data = copy.deepcopy(res.data)
    for c in data["cases"].values():
        steady = [r for r in c["agreement"] if r["t"] == "steady" and r["frame"] == "xavg" and "error" not in r]
        band = [dict(r, frame="band", **{f"rms_{k}": 10 * r[f"rms_{k}"] for k in F.COMPARED}) for r in steady]
        band[1] = {k: v for k, v in band[1].items() if not k.startswith(("rms_", "err_"))} | {"error": "no root"}
        c["agreement"] = c["agreement"] + band
    broken = F.Results(path=res.path, data=data)
    rows, panels = FB.agreement_bars(broken)
    assert len(panels) == 4 and [r[2] for r in rows] == sorted((r[2] for r in rows), key=FB._METHODS.index)
    with F.agg_backend():
        import matplotlib.pyplot as plt

        fig = FB.plot_agreement(broken)
        fig.canvas.draw()
        assert not _off_canvas(fig, fig.canvas.get_renderer())
        axes = _data_axes(fig)
        ticks = [[t.get_text() for t in a.get_yticklabels()] for a in axes]
        assert all(t == ticks[0] for t in ticks) and ticks[0] == [" · ".join(r) for r in rows]
        assert {a.get_xscale() for a in axes} == {"log"} and len({a.get_xlim() for a in axes}) == 1
        for a, scores in zip(axes, panels.values()):
            assert "[1]" in a.get_xlabel()
            ends = {round(p.get_x() + p.get_width(), 6) for p in a.patches}
            texts = [t.get_text() for t in a.texts]
            for v in scores.values():
                if v is None:
                    assert "no solution" in texts
                else:
                    assert round(v, 6) in ends and f"{v:.3g}" in texts  # never cut: the value itself
        band_max = max(v for (c, f), s in panels.items() if f == "band" for v in s.values() if v is not None)
        assert band_max > 20 and band_max < axes[0].get_xlim()[1]
        plt.close(fig)
