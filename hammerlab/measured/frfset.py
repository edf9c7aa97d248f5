"""A measured FRF set: the DOFs, the frequency axis, the accelerance of every run, and the
rules that turn a file's records into one (`assemble`), whatever the file format.

A **DOF** is a node and a signed direction code as dataset 58 writes them (``1``..``3``
translations +X..+Z, negative for -X..-Z), its label ``<node><dir>`` (``101+Z``: the
entity name hammerlab's own UFF export writes), the node's global position (m, None when
the file has no node coordinates) and the direction as a global unit vector (a direction
in a node's local displacement system turned global, `hammerlab.measured.uff`).

**Units**: every FRF is stored as accelerance, (m/s^2)/N. A record's numerator quantity
(acceleration, velocity or displacement) and denominator (force) and their scale come
from the file (`frf_factor`); mobility is turned into accelerance with ``i w`` and
receptance with ``-w^2`` at each line's ``w = 2 pi f`` (`to_accelerance`), so a 0 Hz line
of a mobility or receptance FRF becomes 0.

**Assembly** (`assemble`), from `Record`s (one per FRF or coherence function):

* all FRFs share one frequency axis (to 1e-9 of a line spacing), evenly spaced;
* the channels (the identification's outputs, the FRFs' first axis) and the references
  (its second): one reference DOF shared by every FRF (a fixed hammer point or shaker)
  makes the responses the channels; one response DOF shared by every FRF (a roving
  hammer and one fixed accelerometer) makes the hit DOFs the channels and the
  accelerometer the reference, by reciprocity (``H_ij = H_ji``), as `hammerlab run
  survey` identifies a roving-hammer survey; several of each (a roving hammer with
  several fixed accelerometers, or several shakers) is a grid, read when every
  (response, reference) pair is there once per run: the side with more DOFs is the
  channels (with more hit DOFs than accelerometers, a roving hammer: the hit DOFs, by
  reciprocity), the other the references, the FRFs channels x references x lines, and
  the poly-reference identification fits them together (`identification.wideband`);
  a grid with a pair missing is refused naming it;
* the version (run) numbers tell runs apart: several versions with a version 0 are runs
  and their average (version 0, what is identified); several without one are runs whose
  mean is identified; one version is one run;
* the same DOF pair twice in one run is refused, except H1 and H2 told apart by their ID
  line 1 (hammerlab's own export: H1 is kept);
* coherence functions (dataset 58 type 6) of every channel of a run become its coherence;
  with the number of averages (`n_averages`) they weight the fit, otherwise the fit has
  unit weights and its std is the fit's only (docs/measured.md).

Every refusal is an `InputError` naming the file and the record.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..arrays import readonly
from ..errors import InputError

__all__ = ["Dof", "parse_dof", "Record", "RunFRF", "MeasuredFRFs", "STANDARD_GRAVITY",
           "direction_text", "frf_factor", "to_accelerance", "assemble"]

#: one g, m/s^2 (the standard gravity, ISO 80000-3)
STANDARD_GRAVITY = 9.80665
_AXES = "XYZ"
#: dimensions (kg, m, s, A, K, rad) of the quantities an FRF's numerator can be
_NUMERATOR = {"acceleration": (0.0, 1.0, -2.0, 0.0, 0.0, 0.0),
              "velocity": (0.0, 1.0, -1.0, 0.0, 0.0, 0.0),
              "displacement": (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)}
_FORCE = (1.0, 1.0, -2.0, 0.0, 0.0, 0.0)


def direction_text(code: int) -> str:
    """``+X`` .. ``-Z`` of a translation code (1..3, negative), ``+RX`` .. of a rotation
    (4..6), ``S`` of a scalar (0)."""
    code = int(code)
    if code == 0:
        return "S"
    sign = "+" if code > 0 else "-"
    a = abs(code)
    return f"{sign}{_AXES[a - 1]}" if a <= 3 else f"{sign}R{_AXES[a - 4]}"


@dataclass(frozen=True)
class Dof:
    """A measured DOF: node, direction code, global position (m) or None, global unit
    direction vector (3,)."""

    node: int
    direction: int
    position_m: np.ndarray | None = None
    vector: np.ndarray = field(default=None)

    def __post_init__(self):
        if self.vector is None:
            v = np.zeros(3)
            a = abs(int(self.direction))
            if 1 <= a <= 3:
                v[a - 1] = math.copysign(1.0, self.direction)
            object.__setattr__(self, "vector", v)
        object.__setattr__(self, "vector", readonly(np.asarray(self.vector, float)))
        if self.position_m is not None:
            object.__setattr__(self, "position_m",
                               readonly(np.asarray(self.position_m, float)))

    @property
    def label(self) -> str:
        """``<node><direction>``, e.g. ``101+Z``."""
        return f"{self.node}{direction_text(self.direction)}"

    def same(self, other: "Dof") -> bool:
        return self.node == other.node and self.direction == other.direction


_DOF = re.compile(r"\s*(\d+)\s*([+-])\s*([XYZxyz])\s*")


def parse_dof(text: str, geometry, *, file: str, key: str) -> Dof:
    """A `Dof` of ``12+Z``, placed and turned global by the geometry's node."""
    m = _DOF.fullmatch(str(text))
    if not m:
        raise InputError("a DOF is a node number and a direction, e.g. 12+Z", file=file,
                         key=key, value=text)
    node = int(m.group(1))
    code = "XYZ".index(m.group(3).upper()) + 1
    code = code if m.group(2) == "+" else -code
    gnode = geometry.nodes.get(node) if geometry is not None else None
    pos = vec = None
    if gnode is not None:
        pos = gnode.at_m
        if gnode.frame is not None:
            vec = np.sign(code) * gnode.frame[abs(code) - 1]
    return Dof(node, code, pos, vec)


