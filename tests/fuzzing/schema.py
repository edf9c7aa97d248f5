"""What each key of the shipped configs may hold: the harness's own model of validity.

The expected outcome of a mutant comes from here, not from hammerlab's code (the harness
checks that code). A `Rule` names the class of a value; the class says what a zero, a
negative, a tiny or a huge number, a NaN, a dropped or wrong unit must give. Classes:

==========  ====================================================================
``pos``     a positive physical magnitude with a unit (stiffness, density, size)
``nonneg``  a magnitude that may be zero (noise floor, pretrigger, position scatter)
``coord``   a signed coordinate or angle with a unit (centre, pad position, pose)
``frac``    a plain number in [0, 1] (probability, damping ratio, coherence)
``count``   a positive whole number (runs, hits, ring.count, grid cells, draws)
``seed``    a non-negative whole number (random seed)
``ge1``     a plain number >= 1 (autorange headroom, overload factor)
``plain``   a plain non-negative number (peak prominence in dB)
``bound``   a calibration bound: the number may be any sign (coordinates), only the
            unambiguous mutations (NaN, inf, 1e300, units) are generated
``enum``    one of a fixed set of words (tip, sensor model, direction, shape)
``text``    free text (description, label)
``name``    a name used as a file or folder name (test, campaign, bearing name)
``path``    a path to another file, relative to the file that writes it
``bool``    true or false
``list``    a list of words or numbers
``skip``    not mutated value-wise (the harness cannot tell right from wrong)
==========  ====================================================================

"Huge" is 1e300 and always wrong: no key of a bench-scale modal test holds such a value
(values that pass validation and crash later, or give 1e150 Hz modes).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

REJECT = "reject"
ACCEPT = "accept"


@dataclass(frozen=True)
class Rule:
    """How a key's value may be mutated and what each mutation must give.

    ``outcomes`` override the class defaults (`DEFAULTS`) per mutation (``zero``,
    ``negative``, ``tiny``, ``fraction`` ...) with `REJECT`, `ACCEPT` or None (do not
    generate). ``absurd`` are extra sizes that must be refused,
    ``bad`` extra wrong values, ``good`` valid alternatives (accept controls).
    ``optional``: deleting the key is valid (a default applies).
    """

    cls: str
    outcomes: tuple = ()
    absurd: tuple = ()
    bad: tuple = ()
    good: tuple = ()
    optional: bool = False

    def outcome(self, what: str) -> str | None:
        own = dict(self.outcomes)
        if what in own:
            return own[what]
        return DEFAULTS.get(self.cls, {}).get(what)


def rule(cls: str, *, absurd=(), bad=(), good=(), optional=False, **outcomes) -> Rule:
    """A `Rule`; keyword outcomes (``zero=ACCEPT``, ``tiny=None``) override the class's."""
    return Rule(cls, tuple(sorted(outcomes.items())), tuple(absurd), tuple(bad), tuple(good),
                optional)


R, A = REJECT, ACCEPT
#: expected outcome of each numeric mutation per class (None: not generated)
DEFAULTS = {
    "pos": dict(zero=R, negative=R, tiny=R, huge=R, nan=R, inf=R, drop_unit=R, wrong_unit=R,
                misspelt_unit=R),
    "nonneg": dict(zero=A, negative=R, tiny=None, huge=R, nan=R, inf=R, drop_unit=R,
                   wrong_unit=R, misspelt_unit=R),
    "coord": dict(zero=A, negative=A, tiny=A, huge=R, nan=R, inf=R, drop_unit=R,
                  wrong_unit=R, misspelt_unit=R),
    "frac": dict(zero=A, negative=R, tiny=A, huge=R, nan=R, inf=R, above_one=R),
    "count": dict(zero=R, negative=R, tiny=R, huge=R, nan=R, inf=R, fraction=R),
    "seed": dict(zero=A, negative=R, tiny=R, huge=R, nan=R, inf=R, fraction=R),
    "ge1": dict(zero=R, negative=R, tiny=R, huge=R, nan=R, inf=R),
    "plain": dict(zero=A, negative=R, tiny=A, huge=R, nan=R, inf=R),
    "bound": dict(nan=R, inf=R, huge=R, drop_unit=R, wrong_unit=R, misspelt_unit=R),
}

