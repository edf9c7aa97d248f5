"""Cached stage assembly for the calibration objective: the same result as the plain path.

The plain evaluation rebuilds everything from the YAML: the parameter values are written
into a deep copy of the stage mapping (`ParameterSet.apply`), the stage is loaded and
validated (`load_stage`), then assembled and solved. Most calibration parameters are
stiffnesses, and a stiffness changes nothing but one number of some sliding springs or
joints: the masses, the lever arms and every other value of the stage stay. So:

* a **stiffness parameter** is one whose key path and every ``also`` path is
  ``bearings.<kind>.stiffness``, ``joints.<name>.stiffness.<x|y|z>`` or
  ``joints.<name>.rotational_stiffness.<rx|ry|rz>`` (tied with sign +): it sets the
  ``stiffness_n_per_m`` of every sliding spring of that kind, or one component of
  ``Joint.stiffness`` of every joint of that name;
* every other parameter (masses, hollow fractions, pad positions, a ring radius) is
  **structural**.

A *template* (the stage the plain path loads, with its `model.Geometry`: M and every
element's rows) is cached per distinct vector of structural values (LRU, `TEMPLATES`).
An evaluation takes the template of its structural values, sets the stiffness values on
copies of the springs and joints, and assembles with the cached geometry. The stiffness it
sets is the one the YAML round trip gives (the number written with 10 significant digits
in the parameter's unit, read back by `units.parse`), and the assembly does the same
arithmetic in the same order, so K, M, frequencies and shapes are the plain path's to the
last bit and the fit takes the same steps. In a finite-difference Jacobian all stiffness
columns share the template of the base point.

Guards: at construction each stiffness parameter is loaded by the plain path at its lower
and at its upper bound and compared, field by field, with the template carrying the fast
path's values; a parameter that differs, or that the plain path refuses at a bound, is
treated as structural. A stiffness value outside the parameter's bounds (a sensitivity or
robustness step from an optimum on a bound) goes through the plain path, which keeps its
validation and its error messages.

What differs: the `Stage.config` of a fast evaluation is its template's mapping (the
stiffness values there are those the template was loaded with); `fit.calibrate` therefore
reports evaluations made by the plain path.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict

import numpy as np

from .. import keypath, units
from ..errors import InputError
from ..structure.config import load_stage
from ..structure.model import (Assembly, Element, assemble, joint_stiffness,
                               sliding_spring_stiffness, stage_geometry)

#: templates kept (one per distinct vector of structural values; a TRF iteration needs
#: one for its base point and one per structural column)
TEMPLATES = 8

_TRANSLATION = {"x": 0, "y": 1, "z": 2}
_ROTATION = {"rx": 3, "ry": 4, "rz": 5}


def stiffness_target(path: str):
    """``('bearing', kind, quantity)`` or ``('joint', name, component, quantity)`` for a key
    path that names one stiffness value of the stage, else None."""
    try:
        t = keypath.parse(path)
    except ValueError:
        return None
    if len(t) == 3 and t[0] == "bearings" and isinstance(t[1], str) and t[2] == "stiffness":
        return ("bearing", t[1], "stiffness")
    if len(t) == 4 and t[0] == "joints" and isinstance(t[1], str):
        if t[2] == "stiffness" and t[3] in _TRANSLATION:
            return ("joint", t[1], _TRANSLATION[t[3]], "stiffness")
        if t[2] == "rotational_stiffness" and t[3] in _ROTATION:
            return ("joint", t[1], _ROTATION[t[3]], "rotational_stiffness")
    return None


def _round_trip(p, sign: float, value: float, quantity: str) -> float:
    """The SI value `load_stage` reads after `ParameterSet.apply` wrote ``value``."""
    return units.parse(f"{sign * value / units.parse_unit(p.unit).factor:.10g} {p.unit}",
                       quantity)


def _same(a, b) -> bool:
    """Field-by-field equality of stage objects (arrays bit for bit; `config` skipped)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return False
        return all(_same(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a) if f.name != "config")
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and np.array_equal(a, b)
    if isinstance(a, (tuple, list)):
        return isinstance(b, (tuple, list)) and len(a) == len(b) and \
            all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


