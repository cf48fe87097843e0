"""Small documented fixtures shared by several test files."""

from __future__ import annotations

# The smallest valid slotted instance file as a mapping: 2 subareas, T = 6, E = 5,
# every cover and move costs 1, one charge slot. Tests change one key at a time.
TINY_INSTANCE_DATA = {
    "format": "uavmilp-instance/1",
    "name": "tiny",
    "subareas": 2,
    "horizon": 6,
    "battery": 5,
    "cover_energy": 1,
    "move_energy": 1,
    "charge_slots": 1,
}
