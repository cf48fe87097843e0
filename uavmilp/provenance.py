"""The code state that makes a result: which uavmilp source computed it.

Two runs are comparable when the package source that computed them is the
same; commits that touch only docs, tests, benchmark configs or committed
results do not change a number. So, from a git checkout, the state names the
last commit that changed ``uavmilp/`` (not ``HEAD``: committing regenerated
results must not make those very rows stale), plus ``-dirty-<hash>`` of the
uncommitted changes under ``uavmilp/`` when there are any. Outside a checkout
(an installed package) it is a hash of the package's source files.

Formats: ``0.1.0+g<12 hex>``, ``0.1.0+g<12 hex>-dirty-<12 hex>``,
``0.1.0+src-<12 hex>``.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import subprocess
from pathlib import Path

from . import __version__

_PACKAGE = Path(__file__).resolve().parent
# Variables that would point git at another repository than the package's own.
_GIT_ENV_DROP = ("GIT_DIR", "GIT_WORK_TREE", "GIT_INDEX_FILE", "GIT_OBJECT_DIRECTORY", "GIT_COMMON_DIR")


@functools.cache
def code_state() -> str:
    """The code state of the imported uavmilp (computed once per process).

    Returns
    -------
    str
        ``<version>+g<commit>`` from a clean checkout, ``<version>+g<commit>-dirty-<hash>``
        when ``uavmilp/`` has uncommitted changes, ``<version>+src-<hash>`` otherwise.
    """
    return _git_state(_PACKAGE) or f"{__version__}+src-{source_hash(_PACKAGE)}"


def source_hash(package_dir: str | os.PathLike[str]) -> str:
    """Hash of the ``.py`` files under a package directory (path and content).

    Parameters
    ----------
    package_dir
        The package directory (the one holding ``__init__.py``).

    Returns
    -------
    str
        12 hex digits of a SHA-256 over the sorted relative paths and bytes.
    """
    root = Path(package_dir)
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def _git(root: Path, *args: str) -> bytes | None:
    env = {k: v for k, v in os.environ.items() if k not in _GIT_ENV_DROP}
    try:
        # --no-optional-locks: never take index.lock (another git may be running in this checkout).
        out = subprocess.run(
            ["git", "--no-optional-locks", "-C", str(root), *args],
            capture_output=True,
            env=env,
            timeout=30,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout


def _git_state(package: Path) -> str | None:
    """The checkout state, or None when the package is not in a git work tree of its own."""
    root = package.parent
    if not (root / ".git").exists():  # a directory, or a file in a linked worktree
        return None
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top.decode().strip()).resolve() != root.resolve():
        return None
    rel = package.name
    commit = (_git(root, "log", "-1", "--format=%H", "--", rel) or b"").decode().strip()
    diff = _git(root, "diff", "HEAD", "--binary", "--", rel)
    untracked = _git(root, "ls-files", "--others", "--exclude-standard", "-z", "--", rel)
    if not commit or diff is None or untracked is None:
        return None
    h = hashlib.sha256(diff)
    extra = sorted(
        p for p in untracked.decode().split("\0") if p and "__pycache__" not in p and not p.endswith((".pyc", ".pyo"))
    )
    for p in extra:
        h.update(p.encode() + b"\0")
        with contextlib.suppress(OSError):  # gone since git listed it
            h.update((root / p).read_bytes() + b"\0")
    state = f"{__version__}+g{commit[:12]}"
    return f"{state}-dirty-{h.hexdigest()[:12]}" if diff or extra else state