@dataclass(frozen=True)
class Record:
    """One function read from a file, already in SI (accelerance for an FRF, 0..1 for a
    coherence): ``where`` names it in messages (``dataset 7 (58, 3+Y / 1+Z)``)."""

    where: str
    kind: str                  # "frf" or "coherence"
    response: Dof
    reference: Dof
    version: int
    frequency_hz: np.ndarray
    values: np.ndarray
    estimator: str = ""        # "H1", "H2" or "" (ID line 1's first word when it says)


@dataclass(frozen=True)
class RunFRF:
    """One run of a measured set, the attributes the identification reads
    (`identification.pooled_runs.identify_test`): lines (Hz), accelerance H1 ((m/s^2)/N,
    channels x lines with one reference, channels x references x lines with several),
    coherence (same shape, or None) and the number of averages (or None)."""

    frequency_hz: np.ndarray
    H1: np.ndarray
    coherence: np.ndarray | None
    n_averages: int | None

    def __post_init__(self):
        for name in ("frequency_hz", "H1", "coherence"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, readonly(np.asarray(v)))


@dataclass(frozen=True)
class MeasuredFRFs:
    """A measured FRF set (module doc).

    Attributes
    ----------
    source:
        The file it was read from.
    channels:
        The DOFs of the FRFs' first axis (the responses, or with a roving hammer the hit
        DOFs), tuple of `Dof`.
    reference:
        The first of ``references``.
    roving_hammer:
        True when the channels are the file's references (the hit DOFs) and the
        references its responses (the fixed accelerometers).
    runs:
        `RunFRF` per run; ``pooled`` the one identified (the average or the only run).
    nodes:
        ``{node: global position, m}`` of the file's node datasets (may be empty).
    trace_lines:
        Node sequences of the file's trace lines (dataset 82), tuple of tuples.
    notes:
        What the reader did that a user should know (unit conversions, defaults), lines.
    exp_window_tau_s:
        The exponential window's time constant (s) the reader applied itself (time
        records through `timedata.hits_to_frfs`), None when it applied none.
    references:
        The DOFs of the references axis (the shared reference or fixed response; with
        several, the FRFs' second axis), tuple of `Dof`; default ``(reference,)``.
    """

    source: str
    channels: tuple
    reference: Dof
    roving_hammer: bool
    runs: tuple
    pooled: RunFRF
    nodes: dict
    trace_lines: tuple = ()
    notes: tuple = ()
    exp_window_tau_s: float | None = None
    references: tuple = ()

    def __post_init__(self):
        if not self.references:
            object.__setattr__(self, "references", (self.reference,))

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.pooled.frequency_hz

    @property
    def channel_labels(self) -> list:
        return [d.label for d in self.channels]

    @property
    def reference_labels(self) -> list:
        return [d.label for d in self.references]


