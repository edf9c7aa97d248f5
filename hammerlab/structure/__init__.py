"""Stage 1 of the journey: the structure model (bodies, sliding springs, joints), its modes
and its analytic FRFs."""
