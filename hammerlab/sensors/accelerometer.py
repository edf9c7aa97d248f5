"""Piezoelectric accelerometers with charge amplifiers (Bao & Mao 2016, FACTS.md).

The chain acceleration -> charge -> voltage is linear:

    H(s) = S_q g  *  w_m^2 / (s^2 + 2 zeta w_m s + w_m^2)  *  s / (s + w_c)      [V/(m/s^2)]

* ``S_q`` charge sensitivity, C/(m/s^2); ``g`` charge-amplifier gain, V/C.
* the mounted resonance ``w_m = 2 pi f_m`` (sensor seismic mass on its piezo stack and
  mount), lightly damped (``zeta``): a second-order low-pass that *rises* before it
  resonates.
* the first-order high-pass ``w_c = 2 pi f_c`` of the charge amplifier's feedback
  (R_f C_f discharge), which sets the low-frequency limit.

Conventions for the datasheet's frequency range ``f_low .. f_high``
(the datasheets of the CA-YD series give a range without its tolerance; the +-10 %
band is the usual convention for piezoelectric accelerometers):

* ``f_high`` is the **+10 %** amplitude point of the mounted resonance:
  ``|H_res(f_high)| = 1.10``. Undamped this is ``f_m = f_high / sqrt(1 - 1/1.1) =
  3.317 f_high``; with damping the exact root of ``(1 - r^2)^2 + (2 zeta r)^2 = 1/1.1^2``
  is used (`mounted_resonance_for_upper_limit_hz`).
* ``f_low`` is the **-10 %** amplitude point of the amplifier's first-order high-pass:
  ``1 / sqrt(1 + (f_c / f_low)^2) = 0.9``, so ``f_c = 0.4843 f_low``
  (`highpass_corner_for_lower_limit_hz`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hammerlab import units
from hammerlab.errors import invalid
from hammerlab.poleres import PoleResidue

__all__ = [
    "RANGE_DEVIATION", "Accelerometer", "ChargeAmplifier", "SENSORS",
    "mounted_resonance_for_upper_limit_hz", "highpass_corner_for_lower_limit_hz",
    "charge_amplifier_for", "sensor_transfer", "sensor_overload_acceleration_ms2",
    "clip_overload",
]

#: amplitude deviation that defines the ends of a datasheet frequency range (+-10 %)
RANGE_DEVIATION = 0.10
#: ASSUMPTION: damping ratio of the mounted resonance of a piezoelectric accelerometer
#: (quality factor ~ 25; the CA-YD datasheet values are not in the paper)
MOUNTED_RESONANCE_DAMPING = 0.02


def mounted_resonance_for_upper_limit_hz(f_high_hz: float, damping_ratio: float,
                                         deviation: float = RANGE_DEVIATION) -> float:
    """Mounted resonance (Hz) whose amplitude rise is ``1 + deviation`` at ``f_high_hz``.

    With ``u = (f / f_m)^2``: ``(1 - u)^2 + 4 zeta^2 u = 1 / (1 + deviation)^2``, the
    smaller root ``u`` (below resonance).
    """
    z2 = float(damping_ratio) ** 2
    c = 1.0 - 1.0 / (1.0 + deviation) ** 2
    b = 2.0 - 4.0 * z2
    disc = b * b - 4.0 * c
    if not (f_high_hz > 0 and 0 <= damping_ratio < 0.3 and deviation > 0 and disc > 0):
        raise invalid("no mounted resonance gives this rise: need f_high > 0, "
                         "0 <= damping < 0.3, deviation > 0",
                         value=(f_high_hz, damping_ratio, deviation))
    u = (b - math.sqrt(disc)) / 2.0
    return f_high_hz / math.sqrt(u)


def highpass_corner_for_lower_limit_hz(f_low_hz: float,
                                       deviation: float = RANGE_DEVIATION) -> float:
    """First-order high-pass corner (Hz) whose amplitude is ``1 - deviation`` at ``f_low_hz``."""
    if not (f_low_hz > 0 and 0 < deviation < 1):
        raise invalid("need f_low > 0 and 0 < deviation < 1", value=(f_low_hz, deviation))
    return f_low_hz * math.sqrt(1.0 / (1.0 - deviation) ** 2 - 1.0)


@dataclass(frozen=True)
class Accelerometer:
    """A charge-output piezoelectric accelerometer.

    Parameters
    ----------
    model:
        Catalogue name.
    charge_sensitivity_c_per_ms2:
        C/(m/s^2) at 20 C.
    transverse_sensitivity:
        Maximum cross-axis sensitivity, fraction of the main axis (0.05 = 5 %).
    max_acceleration_ms2:
        Rated maximum acceleration, m/s^2.
    f_low_hz, f_high_hz:
        Datasheet frequency range, Hz (+-10 % band, see the module docstring).
    mass_kg:
        Sensor mass, kg (mass loading of the structure).
    mounted_resonance_hz:
        Mounted resonance, Hz.
    damping_ratio:
        Damping ratio of the mounted resonance.
    """

    model: str
    charge_sensitivity_c_per_ms2: float
    transverse_sensitivity: float
    max_acceleration_ms2: float
    f_low_hz: float
    f_high_hz: float
    mass_kg: float
    mounted_resonance_hz: float
    damping_ratio: float = MOUNTED_RESONANCE_DAMPING

    def __post_init__(self):
        for name in ("charge_sensitivity_c_per_ms2", "max_acceleration_ms2", "f_low_hz",
                     "f_high_hz", "mass_kg", "mounted_resonance_hz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise invalid(f"accelerometer '{self.model}': {name} must be > 0", value=v)
        if not 0 <= self.transverse_sensitivity < 1:
            raise invalid(f"accelerometer '{self.model}': transverse_sensitivity is a "
                             "fraction in [0, 1)", value=self.transverse_sensitivity)
        if not 0 <= self.damping_ratio < 1:
            raise invalid(f"accelerometer '{self.model}': damping_ratio must be in [0, 1)",
                             value=self.damping_ratio)
        if not self.f_low_hz < self.f_high_hz < self.mounted_resonance_hz:
            raise invalid(f"accelerometer '{self.model}': need f_low < f_high < mounted "
                             "resonance", value=(self.f_low_hz, self.f_high_hz,
                                                 self.mounted_resonance_hz))


def _catalogue_sensor(model, sens, max_acc, f_low, f_high, mass):
    f_high_hz = units.parse(f_high, "frequency")
    return Accelerometer(
        model=model,
        charge_sensitivity_c_per_ms2=units.parse(sens, "charge_sensitivity"),
        transverse_sensitivity=0.05,
        max_acceleration_ms2=units.parse(max_acc, "acceleration"),
        f_low_hz=units.parse(f_low, "frequency"),
        f_high_hz=f_high_hz,
        mass_kg=units.parse(mass, "mass"),
        mounted_resonance_hz=mounted_resonance_for_upper_limit_hz(
            f_high_hz, MOUNTED_RESONANCE_DAMPING),
        damping_ratio=MOUNTED_RESONANCE_DAMPING,
    )


#: The paper's sensors (FACTS.md). Mounted resonances follow from the +10 % convention:
#: CA-YD-106 ~ 39.8 kHz, CA-YD-117 ~ 9.95 kHz.
SENSORS: dict[str, Accelerometer] = {
    "CA-YD-106": _catalogue_sensor("CA-YD-106", "2.7 pC/(m/s^2)", "1.96e4 m/s^2",
                                   "0.5 Hz", "12 kHz", "15 g"),
    "CA-YD-117": _catalogue_sensor("CA-YD-117", "50 pC/(m/s^2)", "1.5e3 m/s^2",
                                   "0.2 Hz", "3 kHz", "50 g"),
}


@dataclass(frozen=True)
class ChargeAmplifier:
    """A charge amplifier.

    Parameters
    ----------
    gain_v_per_c:
        Output voltage per input charge, V/C (1 mV/pC = 1e9 V/C).
    highpass_hz:
        Corner of the first-order high-pass set by the feedback R_f C_f, Hz.
    output_range_v:
        Output saturates at +- this voltage, V.
    """

    gain_v_per_c: float
    highpass_hz: float
    output_range_v: float = 10.0

    def __post_init__(self):
        for name in ("gain_v_per_c", "highpass_hz", "output_range_v"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise invalid(f"charge amplifier: {name} must be > 0", value=v)


def charge_amplifier_for(accel: Accelerometer, output_v_per_ms2: float,
                         output_range_v: float = 10.0) -> ChargeAmplifier:
    """Amplifier giving ``output_v_per_ms2`` (V/(m/s^2)) with ``accel``, high-pass at the
    -10 % convention of the sensor's ``f_low``."""
    if not output_v_per_ms2 > 0:
        raise invalid("output sensitivity must be > 0", value=output_v_per_ms2)
    return ChargeAmplifier(gain_v_per_c=output_v_per_ms2 / accel.charge_sensitivity_c_per_ms2,
                           highpass_hz=highpass_corner_for_lower_limit_hz(accel.f_low_hz),
                           output_range_v=output_range_v)


