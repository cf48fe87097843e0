"""The library's commands, ``uavmilp lib ...`` and ``uavmilp score``, for :mod:`uavmilp.cli`.

Each command lives in its module as ``add_parser(subparsers)`` and ``run(args)``;
this module only lists them, so that cli.py registers them in two lines. The
modules load when their command runs, so ``uavmilp --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
from typing import Any

_MODULES = {"lib": "library", "score": "score"}


def add_parsers(subparsers: Any) -> None:
    """Add every library command's parser."""
    for module in _MODULES.values():
        importlib.import_module(f".{module}", __package__).add_parser(subparsers)


def _runner(module: str) -> Any:
    def run(args: argparse.Namespace) -> int:
        status: int = importlib.import_module(f".{module}", __package__).run(args)
        return status

    return run


COMMANDS = {name: _runner(module) for name, module in _MODULES.items()}
"""Command name -> ``run(args) -> int``."""
