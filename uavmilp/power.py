"""UAV power models of the paper's §IV, as pure functions with units in names.

Hover: Wannberg's momentum-theory formula (paper eq. 3). Travel: D'Andrea's
formula (paper eq. 4). Transmission: Mozaffari et al.'s air-to-ground path
loss (paper eqs. 5-9).

The functions do not check their inputs: `uavmilp.physical` keeps every input
in a range (``RANGES``, ``RADIO_RANGES``, docs/limits.md) where each result is
finite, e.g. a carrier or a distance of 0 would make the path loss log(0).
"""

from __future__ import annotations

import math

GRAVITY_M_S2 = 9.81
SPEED_OF_LIGHT_M_S = 299_792_458.0


def hover_power_w(
    total_mass_kg: float,
    air_density_kg_m3: float,
    rotor_area_m2: float,
    electronics_power_w: float,
    rotors: int = 4,
) -> float:
    """Hover power of a multirotor (paper eq. 3).

    P = rotors * T_h^(3/2) / sqrt(2 * rho * S) + p, where T_h is the thrust of
    one rotor in N (the weight divided by the number of rotors), rho the air
    density and S one rotor's swept area.
    """
    thrust_per_rotor_n = total_mass_kg * GRAVITY_M_S2 / rotors
    return rotors * thrust_per_rotor_n**1.5 / math.sqrt(2.0 * air_density_kg_m3 * rotor_area_m2) + electronics_power_w


def travel_power_w(
    payload_mass_kg: float,
    vehicle_mass_kg: float,
    speed_m_s: float,
    efficiency: float,
    electronics_power_w: float,
    lift_to_drag: float = 3.0,
) -> float:
    """Forward-flight power after D'Andrea (paper eq. 4).

    P[kW] = (m_p + m_v) * v[km/h] / (370 * eta * r) + p[kW]; returned in W.
    """
    speed_km_h = speed_m_s * 3.6
    kw = (payload_mass_kg + vehicle_mass_kg) * speed_km_h / (370.0 * efficiency * lift_to_drag)
    return kw * 1000.0 + electronics_power_w


def los_probability(elevation_deg: float, alpha: float, beta: float) -> float:
    """P(LOS) = 1 / (1 + alpha * exp(-beta * (theta_deg - alpha))) (paper eq. 7)."""
    return 1.0 / (1.0 + alpha * math.exp(-beta * (elevation_deg - alpha)))


def free_space_loss_db(distance_m: float, carrier_hz: float) -> float:
    """20 log10(4 pi f_c d / c), the common term of paper eqs. 8 and 9."""
    return 20.0 * math.log10(4.0 * math.pi * carrier_hz * distance_m / SPEED_OF_LIGHT_M_S)


def mean_path_loss_db(
    radius_m: float,
    altitude_m: float,
    carrier_hz: float,
    alpha: float,
    beta: float,
    xi_los_db: float,
    xi_nlos_db: float,
) -> float:
    """Average path loss to a user at the cell edge (paper eqs. 6, 8, 9).

    The user at horizontal distance R sees the UAV at elevation
    theta = atan(h / R) and distance d = sqrt(h^2 + R^2).
    """
    distance_m = math.hypot(radius_m, altitude_m)
    elevation_deg = math.degrees(math.atan2(altitude_m, radius_m))
    p_los = los_probability(elevation_deg, alpha, beta)
    fs = free_space_loss_db(distance_m, carrier_hz)
    return p_los * (fs + xi_los_db) + (1.0 - p_los) * (fs + xi_nlos_db)


def transmit_power_dbm(received_power_dbm: float, path_loss_db: float) -> float:
    """P_t = P_r + L (paper eq. 5), in dBm."""
    return received_power_dbm + path_loss_db


def dbm_to_w(power_dbm: float) -> float:
    """Power in W of ``power_dbm`` dBm (overflows above about 3,100 dBm)."""
    return 10.0 ** ((power_dbm - 30.0) / 10.0)