POS, NONNEG, COORD, FRAC = rule("pos"), rule("nonneg"), rule("coord"), rule("frac")
COUNT, SEED, GE1, PLAIN = rule("count"), rule("seed"), rule("ge1"), rule("plain")
TEXT, SKIP, BOOL = rule("text", optional=True), rule("skip"), rule("bool")
DIRECTION = rule("enum", bad=("+W", "Z", "up"), good=())

# ----------------------------------------------------------------------- test files
TEST = {
    "stage": rule("path", bad=("../no_such_stage.yaml", "/nonexistent/stage.yaml", ""),
                  good=("../stage.film.yaml",)),
    "table": rule("path", bad=("../no_such_table.yaml", "/nonexistent/table.yaml")),
    "seed": rule("seed", good=(7, 1000000000)),
    "extends": rule("path", bad=("no_such_common.yaml", 5)),
    "name": rule("name", optional=True),
    "description": TEXT,
    "motors": rule("enum", bad=("banana",), optional=True),
    "shows": rule("list", bad=(["banana"],), optional=True),
    "hammer.model": SKIP,
    "hammer.head_mass": rule("pos", good=("0.1 kg",)),
    "hammer.sensitivity": rule("pos", good=("2.248 mV/N",)),
    "hammer.range": rule("pos"),
    "hammer.tip": rule("enum", bad=("granite",)),
    "hammer.force": rule("pos"),
    "hammer.force_cv": FRAC,
    "hammer.position_std": rule("nonneg", good=("1000 um",)),
    "hammer.double_hit_probability": FRAC,
    "hammer.double_hit_delay": NONNEG,
    "hammer.double_hit_ratio": rule("frac", zero=A),
    "hammer.overload_probability": FRAC,
    "hammer.overload_factor": GE1,
    "sensor.model": rule("enum", bad=("CA-YD-999",), good=("CA-YD-106",)),
    "sensor.transverse_angle": rule("coord", optional=True),
    "sensor.amplifier_gain": POS,
    "sensor.added_mass": rule("bool", optional=True),
    "acquisition.bandwidth": rule("pos", absurd=("1 GHz", "1e9 Hz")),
    "acquisition.resolution": rule("pos", absurd=("1e-5 Hz", "0.001 Hz"),
                                   good=("0.25 Hz",)),
    "acquisition.adc_bits": rule("count", absurd=(1000000000,), good=(16,)),
    "acquisition.force_range": rule("enum", bad=("automatic", float("nan")), optional=True),
    "acquisition.response_range": rule("enum", bad=("automatic",), optional=True),
    "acquisition.autorange_headroom": rule("ge1", optional=True),
    "acquisition.trigger_level": POS,
    "acquisition.pretrigger": NONNEG,
    "acquisition.runs": rule("count", absurd=(1000000000,)),
    "acquisition.hits_per_run": rule("count", absurd=(1000000000,)),
    "acquisition.max_hits_per_run": COUNT,
    "noise.force": NONNEG,
    "noise.response": NONNEG,
    "processing.force_window": POS,
    "processing.force_taper": NONNEG,
    "processing.exponential_tau": rule("pos", good=("off",), optional=True),
    "processing.exponential_on_force": rule("bool", optional=True),
    "processing.min_frequency": NONNEG,
    "processing.max_frequency": POS,
    "processing.prominence_db": PLAIN,
    "processing.min_coherence": FRAC,
    # a threshold below the anti-alias filter's ringing (1e-3 of the peak) rejects every hit
    "processing.double_hit_threshold": rule("frac", zero=R, tiny=R),
    "excitation.point": rule("enum", bad=("nowhere",), good=("table_centre",)),
    "excitation.direction": rule("enum", bad=("+W", "Z"), good=("-z",)),
    "responses[].point": rule("enum", bad=("nowhere",)),
    "responses[].direction": rule("enum", bad=("+W",)),
}
#: keys of a test file whose whole deletion is still a valid test (defaults / common.yaml)
TEST_OPTIONAL_SECTIONS = {"test": {"sensor", "shows", "description", "name"},
                          "common": set()}