class StageCache:
    """Fast `Problem.modes`: templates per structural values, stiffness set directly."""

    def __init__(self, problem):
        self.problem = problem
        P = problem.params.parameters
        self.hits = 0
        self.misses = 0
        self.plain = 0
        self._templates: OrderedDict = OrderedDict()
        candidates = {}
        for j, p in enumerate(P):
            targets = [(stiffness_target(path), sign)
                       for path, sign in ((p.key, 1.0),) + tuple(p.also)]
            if p.unit and all(t is not None and s > 0 for t, s in targets):
                candidates[j] = tuple(t for t, _ in targets)
        self.stiffness = candidates
        start = list(problem.params.start())
        if candidates:
            base = self._plain_stage(start)
            index = self._index(base)
            self.stiffness = {j: t for j, t in candidates.items()
                              if self._verified(j, start, base, index)}
        self.structural = [j for j in range(len(P)) if j not in self.stiffness]

    # -- building ------------------------------------------------------------------------
    def _plain_stage(self, values):
        pr = self.problem
        return load_stage(pr.stage_path, data=pr.params.apply(pr.stage_data, values))

    def _template(self, values):
        key = tuple(float(values[j]) for j in self.structural)
        tpl = self._templates.get(key)
        if tpl is not None:
            self._templates.move_to_end(key)
            self.hits += 1
            return tpl
        self.misses += 1
        stage = self._plain_stage(values)
        tpl = (stage, stage_geometry(stage), self._index(stage))
        self._templates[key] = tpl
        if len(self._templates) > TEMPLATES:
            self._templates.popitem(last=False)
        return tpl

    def _index(self, stage):
        """Per stiffness parameter: the bearing indices, or (joint index, component)."""
        out = {}
        for j, targets in self.stiffness.items():
            where = []
            for t in targets:
                if t[0] == "bearing":
                    where += [("b", i, None, t[2]) for i, s in enumerate(stage.bearings)
                              if s.kind == t[1]]
                else:
                    where += [("j", i, t[2], t[3]) for i, jt in enumerate(stage.joints)
                              if jt.kind == t[1]]
            out[j] = tuple(where)
        return out

    def _set(self, stage, index, values):
        """``stage`` with the stiffness parameters of ``index`` at ``values`` (springs and
        joints whose value is already right are kept as they are)."""
        P = self.problem.params.parameters
        bearings, joints = list(stage.bearings), list(stage.joints)
        jk = {}
        changed = False
        for j, where in index.items():
            p, k = P[j], {}
            for kind, i, comp, quantity in where:
                if quantity not in k:
                    k[quantity] = _round_trip(p, 1.0, float(values[j]), quantity)
                if kind == "b":
                    if bearings[i].stiffness_n_per_m != k[quantity]:
                        bearings[i] = dataclasses.replace(bearings[i],
                                                          stiffness_n_per_m=k[quantity])
                        changed = True
                elif joints[i].stiffness[comp] != k[quantity]:
                    jk.setdefault(i, np.array(joints[i].stiffness, float))[comp] = k[quantity]
        for i, kv in jk.items():
            joints[i] = dataclasses.replace(joints[i], stiffness=kv)
        if not (changed or jk):
            return stage
        return dataclasses.replace(stage, bearings=tuple(bearings), joints=tuple(joints))

    def _verified(self, j, start, base, index) -> bool:
        """The plain path and the fast one (``base``, the stage at the start values, with
        parameter ``j`` set) give the same stage at both bounds of ``j``."""
        p = self.problem.params.parameters[j]
        for v in (p.lower, p.upper):
            values = list(start)
            values[j] = v
            try:
                plain = self._plain_stage(values)
            except InputError:
                return False
            if not _same(plain, self._set(base, {j: index[j]}, values)):
                return False
        return True

    # -- evaluation ----------------------------------------------------------------------
    def assembly(self, values):
        P = self.problem.params.parameters
        if any(not P[j].lower <= float(values[j]) <= P[j].upper for j in self.stiffness):
            self.plain += 1
            return assemble(self._plain_stage(values))
        stage, geometry, index = self._template(values)
        return grouped_assembly(self._set(stage, index, values), geometry)

    def stats(self) -> dict:
        return {"stiffness_parameters": len(self.stiffness),
                "structural_parameters": len(self.structural),
                "template_hits": self.hits, "template_builds": self.misses,
                "plain_evaluations": self.plain}


def grouped_assembly(stage, geometry) -> Assembly:
    """`model.assemble` of ``stage`` with ``geometry``, K the same to the last bit (the same
    element matrices summed in the same order), but its elements merged per damping ratio
    and stiffness curve: `structure.modal.modes` then forms the strain energies of a few
    groups instead of every spring (the damping ratios agree with the ungrouped ones to
    rounding; frequencies, shapes and labels do not depend on the elements)."""
    pose = dict(geometry.pose_m)
    n = stage.n_dof
    K = np.zeros((n, n))
    groups: dict = {}

    def add(name, kind, zeta, Ke, dynamic=None):
        nonlocal K
        K += Ke
        g = groups.get((zeta, id(dynamic)))
        if g is None:
            groups[(zeta, id(dynamic))] = [name, kind, zeta, Ke.copy(), dynamic]
        else:
            g[3] += Ke

    for s, G in zip(stage.bearings, geometry.spring_rows):
        add(s.name, s.kind, s.damping_ratio, sliding_spring_stiffness(stage, pose, s, G),
            s.dynamic)
    for j, rows in zip(stage.joints, geometry.joint_rows):
        if j.role == "motor" and stage.motors == "free":
            continue
        add(j.name, j.kind, j.damping_ratio, joint_stiffness(stage, pose, j, rows))
    K = 0.5 * (K + K.T)
    elements = tuple(Element(f"{name} (+ same damping)", kind, zeta, Ke, dyn)
                     for name, kind, zeta, Ke, dyn in groups.values())
    return Assembly(stage, pose, geometry.M, K, elements)
