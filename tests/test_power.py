"""Power formulas against values worked out by hand."""

from __future__ import annotations

import math

import pytest

from uavmilp import power


def test_hover_power_by_hand():
    # 10.5 kg -> weight 103.005 N, one rotor 25.75125 N; 25.75125^1.5 = 130.6779;
    # sqrt(2 * 1.225 * 0.4) = 0.98995; 4 * 130.6779 / 0.98995 = 528.02; + 150 W.
    p = power.hover_power_w(10.5, 1.225, 0.4, 150.0)
    assert p == pytest.approx(678.02, abs=0.05)


def test_hover_power_scales_with_mass_to_the_three_halves():
    a = power.hover_power_w(2.0, 1.225, 0.1, 0.0)
    b = power.hover_power_w(8.0, 1.225, 0.1, 0.0)
    assert b / a == pytest.approx(8.0)


def test_travel_power_by_hand():
    # (2 + 8.5) kg * 43.2 km/h / (370 * 0.5 * 3) = 453.6 / 555 = 0.817297 kW; + 0.15 kW
    p = power.travel_power_w(2.0, 8.5, 12.0, 0.5, 150.0, 3.0)
    assert p == pytest.approx(967.297, abs=1e-3)


def test_los_probability_by_hand():
    # theta = alpha: P = 1 / (1 + alpha)
    assert power.los_probability(9.61, 9.61, 0.16) == pytest.approx(1 / 10.61)
    assert power.los_probability(90.0, 9.61, 0.16) == pytest.approx(1 / (1 + 9.61 * math.exp(-0.16 * 80.39)))


def test_free_space_loss_by_hand():
    # 4 pi * 2e9 * 100 / c = 8383.3; 20 log10 = 78.47 dB
    assert power.free_space_loss_db(100.0, 2e9) == pytest.approx(78.468, abs=1e-3)


def test_mean_path_loss_is_between_los_and_nlos():
    loss = power.mean_path_loss_db(100.0, 100.0, 2e9, 9.61, 0.16, 1.0, 20.0)
    fs = power.free_space_loss_db(math.hypot(100, 100), 2e9)
    p = power.los_probability(45.0, 9.61, 0.16)
    assert loss == pytest.approx(p * (fs + 1) + (1 - p) * (fs + 20))
    assert fs + 1 < loss < fs + 20


def test_transmit_power_and_units():
    assert power.transmit_power_dbm(-90.0, 100.0) == 10.0
    assert power.dbm_to_w(30.0) == pytest.approx(1.0)
    assert power.dbm_to_w(0.0) == pytest.approx(1e-3)