# ----------------------------------------------------------------------- stage files
STAGE_FREE = ("points", "bearings", "joints", "pose_axes")
STAGE = {
    "name": rule("text"),
    "source": TEXT,
    "description": TEXT,
    "extends": rule("path", bad=("no_such_stage.yaml",)),
    "motors": rule("enum", bad=("banana",), optional=True),
    "pose.*": rule("coord", negative=A, absurd=("1 km",), optional=True),  # 0 by default
    "pose_axes.*.direction": rule("enum", bad=("+W",)),
    "pose_axes.*.bodies": rule("list", bad=(["no_such_body"],)),
    "pose_axes.*.travel": rule("coord", zero=None, negative=None, tiny=None),
    "bodies[].name": rule("enum", bad=("ground",)),
    "bodies[].label": TEXT,
    "bodies[].description": TEXT,
    "bodies[].parts[].name": SKIP,
    "bodies[].parts[].shape": rule("enum", bad=("sphere",)),
    "bodies[].parts[].size": POS,
    "bodies[].parts[].center": COORD,
    "bodies[].parts[].density": POS,
    "bodies[].parts[].hollow_fraction": rule("frac", optional=True),
    "bodies[].parts[].diameter": POS,
    "bodies[].parts[].length": POS,
    "bodies[].parts[].axis": rule("enum", bad=("w",), optional=True),
    "points.*.body": rule("enum", bad=("no_such_body", "ground")),
    "points.*.at": COORD,
    "points.*.description": TEXT,
    "bearings.*.stiffness": rule("pos", good=("75000 N/mm",)),
    "bearings.*.stiffness.solver": rule("path", bad=("bearings/no_such_bearing.yaml",
                                                     "bearings")),
    "bearings.*.damping_ratio": FRAC,
    "bearings.*.description": TEXT,
    "bearings.*.pads[].name": SKIP,
    "bearings.*.pads[].stator": rule("enum", bad=("no_such_body",)),
    "bearings.*.pads[].slider": rule("enum", bad=("no_such_body", "ground")),
    "bearings.*.pads[].carried_by": rule("enum", bad=("no_such_body",), optional=True),
    "bearings.*.pads[].normal": DIRECTION,
    "bearings.*.pads[].at": COORD,
    "bearings.*.pads[].description": TEXT,
    "bearings.*.pads[].ring.center": COORD,
    "bearings.*.pads[].ring.radius": POS,
    "bearings.*.pads[].ring.count": rule("count", absurd=(1000000000,)),
    "bearings.*.pads[].ring.start_angle": rule("coord", optional=True),
    "joints.*.role": rule("enum", bad=("glue",)),
    "joints.*.between": rule("list", bad=(["base"], ["base", "base"], ["base", "nobody"])),
    "joints.*.carried_by": rule("enum", bad=("no_such_body",), optional=True),
    "joints.*.description": TEXT,
    "joints.*.at": COORD,
    # a joint's directions default to 0 (free); it needs one non-zero stiffness in all
    "joints.*.stiffness.*": rule("nonneg", zero=None, optional=True),
    "joints.*.rotational_stiffness.*": rule("nonneg", zero=None, optional=True),
    "joints.*.damping_ratio": FRAC,
}

# ----------------------------------------------------------------------- bearing files
BEARING = {
    "name": rule("name", optional=True),
    "description": TEXT,
    "type": rule("enum", bad=("spherical",)),
    "springs": rule("count", absurd=(1000000000,), optional=True),
    "gas.ambient_pressure": rule("pos", optional=True),
    "gas.supply_pressure": rule("pos", good=("600 kPa",)),
    "gas.viscosity": rule("pos", optional=True),
    "gas.temperature": rule("pos", optional=True),
    "gas.gas_constant": rule("pos", optional=True),
    "gas.gamma": rule("ge1", optional=True),
    "restrictor.orifice_diameter": POS,
    "restrictor.discharge_coefficient": rule("frac", zero=R, tiny=R, optional=True),
    "geometry.inner_radius": POS,
    "geometry.outer_radius": POS,
    "geometry.inner_pressure": rule("pos", optional=True),
    "geometry.outer_pressure": rule("pos", optional=True),
    "geometry.feeds": rule("count", absurd=(1000000000,)),
    "geometry.feeds[].x": rule("coord", negative=None),
    "geometry.feeds[].y": rule("coord", negative=None),
    "geometry.feed_radius": POS,
    "geometry.chamber.radial_length": POS,
    "geometry.chamber.tangential_length": POS,
    "geometry.chamber.depth": rule("nonneg", zero=None),
    "geometry.length_x": POS,
    "geometry.length_y": POS,
    "geometry.pocket_side": POS,
    "geometry.pocket_depth": rule("nonneg", zero=None),
    "grid.radial_cells": rule("count", absurd=(1000000000,), optional=True),
    "grid.angular_cells": rule("count", absurd=(1000000000,), optional=True),
    "grid.cells_x": rule("count", absurd=(1000000000, 20000), optional=True),
    "grid.cells_y": rule("count", absurd=(1000000000,), optional=True),
    "load.supported_mass": rule("nonneg", zero=None, optional=True),  # or supported_weight
    "load.supported_weight": rule("nonneg", zero=None, optional=True),
    "load.preload.force": rule("nonneg", zero=None),
    "load.preload.vacuum_pressure": POS,
    "load.preload.vacuum_radius": POS,
    "analysis.gaps": rule("pos", optional=True),
    "analysis.gap_step": rule("pos", optional=True),
    "analysis.gap_search": rule("pos", optional=True),
    "analysis.frequencies": rule("pos", optional=True),
}

