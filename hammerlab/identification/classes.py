"""The classes of a stabilization diagram's poles, in a module of their own: the plotting
child (cli/plotworker.py) draws the diagram with them without importing the
identification's numerics (and scipy with them)."""

NEW, FREQUENCY, DAMPING, VECTOR = 0, 1, 2, 3
#: Testlab's letters for the four classes
STABILITY_NAMES = {NEW: "o", FREQUENCY: "f", DAMPING: "d", VECTOR: "s"}
