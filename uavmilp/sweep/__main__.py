"""``python -m uavmilp.sweep FILE``: write the results-column table into FILE (docs/benchmarking.md).

The table sits between the two marker comments in FILE; it is made from
`uavmilp.sweep.rows.COLUMN_TABLE`, so a new column is one entry there.
"""

from __future__ import annotations

import sys

from .rows import write_docs_table

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m uavmilp.sweep docs/benchmarking.md")
    write_docs_table(sys.argv[1])
