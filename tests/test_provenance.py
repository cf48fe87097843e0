"""Code states: a checkout's commit (and a hash of uncommitted changes), or a source hash."""

from __future__ import annotations

from pathlib import Path

import uavmilp
from uavmilp.provenance import code_state, source_hash


def test_code_state_names_the_version():
    state = code_state()
    assert state.startswith(uavmilp.__version__ + "+")
    assert "+g" in state or "+src-" in state


def test_source_hash_follows_the_content(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("x = 1\n")
    first = source_hash(pkg)
    assert first == source_hash(pkg) and len(first) == 12
    (pkg / "__init__.py").write_text("x = 2\n")
    assert source_hash(pkg) != first
    (pkg / "__pycache__").mkdir()
    (pkg / "__pycache__" / "junk.py").write_text("ignored\n")
    second = source_hash(pkg)
    (pkg / "__pycache__" / "junk.py").write_text("still ignored\n")
    assert source_hash(pkg) == second


def test_installed_package_hash_is_stable():
    assert source_hash(Path(uavmilp.__file__).parent) == source_hash(Path(uavmilp.__file__).parent)
