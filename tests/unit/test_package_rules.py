"""Rules of the package's structure, checked on its source: no import circle, theory never imports the DEM side,
and no measured constant retyped as a literal (measured numbers are read from shearstudy/data/calibration.json)."""

import ast
import re
from pathlib import Path

import pytest

import shearstudy
from shearstudy import calibration

PACKAGE = Path(shearstudy.__file__).resolve().parent


def _modules(root: Path = PACKAGE) -> dict[str, Path]:
    """Dotted name -> file of every module of the package in the folder ``root`` (a package is its __init__)."""
    out = {}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The package modules that ``name`` imports, at module level and inside functions alike (the whole tree).

    ``import a.b`` and ``from a import b`` with ``b`` a module import that module; ``from a import X`` with ``X``
    a name defined in ``a`` imports ``a`` itself, also when ``a`` is the importer's own package (taking a name
    from a package's face runs its ``__init__`` for that name).  Merely importing a submodule also runs its
    packages' ``__init__`` files first; that is not an edge here, or every package that lists its own
    submodules would be a circle.
    """
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]

    def module_of(dotted: str) -> str:
        while dotted and dotted not in known:
            dotted = dotted.rpartition(".")[0]
        return dotted

    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {module_of(a.name) for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                mod = ".".join(base[: len(base) - node.level + 1] + ([mod] if mod else []))
            for a in node.names:
                sub = f"{mod}.{a.name}"
                found.add(sub if sub in known else module_of(mod))
    return {m for m in found if m and m != name}


def _graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    mods = _modules(root)
    known = set(mods)
    return {name: _imports(name, path, known) for name, path in mods.items()}


def _circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``graph`` (its modules in order, the first repeated at the end), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_no_import_circle_anywhere_in_the_package():
    circle = _circle(_graph())
    assert circle is None, "import circle: " + " -> ".join(circle)


def _write_package(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        f = root / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return root / next(iter(files)).split("/")[0]


def test_the_circle_rule_sees_function_level_imports_and_names_taken_from_a_package_face(tmp_path):
    """The rule above is not vacuous: it finds a circle closed by an import inside a function, and one through a
    package's ``__init__`` whose registry imports a submodule that takes a name from the package's face (the
    shape measurements/ had); a protocol module of its own breaks the second."""
    inner = _write_package(tmp_path / "a", {"pk/__init__.py": "", "pk/b.py": "def f():\n    import pk.c\n",
                                             "pk/c.py": "from pk.b import f\n"})
    assert _circle(_graph(inner)) == ["pk.b", "pk.c", "pk.b"]
    face = {"pk/__init__.py": "class Base:\n    pass\n\ndef registry():\n    from pk import m\n    return [m.M]\n",
            "pk/m.py": "from pk import Base\n\nclass M(Base):\n    pass\n"}
    assert _circle(_graph(_write_package(tmp_path / "b", face))) == ["pk", "pk.m", "pk"]
    protocol = {"pk/__init__.py": "from pk.protocol import Base\n\ndef registry():\n    from pk import m\n"
                                  "    return [m.M]\n",
                "pk/protocol.py": "class Base:\n    pass\n",
                "pk/m.py": "from pk.protocol import Base\n\nclass M(Base):\n    pass\n"}
    assert _circle(_graph(_write_package(tmp_path / "c", protocol))) is None


def test_theory_never_imports_the_dem_side_and_the_base_modules_import_nothing_above_them():
    graph = _graph()
    for name, deps in graph.items():
        if name.startswith("shearstudy.theory"):
            assert not any(d.startswith("shearstudy.dem") for d in deps), (name, deps)
        if name in ("shearstudy.units", "shearstudy.paper", "shearstudy.contact", "shearstudy.errors"):
            allowed = {"shearstudy", "shearstudy.errors", "shearstudy.units", "shearstudy.paper"}
            assert deps <= allowed, (name, deps - allowed)
        if name.startswith("shearstudy.dem"):
            assert not any(d.startswith(("shearstudy.study", "shearstudy.theory", "shearstudy.report"))
                           for d in deps), (name, deps)


def _measured_literals() -> dict[float, str]:
    """Every measured number of the shipped calibration at the precisions one would retype it: 3–4 decimals
    for the restitutions (two would also match plot coordinates like 0.92), 2–4 for the cooling ratios."""
    cal = calibration.load()
    values = {"e_pp": (cal.e_pp.value, (3, 4)), "e_pw": (cal.e_pw.value, (3, 4)),
              "cooling mu=0": (cal.cooling_ratio(0.0).value, (2, 3, 4)),
              "cooling mu=0.2": (cal.cooling_ratio(0.2).value, (2, 3, 4))}
    out = {}
    for name, (v, digits) in values.items():
        for d in digits:
            out[round(v, d)] = name
    return out


def test_no_measured_constant_is_retyped_in_the_package():
    measured = _measured_literals()
    hits = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, float) and node.value in measured:
                hits.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: {node.value} "
                            f"(measured {measured[node.value]}: read it with shearstudy.calibration)")
    assert not hits, "\n".join(hits)


def test_the_rule_would_catch_a_retyped_cooling_ratio():
    """The check above is not vacuous: the rounded cooling ratio the old study retyped is among the literals."""
    measured = _measured_literals()
    cal = calibration.load()
    assert round(cal.cooling_ratio(0.0).value, 2) in measured
    src = f"COOLING = {round(cal.cooling_ratio(0.2).value, 2)!r}"
    node = ast.parse(src).body[0].value
    assert isinstance(node, ast.Constant) and node.value in measured


# What a user reads cites what a user has: the project's docs/, the paper, the analysis/ results; never the
# developers' shared notes or issue numbers (an installed package's user has neither).
PRIVATE = re.compile(r"physics-notes|lammps-notes|\.\./shared|\bissue \d+\b|\bissues? #\d+", re.IGNORECASE)


def _user_facing_files() -> list[Path]:
    from repo_paths import REPO

    files = [p for p in PACKAGE.rglob("*") if p.suffix in (".py", ".ipynb", ".toml", ".md")]
    # the checkout's README, docs and committed results (the package itself may be installed elsewhere)
    return files + [REPO / "README.md", *(REPO / "docs").glob("*.md"), *(REPO / "analysis").rglob("*.md")]


def test_user_facing_text_cites_no_private_note_or_issue_number():
    hits = [f"{p}:{i}: {line.strip()[:100]}" for p in _user_facing_files()
            for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1) if PRIVATE.search(line)]
    assert not hits, "\n".join(hits)


def test_the_citation_rule_would_catch_a_note_reference():
    assert PRIVATE.search("corrected (physics-notes §2)") and PRIVATE.search("as in issue 9")
    assert not PRIVATE.search("corrected (docs/physics.md §2)")
