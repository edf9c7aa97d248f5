"""Records: the time histories of the virtual test (simulated hits, trigger, hit quality).

The exact linear-system engine the records are computed with (pole-residue transfer
functions, cascades, exact sampled response to half-sine pulses) is `hammerlab.poleres`,
kept at the package root because the sensors and the DAQ build their transfer functions
with it too.
"""