def sensor_transfer(accel: Accelerometer, amp: ChargeAmplifier) -> PoleResidue:
    """Acceleration-to-voltage transfer function (V per m/s^2) of sensor + amplifier.

    ``S_q g w_m^2 s / ((s + w_c)(s^2 + 2 zeta w_m s + w_m^2))``: passband gain ``S_q g``,
    mounted resonance, first-order high-pass (module docstring).
    """
    w_m = 2 * np.pi * accel.mounted_resonance_hz
    z = accel.damping_ratio
    p_m = w_m * (-z + 1j * math.sqrt(1 - z * z))
    w_c = 2 * np.pi * amp.highpass_hz
    k = accel.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c * w_m * w_m
    return PoleResidue.from_zpk([0.0], [-w_c, p_m, np.conj(p_m)], k)


def sensor_overload_acceleration_ms2(accel: Accelerometer, amp: ChargeAmplifier) -> float:
    """Acceleration (m/s^2) beyond which the chain is out of range: the sensor's rating
    or the amplifier's output saturation, whichever comes first (passband gain)."""
    volts_per_ms2 = accel.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    return min(accel.max_acceleration_ms2, amp.output_range_v / volts_per_ms2)


def clip_overload(signal, limit, axis: int | None = -1):
    """Clip ``signal`` to ``+-limit``; flag records that reached the limit.

    Returns ``(clipped, flag)``; ``flag`` is ``any(|signal| >= limit)`` along ``axis``
    (one flag per record for ``axis=-1``; ``axis=None`` gives one flag for all).
    """
    x = np.asarray(signal, dtype=float)
    limit = float(limit)
    if not limit > 0:
        raise invalid("clip limit must be > 0", value=limit)
    flag = np.any((x >= limit) | (x <= -limit), axis=axis if x.ndim else None)
    return np.clip(x, -limit, limit), flag
