"""``python -m uavmilp``: the same command line as ``uavmilp``."""

from .cli import main

raise SystemExit(main())
