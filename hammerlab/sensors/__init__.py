"""Sensors and acquisition: accelerometers with charge amplifiers, the DAQ front end."""

from hammerlab.sensors.accelerometer import (SENSORS, Accelerometer, ChargeAmplifier,
                                             charge_amplifier_for, clip_overload,
                                             sensor_transfer)
from hammerlab.sensors.daq import (DAQ, DEFAULT_DAQ, antialias_filter, quantize,
                                   trigger_index, white_noise)

__all__ = ["SENSORS", "Accelerometer", "ChargeAmplifier", "charge_amplifier_for",
           "clip_overload", "sensor_transfer", "DAQ", "DEFAULT_DAQ", "antialias_filter",
           "quantize", "trigger_index", "white_noise"]
