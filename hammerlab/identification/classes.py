"""The classes of a stabilization diagram's poles, in a module of their own: the figure
and the result reader use them without importing the identification's numerics."""

NEW, FREQUENCY, DAMPING, VECTOR = 0, 1, 2, 3
#: Testlab's letters for the four classes
STABILITY_NAMES = {NEW: "o", FREQUENCY: "f", DAMPING: "d", VECTOR: "s"}
