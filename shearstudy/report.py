"""Execute the report notebook headless on a study folder and export it as one self-contained, offline HTML page.

``render(study_dir, out_html)`` reads the shipped notebook ``shearstudy/data/report.ipynb``, puts a first cell
``STUDY_DIR = "<study_dir>"`` (and ``BAND2D_DIR``, the committed band-undulation results when asked for) in front of it, executes it with nbclient on a kernel of the *current*
environment (reporting each executed cell on stderr), and writes HTML with nbconvert through
:data:`TEMPLATE`: the lab template without require.js, MathJax, mermaid or widget scripts (the page makes no
network request at all; the figures are PNG outputs embedded as data URIs), every code cell folded into a
``<details>`` toggle, and a table of contents built from the page's headings.  The executed notebook can be
kept too (``keep_notebook``).

:func:`provenance` gathers what the study folder and its DEM run folders record about how they were made
(the notebook shows it); anything not recorded is shown as "not recorded".

The kernel: if the ``python3`` kernelspec already runs ``sys.executable`` it is used; otherwise a
kernelspec for ``sys.executable`` is written to a temporary Jupyter data directory (nothing is installed
into the user's Jupyter paths), so a headless run never picks up another environment's Python.
"""

from __future__ import annotations

import html as html_mod
import json
import os
import re
import sys
import tempfile
import time
from importlib import metadata, resources
from pathlib import Path

from shearstudy.errors import ShearstudyError

NOTEBOOK = Path(str(resources.files("shearstudy").joinpath("data/report.ipynb")))  # shipped in the package
KERNEL_NAME = "shearstudy-current-env"
NOT_RECORDED = "not recorded"

#: nbconvert template: JupyterLab's look, no script from anywhere, code folded into <details>
TEMPLATE = r"""{%- extends 'index.html.j2' -%}
{%- block html_head_js -%}{%- endblock html_head_js -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{%- block jupyter_widgets -%}{%- endblock jupyter_widgets -%}
{%- block html_head_css -%}
<style type="text/css">
body.jp-Notebook { max-width: 1700px; margin: 0 auto; }
nav#toc { border: 1px solid #d0d7de; border-radius: 6px; background: #f6f8fa; padding: 0.6em 1.4em;
          margin: 1em 0 1.5em 0; font-size: 0.95em; }
nav#toc > strong { display: block; margin-bottom: 0.3em; }
nav#toc ul { margin: 0.1em 0; padding-left: 1.3em; }
nav#toc li.toc-h3 { margin-left: 1.3em; font-size: 0.93em; }
details.ss-code { margin: 0.2em 0; }
details.ss-code > summary { cursor: pointer; color: #57606a; font-size: 0.8em; font-family: var(--jp-code-font-family); }
details.ss-code[open] > summary { margin-bottom: 0.3em; }
.jp-RenderedHTMLCommon table { font-size: 0.85em; }
.jp-RenderedHTMLCommon td { vertical-align: top; }
.jp-OutputArea-output img { max-width: 100%; height: auto; }
</style>
{%- endblock html_head_css -%}
{% block input_group -%}
<details class="ss-code"><summary>code</summary>
{{ super() }}
</details>
{%- endblock input_group %}
"""

# an address that a browser would fetch (not an <a href> the reader may follow)
_FETCHED = re.compile(r"<(?:script|link|img|iframe|source|video|audio|embed|object)\b[^>]*\b(?:src|href|data)\s*=\s*"
                      r"[\"']?\s*(?:https?:)?//", re.I)
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


# -- the kernel --------------------------------------------------------------------------------------------
def _python3_is_current() -> bool:
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        spec = KernelSpecManager().get_kernel_spec("python3")
    except NoSuchKernel:
        return False
    exe = spec.argv[0] if spec.argv else ""
    return exe in ("python", "python3", "{python}") or Path(exe).resolve() == Path(sys.executable).resolve()


