"""Excitation: the impact hammer, its tips, the half-sine force pulse and hit scatter."""

from hammerlab.excitation.hammer import (ENDEVCO_2302_10, Hammer, HitDraws, HitScatter, Tip,
                                         contact_duration_s, draw_hits, half_sine_spectrum)

__all__ = ["ENDEVCO_2302_10", "Hammer", "HitDraws", "HitScatter", "Tip", "contact_duration_s",
           "draw_hits", "half_sine_spectrum"]
