"""The whole chain in CI: `shearstudy study --quick` (real LAMMPS, theory, FiPy) then `shearstudy report`.

The study and its report are made once per session (tests/e2e/conftest.py)."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
from bs4 import BeautifulSoup
from repo_paths import REPO

from shearstudy.profiles import Profiles
from shearstudy.study import figures as F
from shearstudy.study import figures_band as FB

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")


def _text(html: str) -> BeautifulSoup:
    return BeautifulSoup(html, "html.parser")


def _visible(soup: BeautifulSoup) -> str:
    """The page's text as a reader sees it with the code toggles closed."""
    soup = BeautifulSoup(str(soup), "html.parser")
    for d in soup.find_all("details", class_="ss-code"):
        d.decompose()
    return soup.get_text(" ")


def test_study_writes_every_output(quick_study):
    out, res = quick_study
    assert set(res["cases"]) == {"rotational", "nonrotational"}
    for c, d in res["cases"].items():
        assert d["seeds"] == [1, 2]
        for label in [f"t={t:g}" for t in res["config"]["times"]] + ["steady"]:
            assert d["profiles"].get(label), (c, label)  # every profile time and the steady window were written
        for label, name in d["profiles"].items():
            if name is None:  # an optional profile this study did not measure
                continue
            p = Profiles.load(out / "profiles" / name)
            assert p.meta["n_seeds"] == 2 and p.meta["error"] == "seed-to-seed"
            # mass: every seed holds the same disks, so the seed-mean channel mean of nu is nubar
            assert p.mean_nu(0) == pytest.approx(0.121, rel=1e-9), label
            assert np.all(np.isfinite(p.nu_err[0])) and np.all(p.nu_err[0] >= 0)
        for kind in ("fit", "jj"):
            assert d["theory"][kind].get("error") is None, d["theory"][kind]
        assert d["snapshots"]["t"] == [1.0, 5.0, 10.0, 30.0]
    figs = {p.stem for p in (out / "figures").glob("*.png")}
    assert set(F.FIGURES) | set(FB.FIGURES) <= figs  # one PNG per figure function ...
    assert all(f.startswith("local_") for f in figs - set(F.FIGURES) - set(FB.FIGURES))  # ... beside the local tests' own
    assert "| contact fraction |" in (out / "table.md").read_text()


def test_study_physics(quick_study):
    """Numbers that could be wrong: momentum balance, equal τ on both walls, closed energy balance."""
    _, res = quick_study
    for c, d in res["cases"].items():
        st, en = d["stress"], d["energy"]
        assert st["tau"] < 0 and st["p"] > 0  # the gas drags the top wall back and pushes it out
        assert abs(st["tau_top"] - st["tau_bot"]) < 3 * np.hypot(st["tau_top_err"], st["tau_bot_err"])
        assert abs(st["fx_net"]) < 3 * st["fx_net_err"] + 0.05 * abs(st["tau"])
        # the measured wall p against the fitted p of the steady theory (theta = p/alpha): same order
        assert d["theory"]["fit"]["fit"]["p"] == pytest.approx(st["p"], rel=0.5)
        assert 0 < d["contacts"]["contact_frac"] < 0.05
    en = res["cases"]["nonrotational"]["energy"]
    # frictionless: the normal dashpots are the only loss, so wall power − dE/dt = direct loss
    assert abs(en["residual"]) < 3 * en["residual_err"] + 0.03 * en["dissipation"]
    rot = res["cases"]["rotational"]["energy"]
    if rot.get("Dt_bulk") is None:  # only the normal dashpots measured: with friction they are not all of the loss
        assert rot["residual"] > 3 * rot["residual_err"]
    else:  # the tangential dashpots measured too: a real part of the loss, and the direct parts cannot exceed it
        assert rot["Dt_bulk"] > 3 * rot["Dt_bulk_err"]
        direct = rot["D_bulk"] + rot["D_wall"] + rot["Dt_bulk"] + rot["Dt_wall"]
        err = np.sqrt(sum(rot[k] ** 2 for k in ("dissipation_err", "D_bulk_err", "D_wall_err", "Dt_bulk_err",
                                                  "Dt_wall_err")))
        assert rot["dissipation"] - direct > -3 * err  # what is left is Coulomb sliding, which only takes energy


def test_report_html_embeds_every_figure_and_table(quick_study, quick_report):
    out, res = quick_study
    html, _ = quick_report
    text = html.read_text()
    soup = _text(text)
    imgs = soup.find_all("img")
    n_sens = len(list((out / "sensitivity").glob("*.png")))
    n_study = len(list((out / "figures").glob("*.png")))
    n_band2d = int((REPO / "analysis" / "band2d" / "band2d.png").exists())  # the report is made with --band2d
    assert len(imgs) == n_study + n_sens + n_band2d  # every figure of the study, the sensitivity study and band2d
    assert all(i["src"].startswith("data:image/png;base64,") for i in imgs)
    body = _visible(soup)
    assert "contact fraction" in body and "Traceback" not in text
    # the numbers of Figs. 9-10 are in their tables: every steady comparison has a verdict row
    for c in res["cases"]:
        for kind in res["cases"][c]["theory"]:
            label = F.THEORY_STYLE[kind][1]
            assert body.count(label) >= 2, (c, kind)  # in both steady tables
    assert f"within {F.AGREE_FACTOR:g} × the DEM error" in body  # the report states the factor
    # no NaN printed anywhere a reader sees (the base64 of the images is not text)
    assert not re.search(r"\bnan\b", body, re.I), re.findall(r".{40}\bnan\b.{20}", body, re.I)[:3]