def kernel_for_current_env(tmp: Path) -> str:
    """A kernel name that runs this interpreter (see the module docstring)."""
    if _python3_is_current():
        return "python3"
    kdir = tmp / "kernels" / KERNEL_NAME
    kdir.mkdir(parents=True, exist_ok=True)
    spec = {"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            "display_name": f"shearstudy ({sys.executable})", "language": "python"}
    (kdir / "kernel.json").write_text(json.dumps(spec))
    os.environ["JUPYTER_PATH"] = os.pathsep.join([str(tmp)] + [p for p in os.environ.get("JUPYTER_PATH", "").split(os.pathsep) if p])
    return KERNEL_NAME


# -- what the study folder is ------------------------------------------------------------------------------
def check_study_dir(study_dir) -> Path:
    """The study folder as an absolute path, or a :class:`ShearstudyError` naming what it is instead."""
    p = Path(study_dir)
    want = "--from takes a study folder written by `shearstudy study --out DIR`"
    if not p.exists():
        raise ShearstudyError(f"{p} does not exist; {want}")
    if not p.is_dir():
        raise ShearstudyError(f"{p} is a file, not a folder; {want}")
    if (p / "results.json").is_file():
        try:
            data = json.loads((p / "results.json").read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ShearstudyError(f"{p / 'results.json'} is not valid JSON ({exc}); rerun `shearstudy study --out {p}`") from None
        if not isinstance(data, dict) or "cases" not in data or "config" not in data:
            raise ShearstudyError(f"{p / 'results.json'} is not a study's results (no 'cases'/'config'); {want}")
        return p.resolve()
    if (p / "scene.toml").exists() or (p / "summary.json").exists():
        raise ShearstudyError(f"{p} is a DEM run folder (from `shearstudy run`), not a study folder; {want}")
    if any(p.glob("*/statepoint.json")):
        raise ShearstudyError(f"{p} is a sweep folder (from `shearstudy sweep`), not a study folder; {want}")
    raise ShearstudyError(f"{p} holds no results.json; {want}")


def check_band2d_dir(band2d_dir) -> Path:
    """The folder of the band-undulation results (the repository's ``analysis/band2d``) as an absolute path, or
    a :class:`ShearstudyError` naming what is missing."""
    p = Path(band2d_dir)
    want = "--band2d takes the folder of analysis/band2d/results.py's output (analysis/band2d in the repository)"
    f = p / "results.json"
    if not f.is_file():
        raise ShearstudyError(f"{p} holds no results.json; {want}")
    try:
        data = json.loads(f.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ShearstudyError(f"{f} is not valid JSON ({exc}); {want}") from None
    if not isinstance(data, dict) or "L" not in data or "units" not in data:
        raise ShearstudyError(f"{f} is not the band-undulation results (no 'L'/'units'); {want}")
    return p.resolve()


def band2d(band2d_dir) -> dict:
    """The committed band-undulation results for the report: ``results`` (results.json), ``side_by_side`` and
    ``summary`` (those sections of results.md, as written from the same numbers), ``figure`` (band2d.png or None)."""
    p = check_band2d_dir(band2d_dir)
    md = (p / "results.md").read_text() if (p / "results.md").is_file() else ""

    def section(title: str) -> str:
        m = re.search(r"^## " + re.escape(title) + r"[^\n]*\n(.*?)(?=^## |\Z)", md, flags=re.M | re.S)
        return m.group(1).strip() if m else ""

    fig = p / "band2d.png"
    return {"results": json.loads((p / "results.json").read_text()), "side_by_side": section("Side by side"),
            "summary": section("Summary"), "figure": fig if fig.is_file() else None}


# -- provenance --------------------------------------------------------------------------------------------
def _read_json(p: Path) -> dict:
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return {}


def _first(d: dict, *keys):
    for k in keys:
        if d.get(k) not in (None, ""):
            return d[k]
    return None


def _runs_root(study: Path, runs: str | None) -> Path | None:
    """Where the study's DEM runs are: as recorded (absolute), else relative to the study folder or the
    current directory (the study records --runs as it was given)."""
    if not runs:
        return None
    p = Path(runs)
    for cand in ([p] if p.is_absolute() else [study / p, study.parent / p, Path.cwd() / p]):
        if cand.is_dir():
            return cand
    return None


def _run_row(folder: Path, label: str) -> dict:
    import tomllib

    info = _read_json(folder / "run.json")
    summ = _read_json(folder / "summary.json")
    seed = NOT_RECORDED
    try:
        seed = str(tomllib.loads((folder / "scene.toml").read_text()).get("time", {}).get("seed", NOT_RECORDED))
    except (OSError, ValueError):
        pass
    return {"run": label, "folder": str(folder), "seed": seed,
            "started": info.get("started") or NOT_RECORDED,
            "command": info.get("command_line") or NOT_RECORDED,
            "shearstudy": info.get("shearstudy_version") or summ.get("version") or NOT_RECORDED,
            "LAMMPS": _first(info, "lammps_version", "lammps") or NOT_RECORDED,
            "git commit": _first(info, "git_commit", "commit") or NOT_RECORDED,
            "python": info.get("python") or NOT_RECORDED, "host": info.get("host") or NOT_RECORDED,
            "ranks × threads": f"{info.get('np', '?')} × {info.get('threads', '?')}" if info else NOT_RECORDED,
            "status": summ.get("status") or NOT_RECORDED,
            "t_end [2σ/U]": f"{summ['t_end']:g}" if isinstance(summ.get("t_end"), (int, float)) else NOT_RECORDED}


def _recorded_row(info: dict, label: str, seed) -> dict:
    """A run row from the provenance the study copied into results.json (its folder is not here)."""
    return {"run": label, "folder": NOT_RECORDED + " (folder not found; from results.json)", "seed": str(seed),
            "started": info.get("started") or NOT_RECORDED, "command": info.get("command_line") or NOT_RECORDED,
            "shearstudy": info.get("shearstudy_version") or NOT_RECORDED,
            "LAMMPS": _first(info, "lammps_version", "lammps") or NOT_RECORDED,
            "git commit": _first(info, "git_commit", "commit") or NOT_RECORDED,
            "python": info.get("python") or NOT_RECORDED, "host": info.get("host") or NOT_RECORDED,
            "ranks × threads": NOT_RECORDED, "status": info.get("status") or NOT_RECORDED,
            "t_end [2σ/U]": NOT_RECORDED}


def _installed(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "not installed"


def provenance(study_dir) -> dict:
    """What the study folder and its run folders record about how they were made.

    Returns ``{"study": [(item, value)], "runs": [row dicts], "missing": [item]}``; ``missing`` lists what
    the study does not record.  Nothing here runs or imports LAMMPS.
    """
    from shearstudy import __version__

    study = Path(study_dir)
    res = _read_json(study / "results.json")
    prov = res.get("provenance") or {}
    rec = {**res, **prov}
    rows, missing = [], []

    def item(name, value, fallback=None):
        if value in (None, "", []):
            missing.append(name)
            value = NOT_RECORDED + (f" ({fallback})" if fallback else "")
        rows.append((name, value if isinstance(value, str) else json.dumps(value)))

    mtime = (study / "results.json").stat().st_mtime if (study / "results.json").exists() else None
    item("study folder", str(study.resolve()))
    item("study command", _first(rec, "command_line", "command"))
    item("study date", _first(rec, "date", "created", "started"),
         time.strftime("results.json last written %Y-%m-%d %H:%M:%S %z", time.localtime(mtime)) if mtime else None)
    item("shearstudy version of the study", _first(rec, "shearstudy_version", "version"))
    item("git commit of the study", _first(rec, "git_commit", "commit"))
    if rec.get("git_dirty") is not None:
        item("uncommitted changes in that checkout", "yes" if rec["git_dirty"] else "no")
    if rec.get("libraries"):
        item("numerical libraries", ", ".join(f"{k} {v}" for k, v in rec["libraries"].items() if v))
    item("run folders of the study", rec.get("runs_folder"))
    item("LAMMPS version of the study", _first(rec, "lammps_version", "lammps"))
    item("kind", ("quick" if res.get("quick") else "full") + " study" if "quick" in res else None)
    cfg = res.get("config") or {}
    for c, d in (res.get("cases") or {}).items():
        item(f"seeds, {c}", ", ".join(str(s) for s in d.get("seeds", [])) or None)
    item("scene overrides", ", ".join(f"{k} = {v}" for k, v in (cfg.get("overrides") or {}).items()) or None)
    root = _runs_root(study, res.get("runs"))
    item("DEM run folders", (str(root) if root else None), f"recorded as {res.get('runs')!r}, not found from here"
         if res.get("runs") else None)
    runs = []
    recorded_runs = prov.get("runs") if isinstance(prov.get("runs"), dict) else {}
    for c, d in (res.get("cases") or {}).items():
        for s in d.get("seeds", []):
            f = root / f"{c}-seed{s}" if root is not None else None
            if f is not None and f.is_dir():
                runs.append(_run_row(f, f"{c} seed {s}"))
            elif f"{c}-seed{s}" in recorded_runs:  # the folder is gone, but the study kept its provenance
                runs.append(_recorded_row(recorded_runs[f"{c}-seed{s}"], f"{c} seed {s}", s))
    for U in (res.get("usweep") or {}).get("U", []):
        for base in [study / "runs"] + ([root] if root else []):
            f = base / f"usweep-U{U:g}"
            if f.is_dir():
                runs.append(_run_row(f, f"U sweep, U = {U:g}"))
                break
    lammps = sorted({r["LAMMPS"] for r in runs} - {NOT_RECORDED})
    if not lammps and "LAMMPS version of the study" in missing:
        rows.append(("LAMMPS installed now (not necessarily the one that ran)", _installed("lammps")))
    cal = _read_json(study / "calibration.json")
    for k in ("contact", "cooling"):
        mb = (cal.get(k) or {}).get("made_by") or {}
        if mb:
            rows.append((f"committed calibration ({k})", f"{mb.get('command', NOT_RECORDED)}; shearstudy "
                         f"{mb.get('version', NOT_RECORDED)}, {mb.get('collected', NOT_RECORDED)}"))
    rows.append(("this report rendered", time.strftime("%Y-%m-%d %H:%M:%S %z") + f" by shearstudy {__version__} "
                 f"(Python {sys.version.split()[0]}, nbclient {_installed('nbclient')}, nbconvert {_installed('nbconvert')})"))
    for r in runs:
        for k in ("LAMMPS", "git commit"):
            if r[k] == NOT_RECORDED and f"{k} of each run" not in missing:
                missing.append(f"{k} of each run")
    return {"study": rows, "runs": runs, "missing": missing}


# -- HTML ------------------------------------------------------------------------------------------------
def _slug(text: str, taken: set) -> str:
    base = re.sub(r"[^\w\-]+", "-", text.strip(), flags=re.UNICODE).strip("-").lower() or "section"
    slug, i = base, 2
    while slug in taken:
        slug, i = f"{base}-{i}", i + 1
    taken.add(slug)
    return slug


def add_toc(page: str) -> str:
    """Insert a table of contents (h2 and h3 headings, ids added where missing) after the first h1."""
    from bs4 import BeautifulSoup

    soup = BeautifulSoup(page, "html.parser")
    main = soup.find("main") or soup.body
    heads = main.find_all(["h1", "h2", "h3"]) if main else []
    taken = {h.get("id") for h in heads if h.get("id")}
    nav = soup.new_tag("nav", id="toc")
    title = soup.new_tag("strong")
    title.string = "Contents"
    nav.append(title)
    ul = soup.new_tag("ul")
    nav.append(ul)
    for h in heads:
        for a in h.find_all("a", class_="anchor-link"):
            a.decompose()
        if not h.get("id"):
            h["id"] = _slug(h.get_text(), taken)
        if h.name == "h1":
            continue
        li = soup.new_tag("li", attrs={"class": f"toc-{h.name}"})
        a = soup.new_tag("a", href=f"#{h['id']}")
        a.string = h.get_text(" ", strip=True)
        li.append(a)
        ul.append(li)
    first = main.find("h1") if main else None
    if first is not None:
        first.insert_after(nav)
    elif main is not None:
        main.insert(0, nav)
    return str(soup)


def to_html(nb, title: str) -> str:
    """The executed notebook as one offline page (:data:`TEMPLATE`, table of contents)."""
    from nbconvert import HTMLExporter
    from nbconvert.preprocessors import TagRemovePreprocessor

    nb.metadata["title"] = title
    exporter = HTMLExporter(template_name="lab", exclude_input_prompt=True, exclude_output_prompt=True)
    exporter.raw_template = TEMPLATE
    # the injected STUDY_DIR cell is plumbing (the provenance table names the folder)
    exporter.register_preprocessor(TagRemovePreprocessor(remove_cell_tags={"injected-parameters"}, enabled=True),
                                   enabled=True)
    body, _ = exporter.from_notebook_node(nb)
    page = add_toc(body)
    fetched = _FETCHED.search(page)
    if fetched:  # the page must stand alone: a template change that loads something is a bug here
        raise ShearstudyError(f"the report would load {fetched.group(0)[:120]!r} from the network")
    return page


def _cell_title(nb, index: int) -> str:
    """What cell ``index`` is, for progress and error messages: its leading comment, else the heading above."""
    cell = nb.cells[index]
    if "injected-parameters" in cell.metadata.get("tags", []):
        return "study folder"
    first = cell.source.lstrip().splitlines()[0] if cell.source.strip() else ""
    if cell.cell_type == "code" and first.startswith("#"):
        return first.lstrip("# ").split(":")[0].strip()
    for c in reversed(nb.cells[:index + 1]):
        if c.cell_type == "markdown":
            for line in c.source.splitlines():
                if line.startswith("##"):
                    return line.lstrip("#").strip()
    return "setup"


def render(study_dir, out_html, notebook=NOTEBOOK, timeout: int = 900, keep_notebook: bool = False,
           progress=None, band2d_dir=None) -> dict:
    """Execute ``notebook`` on ``study_dir`` and write ``out_html``; returns {html, seconds, kernel, cells}.

    ``band2d_dir``: also show the committed band-undulation results of that folder (:func:`band2d`), labelled
    as reference results, not this study's.

    ``progress(done, total, title)`` is called after each executed code cell (the CLI prints it on stderr).
    A failing cell raises :class:`ShearstudyError` with one line; the full traceback is written beside the
    HTML (``<out>.error.txt``)."""
    import nbformat
    from nbclient import NotebookClient
    from traitlets.config import Config
    from nbclient.exceptions import CellExecutionError

    study_dir, out_html, notebook = check_study_dir(study_dir), Path(out_html), Path(notebook)
    band2d_dir = check_band2d_dir(band2d_dir) if band2d_dir is not None else None
    if not notebook.is_file():
        raise ShearstudyError(f"report notebook not found: {notebook} (--notebook takes an .ipynb file)")
    if out_html.is_dir():
        raise ShearstudyError(f"--out {out_html} is a folder; give the HTML file to write, e.g. {out_html / 'report.html'}")
    try:
        nb = nbformat.read(notebook, as_version=4)
    except Exception as exc:  # nbformat raises several kinds for a file that is not a notebook
        raise ShearstudyError(f"{notebook} is not a Jupyter notebook ({type(exc).__name__}: {exc})") from None
    cell = nbformat.v4.new_code_cell(f"STUDY_DIR = {str(study_dir)!r}  # injected by shearstudy report\n"
                                     f"BAND2D_DIR = {None if band2d_dir is None else str(band2d_dir)!r}")
    cell.metadata["tags"] = ["injected-parameters"]
    nb.cells.insert(0, cell)
    code = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    t0 = time.perf_counter()
    old_path = os.environ.get("JUPYTER_PATH")
    with tempfile.TemporaryDirectory(prefix="shearstudy-kernel-") as tmp:
        kernel = kernel_for_current_env(Path(tmp))
        # ipc: the kernel talks over Unix sockets in the temporary folder, not TCP on localhost
        config = Config()
        config.KernelManager.transport = "ipc"
        config.KernelManager.ip = str(Path(tmp) / "kernel-ipc")

        def executed(cell, cell_index, execute_reply=None, **_):
            if progress is not None:
                progress(code.index(cell_index) + 1 if cell_index in code else cell_index, len(code),
                         _cell_title(nb, cell_index))

        client = NotebookClient(nb, config=config, timeout=timeout, kernel_name=kernel,
                                resources={"metadata": {"path": str(study_dir)}}, on_cell_executed=executed)
        try:
            client.execute()
        except CellExecutionError as exc:
            failed = next((i for i in code if any(o.get("output_type") == "error" for o in nb.cells[i].get("outputs", []))),
                          None)
            err = _ANSI.sub("", str(exc))
            log = out_html.with_name(out_html.name + ".error.txt")
            log.parent.mkdir(parents=True, exist_ok=True)
            log.write_text(err)
            last = next((ln.strip() for ln in reversed(err.splitlines()) if ln.strip()), "")
            where = f" in cell {code.index(failed) + 1}/{len(code)} ({_cell_title(nb, failed)})" if failed is not None else ""
            raise ShearstudyError(f"the report notebook failed on {study_dir}{where}: {last[:300]}; "
                                  f"full traceback in {log}") from None
        finally:
            if old_path is None:
                os.environ.pop("JUPYTER_PATH", None)
            else:
                os.environ["JUPYTER_PATH"] = old_path
    seconds = time.perf_counter() - t0
    res = json.loads((study_dir / "results.json").read_text())
    title = (f"shearstudy report: {'quick' if res.get('quick') else 'full'} study, folder {study_dir.name} "
             "(Saitoh & Hayakawa 2007, sheared 2D granular gas)")
    page = to_html(nb, title)
    out_html.parent.mkdir(parents=True, exist_ok=True)
    out_html.write_text(page)
    if keep_notebook:
        nbformat.write(nb, out_html.with_suffix(".ipynb"))
    return {"html": str(out_html), "seconds": seconds, "kernel": kernel, "cells": len(code)}


def markdown_table(header, rows) -> str:
    """Rows of strings as a Markdown table (``|`` escaped, no line breaks inside a cell)."""
    def cell(v):
        return html_mod.escape(str(v), quote=False).replace("|", "\\|").replace("\n", " ")

    return "\n".join(["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
                     + ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows])
