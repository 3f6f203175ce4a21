"""How a committed result of an analysis or benchmark script records what made it, and how it is written.

Every script under ``analysis/`` writes its numbers as ``<stem>.json`` (with ``made_by``: the exact command and
the package version) beside a readable ``<stem>.md``; these two functions are that convention, once.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Callable

from shearstudy import __version__


def made_by(script: str, argv: list[str] | None = None) -> dict:
    """The command that made a result, ``python SCRIPT ARGS`` (``argv`` None: this process's own arguments), and
    the package version."""
    return {"command": " ".join(["python", script, *(argv if argv is not None else sys.argv[1:])]),
            "version": __version__}


def write(stem: Path, res: dict, text: str, default: Callable | None = None) -> str:
    """Write ``stem``.json (``res``, indent 1; ``default`` as for :func:`json.dumps`) and ``stem``.md (``text``),
    making the folder; return ``text``."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_name(stem.name + ".json").write_text(json.dumps(res, indent=1, default=default) + "\n")
    stem.with_name(stem.name + ".md").write_text(text + "\n")
    return text