def test_report_is_one_offline_page_with_contents_and_folded_code(quick_report):
    html, _ = quick_report
    text = html.read_text()
    soup = _text(text)
    assert soup.title.string.startswith("shearstudy report: quick study") and "Notebook" not in soup.title.string
    assert not soup.find_all("script")  # no require.js, MathJax, mermaid: nothing to fetch, nothing to run
    for tag in soup.find_all(["link", "img", "iframe", "source"]):
        src = tag.get("src") or tag.get("href") or ""
        assert not re.match(r"(https?:)?//", src), tag
    # a table of contents whose every link lands on a heading of the page
    toc = soup.find("nav", id="toc")
    links = [a["href"][1:] for a in toc.find_all("a")]
    headings = {h.get("id"): h.get_text(" ", strip=True) for h in soup.find_all(["h2", "h3"])}
    assert links and set(links) == {k for k in headings if k}
    assert any("Results of this study" in headings[k] for k in links)
    assert any("Committed reference results" in headings[k] for k in links)
    # every code input folded, closed by default; no code outside a toggle
    folds = soup.find_all("details", class_="ss-code")
    assert folds and all(not d.has_attr("open") for d in folds)
    assert all(inp.find_parent("details") is not None for inp in soup.select(".jp-CodeCell .jp-InputArea"))


def test_report_separates_this_study_from_committed_reference_results(quick_study, quick_report):
    out, res = quick_study
    html, _ = quick_report
    heads = [h.get_text(" ", strip=True) for h in _text(html.read_text()).find_all(["h2", "h3"])]
    this = heads.index(next(h for h in heads if h.startswith("Results of this study")))
    ref = heads.index(next(h for h in heads if h.startswith("Committed reference results")))
    assert this < ref
    # this study's figures under the first, the committed calibration and sensitivity study under the second
    for name in ("Fig. 2", "Figs. 9–10", "The U sweep", "Results table"):
        assert this < heads.index(next(h for h in heads if h.startswith(name))) < ref, name
    for name in ("Fig. 11", "What controls the central cluster"):
        assert heads.index(next(h for h in heads if h.startswith(name))) > ref, name
    assert any("committed reference results" in h for h in heads if h.startswith("What controls"))
    sens = json.loads((out / "sensitivity" / "results.json").read_text())
    page = _text(html.read_text())
    assert f"{sens['runs_total']} sweep runs" in page.get_text(" ")
    # the committed table renders as a table, one row per setting
    table = next(t for t in page.find_all("table") if t.find("th", string=re.compile(r"peak ν \(t≈380\)")))
    baselines = len({st["case"] for st in sens["settings"]})  # one baseline row per case
    assert len(table.find_all("tr")) == 1 + baselines + len(sens["settings"])


def test_report_shows_the_committed_band_undulation_results_as_reference(quick_report):
    """`--band2d analysis/band2d`: a section under the committed reference results with the figure and one
    side-by-side row per box length and case, whose DEM amplitude and verdict are results.json's."""
    html, _ = quick_report
    page = _text(html.read_text())
    heads = [h.get_text(" ", strip=True) for h in page.find_all(["h2", "h3"])]
    ref = heads.index(next(h for h in heads if h.startswith("Committed reference results")))
    assert heads.index(next(h for h in heads if h.startswith("The band's undulation against the box length"))) > ref
    res = json.loads((REPO / "analysis" / "band2d" / "results.json").read_text())
    want = {(f"{float(L):g}", case): e for L, cases in res["L"].items() for case, e in cases.items()
            if "dem" in e and "linear" in e}
    table = next(t for t in page.find_all("table") if t.find("th", string=re.compile("DEM amplitude")))
    rows = [[td.get_text(strip=True) for td in tr.find_all("td")] for tr in table.find_all("tr")[1:]]
    assert len(rows) == len(want) >= 6
    for row in rows:
        e = want[(row[0], row[1])]
        assert row[2] == e["closure"]
        assert row[4].split()[0] == f"{e['dem']['amplitude']:.2f}"
        assert row[-1] == ("—" if "verdict" not in e else ("yes" if e["verdict"]["reproduces"] else "no"))


def test_a_band2d_folder_that_is_not_one_is_refused_in_one_line(tmp_path):
    from shearstudy.errors import ShearstudyError
    from shearstudy.report import check_band2d_dir

    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "results.json").write_text("{not json")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "results.json").write_text('{"cases": {}}')
    for d in (tmp_path / "missing", tmp_path / "bad", tmp_path / "other"):
        with pytest.raises(ShearstudyError, match="--band2d") as exc:
            check_band2d_dir(d)
        assert "\n" not in str(exc.value)


