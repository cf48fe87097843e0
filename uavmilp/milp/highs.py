"""Making highspy instances quietly."""

from __future__ import annotations

import os
import sys

import highspy


def new_highs() -> highspy.Highs:
    """A Highs instance with output off. HiGHS prints a banner on stdout when
    the first instance of a process is made, which would spoil ``--json``, so
    file descriptor 1 points at /dev/null meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    h.setOptionValue("output_flag", False)
    return h