def _g_label(label: str):
    """The factor of a label written with ``g`` for the standard gravity (``g``,
    ``g/N``, ``G/lbf``): hammerlab's unit table reads ``g`` as the gram, which no
    accelerance label means."""
    m = re.fullmatch(r"\s*[gG]\s*(/.*)?", label)
    if not m:
        return None
    from .. import units
    try:
        u = units.parse_unit("m/s^2" + (m.group(1) or ""))
    except units.UnitError:
        return None
    return u.factor * STANDARD_GRAVITY, u.dim


def _label_unit(label: str):
    """(factor to SI, dims) of a unit label, or None if hammerlab cannot read it."""
    from .. import units
    g = _g_label(label)
    if g is not None:
        return g
    text = label.strip().replace("**", "^")
    text = re.sub(r"s2\b", "s^2", text)
    try:
        u = units.parse_unit(text)
    except units.UnitError:
        return None
    return u.factor, tuple(float(x) for x in u.dim)


def _close(a: tuple, b: tuple) -> bool:
    return all(abs(float(x) - float(y)) < 1e-9 for x, y in zip(a, b))


def frf_factor(quantity: str, numerator_label: str, denominator_label: str,
               si_factor: float, *, where: str, file: str) -> float:
    """The factor that turns a record's values into SI (m, m/s or m/s^2 per N).

    ``quantity``: the numerator's (``acceleration``, ``velocity``, ``displacement``).
    The labels decide when they are written: a numerator label of the whole ratio
    (``g/N``, ``(m/s^2)/N``) alone, else the numerator label (``g``, ``mm/s``) over the
    denominator's (``N``, ``lbf``; blank: N). ``si_factor``: the factor from the file's
    unit system (dataset 164 and the exponents) used when both labels are blank. A label
    hammerlab cannot read, or of the wrong quantity, is refused."""
    want = _NUMERATOR[quantity]
    ratio = tuple(a - b for a, b in zip(want, _FORCE))
    num, den = numerator_label.strip(), denominator_label.strip()
    if not num and not den:
        return si_factor
    if num:
        u = _label_unit(num)
        if u is None:
            raise InputError(f"unknown unit {num!r} of the FRF's response", file=file,
                             key=where, value=num)
        if _close(u[1], ratio):
            return u[0]
        if not _close(u[1], want):
            raise InputError(f"unit {num!r} is not {quantity} (nor {quantity} per force)",
                             file=file, key=where, value=num)
        top = u[0]
    else:
        top = 1.0
    if not den:
        return top
    d = _label_unit(den)
    if d is None or not _close(d[1], _FORCE):
        raise InputError(f"unknown force unit {den!r} of the FRF's reference", file=file,
                         key=where, value=den)
    return top / d[0]


def to_accelerance(quantity: str, frequency_hz, values) -> np.ndarray:
    """Accelerance from an FRF of ``quantity`` per force at ``frequency_hz``: times ``i w``
    for mobility, ``-w^2`` for receptance (module doc)."""
    v = np.asarray(values, complex)
    w = 2 * np.pi * np.asarray(frequency_hz, float)
    if quantity == "acceleration":
        return v
    if quantity == "velocity":
        return 1j * w * v
    return -(w ** 2) * v


def _even_axis(rec: Record, file: str) -> None:
    f = rec.frequency_hz
    if f.size < 4:
        raise InputError(f"{f.size} lines: too few to identify", file=file, key=rec.where)
    df = np.diff(f)
    if not np.all(df > 0) or np.max(np.abs(df - df[0])) > 1e-6 * abs(df[0]):
        raise InputError("non-uniform frequency axis (the identification needs evenly "
                         "spaced lines)", file=file, key=rec.where)