def test_report_shows_the_provenance_the_study_records(quick_study, quick_report):
    out, res = quick_study
    html, _ = quick_report
    soup = _text(html.read_text())
    rows = {tr.find_all("td")[0].get_text(strip=True): tr.find_all("td")[1].get_text(" ", strip=True)
            for tr in soup.find_all("tr") if len(tr.find_all("td")) == 2}
    assert rows["study folder"] == str(out.resolve())
    assert rows["seeds, rotational"] == ", ".join(map(str, res["cases"]["rotational"]["seeds"]))
    assert rows["kind"] == "quick study"
    # what the study does not record is shown as such, never left blank
    recorded = {**res, **(res.get("provenance") or {})}
    for row, keys in (("study command", ("command_line", "command")), ("git commit of the study", ("git_commit", "commit"))):
        given = next((recorded[k] for k in keys if recorded.get(k)), None)
        assert rows[row].startswith("not recorded") if given is None else str(given)[:20] in rows[row], row
    # one row per DEM run, with the command and start time from its run.json
    run_cells = [tr.get_text(" ", strip=True) for tr in soup.find_all("tr") if "seed" in tr.get_text() and "-m shearstudy" in tr.get_text()]
    n_runs = sum(len(d["seeds"]) for d in res["cases"].values())
    assert len(run_cells) >= n_runs
    info = json.loads((out / "runs" / "rotational-seed1" / "run.json").read_text())
    assert info["started"] in soup.get_text(" ")


def test_report_shows_progress_on_stderr(quick_report):
    _, p = quick_report
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("report: cell")]
    total = int(re.match(r"report: cell \d+/(\d+)", lines[-1]).group(1))
    assert [int(re.match(r"report: cell (\d+)/", ln).group(1)) for ln in lines] == list(range(1, total + 1))
    nb = nbformat.read(REPO / "shearstudy" / "data" / "report.ipynb", as_version=4)
    assert total == 1 + sum(c.cell_type == "code" for c in nb.cells)  # plus the injected STUDY_DIR cell
    assert "Traceback" not in p.stderr and "WARNING" not in p.stderr


@pytest.mark.full  # a second whole report (about 16 s)
def test_report_without_the_sensitivity_study_shows_nothing_for_it(quick_study, tmp_path):
    """The sensitivity study is committed reference material, copied only with `study --sensitivity`:
    a study folder without it gets no section, no heading, no placeholder."""
    out, _ = quick_study
    bare = tmp_path / "study"
    shutil.copytree(out, bare, ignore=shutil.ignore_patterns("sensitivity", "runs"))
    res = json.loads((bare / "results.json").read_text())
    res["runs"] = str(bare / "runs")  # a study moved without its run folders
    (bare / "results.json").write_text(json.dumps(res))
    html = tmp_path / "r.html"
    p = subprocess.run([SHEARSTUDY, "report", "--from", str(bare), "--out", str(html), "--quiet"], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stderr == ""  # --quiet
    text = _visible(_text(html.read_text()))
    # the word may appear only where the provenance quotes the command that made the study
    command = (res.get("provenance") or {}).get("command_line") or ""
    assert "sensitivity" not in " ".join(text.split()).replace(command, "").lower()
    assert "What controls the central cluster" not in text
    assert "Fig. 11" in text  # the committed calibration is still there, labelled as reference
    # the run folders were left behind: the provenance says so instead of failing
    assert f"recorded as '{bare / 'runs'}', not found from here" in text


def test_report_refuses_what_is_not_a_study_folder(quick_study, tmp_path):
    out, _ = quick_study
    cases = {
        "missing": (tmp_path / "nope", "does not exist"),
        "empty folder": (tmp_path, "holds no results.json"),
        "run folder": (out / "runs" / "rotational-seed1", "is a DEM run folder"),
        "a file": (out / "results.json", "is a file"),
    }
    for what, (path, says) in cases.items():
        p = subprocess.run([SHEARSTUDY, "report", "--from", str(path), "--out", str(tmp_path / "r.html")],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, what
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and says in lines[0] and "shearstudy study --out" in lines[0], (what, p.stderr)


def test_a_failing_notebook_cell_is_one_line_with_the_traceback_in_a_file(quick_study, tmp_path):
    out, _ = quick_study
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("## Broken section"),
                                         nbformat.v4.new_code_cell("raise RuntimeError('no such column in the study')")])
    path = tmp_path / "broken.ipynb"
    nbformat.write(nb, path)
    html = tmp_path / "r.html"
    p = subprocess.run([SHEARSTUDY, "report", "--from", str(out), "--out", str(html), "--notebook", str(path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2
    err = [ln for ln in p.stderr.splitlines() if not ln.startswith("report: cell")]
    assert len(err) == 1 and "Broken section" in err[0] and "no such column in the study" in err[0], p.stderr
    log = tmp_path / "r.html.error.txt"
    assert str(log) in err[0] and "RuntimeError" in log.read_text()
    assert not html.exists()
