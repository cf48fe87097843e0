"""``python -m uavmilp``: the same command line as ``uavmilp``."""

from .cli import console_main

console_main()