def assemble(records, *, file: str, nodes: dict | None = None, trace_lines=(),
             n_averages=None, notes=()) -> MeasuredFRFs:
    """A `MeasuredFRFs` from a file's records (module doc); ``n_averages`` one count for
    every run, or ``{version: count}``, or None. Raises `InputError`."""
    records = list(records)
    frfs = [r for r in records if r.kind == "frf"]
    if not frfs:
        raise InputError("no frequency response function in the file (dataset 58 of "
                         "function type 4)", file=file)
    first = frfs[0]
    _even_axis(first, file)
    f0 = first.frequency_hz
    df = float(f0[1] - f0[0])
    for r in records:
        if r.frequency_hz.shape != f0.shape or np.max(np.abs(r.frequency_hz - f0)) > 1e-9 * df:
            raise InputError(f"its frequency axis differs from {first.where}'s "
                             f"({f0.size} lines from {f0[0]:g} Hz by {df:g} Hz): mixed "
                             "frequency axes", file=file, key=r.where)
    refs = _distinct([r.reference for r in frfs])
    rsps = _distinct([r.response for r in frfs])
    # roving: the file's references (hit DOFs) are the channels, by reciprocity
    roving = len(refs) > 1 and len(refs) > len(rsps)
    if roving:
        chan_of = lambda r: r.reference  # noqa: E731
        ref_of = lambda r: r.response  # noqa: E731
        channels, references = refs, rsps
    else:
        chan_of = lambda r: r.response  # noqa: E731
        ref_of = lambda r: r.reference  # noqa: E731
        channels, references = rsps, refs
    grid = len(references) > 1
    index = {d.label: i for i, d in enumerate(channels)}
    rindex = {d.label: k for k, d in enumerate(references)}
    versions = sorted({r.version for r in frfs})
    shape = (len(channels), len(references), f0.size)
    runs = {}
    for v in versions:
        H = np.full(shape, np.nan + 0j)
        coh = np.full(shape, np.nan)
        seen: dict = {}
        for r in (x for x in records if x.version == v):
            c, k = index.get(chan_of(r).label), rindex.get(ref_of(r).label)
            if c is None or k is None:
                continue
            if r.kind == "coherence":
                coh[c, k] = np.real(r.values)
                continue
            prev = seen.get((c, k))
            if prev is not None:
                if {prev.estimator, r.estimator} == {"H1", "H2"}:
                    if r.estimator == "H2":
                        continue
                else:
                    raise InputError(f"a second FRF of {r.response.label} / "
                                     f"{r.reference.label} in run {v} (first: {prev.where})",
                                     file=file, key=r.where)
            seen[(c, k)] = r
            H[c, k] = r.values
        _complete(seen, channels, references, roving, grid, v, file)
        n_v = n_averages.get(v) if isinstance(n_averages, dict) else n_averages
        weigh = bool(np.all(np.isfinite(coh))) and n_v is not None
        if not grid:
            H, coh = H[:, 0], coh[:, 0]
        runs[v] = RunFRF(f0, H, coh if weigh else None, n_v if weigh else None)
    notes = list(notes)
    if len(versions) > 1 and 0 in versions:
        pooled = runs.pop(0)
        run_list = tuple(runs[v] for v in sorted(runs))
    elif len(versions) > 1:
        run_list = tuple(runs[v] for v in versions)
        pooled = RunFRF(f0, np.mean([r.H1 for r in run_list], axis=0), None, None)
        notes.append(f"{len(run_list)} runs without an average (version 0): their mean "
                     "FRF is identified, with unit weights")
    else:
        pooled = runs[versions[0]]
        run_list = (pooled,)
    if pooled.coherence is None:
        notes.append("no coherence with a number of averages (--averages): unit weights, "
                     "the std is the fit's only")
    return MeasuredFRFs(source=file, channels=tuple(channels), reference=references[0],
                        roving_hammer=roving, runs=run_list, pooled=pooled,
                        nodes=dict(nodes or {}), trace_lines=tuple(trace_lines),
                        notes=tuple(notes), references=tuple(references))


def _complete(seen, channels, references, roving, grid, version, file) -> None:
    """Refuse a run that lacks a channel (one reference) or a pair of the grid, naming
    the first missing FRF as response / reference."""
    missing = [(c, k) for c in range(len(channels)) for k in range(len(references))
               if (c, k) not in seen]
    if not missing:
        return
    if not grid:
        names = ", ".join(channels[c].label for c, _ in missing)
        raise InputError(f"run {version} has no FRF of {names} (every run needs every "
                         "channel)", file=file, key=f"version {version}")
    c, k = missing[0]
    rsp, ref = (references[k], channels[c]) if roving else (channels[c], references[k])
    raise InputError(f"run {version} has no FRF of {rsp.label} / {ref.label} "
                     f"({len(missing)} of the {len(channels) * len(references)} pairs of "
                     f"{len(channels)} {'hit DOFs' if roving else 'responses'} x "
                     f"{len(references)} {'fixed responses' if roving else 'references'} "
                     "missing; a set of several references and responses needs every "
                     "pair)", file=file, key=f"version {version}")


def _distinct(dofs) -> list:
    out, seen = [], set()
    for d in dofs:
        if d.label not in seen:
            seen.add(d.label)
            out.append(d)
    return out