# ----------------------------------------------------------------------- calibration files
CALIBRATION_FREE = ("parameters",)
CALIBRATION = {
    "measurement_uncertainty": rule("pos", optional=True, good=("2 %",)),
    "description": TEXT,
    "parameters.*.lower": rule("bound"),
    "parameters.*.upper": rule("bound"),
    "parameters.*.start": rule("bound", optional=True),
    "parameters.*.also": rule("list", bad=(["no.such.key"],), optional=True),
    "parameters.*.reason": TEXT,
}

# ----------------------------------------------------------------------- campaign files
CAMPAIGN_FREE = ("studies[].set", "studies[].sweep.grid", "studies[].sweep.random.parameters")
CAMPAIGN = {
    "name": rule("name", optional=True),
    "description": TEXT,
    "studies[].name": rule("text", optional=True),
    "studies[].tests": rule("list", bad=(["test99"], [], [5], ["../../../etc/passwd"])),
    "studies[].sweep.repeats": rule("count", absurd=(1000000,)),
    "studies[].sweep.random.draws": rule("count", absurd=(1000000000,)),
    # numpy seeds any non-negative integer: a huge draw seed is odd, not wrong
    "studies[].sweep.random.seed": rule("seed", huge=None),
    "studies[].sweep.random.parameters.*.distribution": rule("enum", bad=("gaussian",)),
    "studies[].sweep.random.parameters.*.mean": rule("pos", tiny=None),
    "studies[].sweep.random.parameters.*.std": rule("pos", tiny=None),
    "studies[].sweep.random.parameters.*.low": rule("seed", zero=None, tiny=None,
                                                       fraction=None),
    "studies[].sweep.random.parameters.*.high": rule("count", fraction=None),
    "studies[].sweep.random.parameters.*.integer": BOOL,
    "studies[].sweep.random.parameters.*.values": rule("list", bad=(["CA-YD-999"],)),
}

SCHEMAS = {"test": (TEST, ()), "stage": (STAGE, STAGE_FREE), "bearing": (BEARING, ()),
           "calibration": (CALIBRATION, CALIBRATION_FREE), "campaign": (CAMPAIGN, CAMPAIGN_FREE)}


def pattern(path: tuple, free: tuple) -> str:
    """A leaf's key path as a schema pattern: list indices as ``[]``, the keys of
    free-name mappings (point names, key paths) as ``*``."""
    out = ""
    for k in path:
        if isinstance(k, int):
            out += "[]"
            continue
        if out in free:
            k = "*"
        out = f"{out}.{k}" if out else str(k)
    return out


def rule_for(kind: str, path: tuple) -> Rule | None:
    """The `Rule` of a leaf, or None when the schema does not know it (not mutated)."""
    table, free = SCHEMAS[kind]
    pat = pattern(path, free)
    if pat in table:
        return table[pat]
    for key, rule in table.items():
        if "*" in key and re.fullmatch(re.escape(key).replace(r"\*", "[^.]*"), pat):
            return rule
    return None


def is_free_mapping(kind: str, path: tuple) -> bool:
    """Does the mapping at ``path`` hold user-chosen names (points, bearings, key paths)?"""
    _, free = SCHEMAS[kind]
    return pattern(path, free) in free
