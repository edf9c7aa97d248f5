"""Write stage_survey.uff: an impact survey of the Bao & Mao (2016) stage as a modal test
system (Simcenter Testlab, say) exports it, written with pyuff, not by hammerlab's writer.

The test: a roving hammer on 12 DOFs at 10 points of the stage's measurement geometry
(``configs/geometry.yaml``: the points and hit directions of ``hammerlab run survey``),
two fixed accelerometers, the survey's own references (coarse_1 along +Z, foot_1 along
+Y), 5 hits averaged per hammer DOF, lines every 0.5 Hz from 0 to 1100 Hz (the band of
the shipped survey).

The truth: the FRFs of hammerlab's stage model (``configs/stage.yaml``, its modes by
`hammerlab.structure.modal.modes`) between the hammer DOFs and the accelerometers
(`structure.modal.direct_frf` on the survey geometry's coordinate rows,
`survey.geometry.dof_rows`), the bare stage: no sensor or hitting-block mass. Each hit's
force spectrum is a 0.4 ms half-sine of 100 N peak, its amplitude scattered by 20 %; each
accelerometer adds complex Gaussian noise at a floor of 1 % of its median response. H1
and the ordinary coherence come from the 5 hits' auto and cross spectra (Bendat &
Piersol's estimators), so the coherence says how noisy each line is.

The file as an export looks:

* 151 header; 164 units "mm" (length factor 1000: node coordinates in mm);
* 2420 coordinate systems: system 2, the coarse stage's component frame (origin at the
  centre of its top face, rotated 90 degrees about z), in which the coarse stage's nodes
  are defined; and one displacement system per point on a side face (its local frame:
  z the face's outward normal, `survey.geometry.local_frame`), in which its DOFs are;
* 2411 nodes: all 19 points of the geometry, component-numbered (base 101.., coarse
  201.., fine 301.., air-foot 401..); 82 trace lines;
* one 58b (binary, double precision) per FRF, accelerometer response over hammer
  reference, in g/N (ordinate label ``g``, denominator ``N``), component names in the
  entity fields, ``5 averages`` in ID line 2; and one 58b coherence (function type 6)
  per FRF.

    python examples/measured/make_stage_survey.py          # rewrites stage_survey.uff
    hammerlab identify examples/measured/stage_survey.uff

The model modes this script prints are those the FRFs were made of.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

G = 9.80665
#: the fixed accelerometers (point, global direction): the shipped survey's references
ACCELEROMETERS = [("coarse_1", "+Z"), ("foot_1", "+Y")]
#: the roving hammer's DOFs (point, hit direction), a subset of the geometry's hits
HAMMER = [("base_1", "-Z"), ("base_3", "-Z"), ("base_5", "-Z"),
          ("coarse_1", "-Z"), ("coarse_1", "+X"), ("coarse_3", "-Z"), ("coarse_5", "-X"),
          ("fine_1", "-Z"), ("fine_1", "-X"), ("fine_3", "-Z"), ("fine_4", "-X"),
          ("foot_2", "+X")]
#: component numbering of the nodes
FIRST_NODE = {"base": 101, "coarse": 201, "fine": 301, "air_foot": 401}
COMPONENT = {"base": "base", "coarse": "coarse", "fine": "fine", "air_foot": "foot"}
#: the coarse stage's component frame: origin (mm), rows its x, y, z in global axes
COARSE_CS, COARSE_ORIGIN_MM = 2, np.array([0.0, -178.0, 274.0])
COARSE_AXES = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
DF_HZ, F_MAX_HZ = 0.5, 1100.0
N_HITS, PEAK_N, PULSE_S, HIT_SCATTER = 5, 100.0, 0.4e-3, 0.2
NOISE_FLOOR = 0.01
SEED = 26


def stage_and_modes():
    """The stage of configs/stage.yaml with its measurement geometry's points, the
    geometry, and the stage's modes."""
    from hammerlab.configio import resolve_config
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes
    from hammerlab.structure.model import assemble
    from hammerlab.survey.geometry import load_geometry, stage_with_geometry
    stage = load_stage(resolve_config("stage", "stage"))
    geometry = load_geometry(stage.geometry_path, stage)
    return stage_with_geometry(stage, geometry), geometry, modes(assemble(stage))


def true_frfs(stage, modes, f):
    """Accelerance (m/s^2)/N, (accelerometers, hammer DOFs, lines)."""
    from hammerlab.structure.config import DIRECTIONS
    from hammerlab.structure.modal import direct_frf
    from hammerlab.survey.geometry import dof_rows
    out = dof_rows(stage, [(p, np.array(DIRECTIONS[d], float)) for p, d in ACCELEROMETERS])
    inn = dof_rows(stage, [(p, np.array(DIRECTIONS[d], float)) for p, d in HAMMER])
    return direct_frf(modes, out, inn, f)


def measure(H, f, rng):
    """(H1, coherence) of ``N_HITS`` hits per hammer DOF: half-sine force spectra of
    scattered amplitude, accelerometer noise at ``NOISE_FLOOR`` of its median response
    (module doc)."""
    w = 2 * np.pi * f
    # spectrum of a half-sine pulse of duration T and peak P: P T pi / 2 ... its shape
    T = PULSE_S
    with np.errstate(divide="ignore", invalid="ignore"):
        pulse = PEAK_N * (np.pi * T) * (1 + np.exp(-1j * w * T)) / (np.pi ** 2 - (w * T) ** 2)
    n_acc, n_ham, n_f = H.shape
    F = (1 + HIT_SCATTER * rng.standard_normal((n_ham, N_HITS)))[:, :, None] * pulse
    Y = H[:, :, None, :] * F[None]                       # (acc, ham, hit, lines)
    floor = NOISE_FLOOR * np.median(np.abs(Y), axis=(1, 2, 3))
    Y = Y + floor[:, None, None, None] * (rng.standard_normal(Y.shape)
                                          + 1j * rng.standard_normal(Y.shape)) / np.sqrt(2)
    gff = np.sum(np.abs(F) ** 2, axis=1)[None]           # (1, ham, lines)
    gfy = np.sum(np.conj(F)[None] * Y, axis=2)
    gyy = np.sum(np.abs(Y) ** 2, axis=2)
    return gfy / gff, np.abs(gfy) ** 2 / (gff * gyy)


def _node_numbers(geometry):
    count = dict(FIRST_NODE)
    out = {}
    for p in geometry.points:
        out[p.name] = count[p.body]
        count[p.body] += 1
    return out


def _dir_code(point, direction: str) -> int:
    from hammerlab.survey.geometry import local_direction_code
    return local_direction_code(point.frame, direction)


def write(path):
    import pyuff
    stage, geometry, modes = stage_and_modes()
    f = np.arange(0.0, F_MAX_HZ + DF_HZ / 2, DF_HZ)
    H1, coh = measure(true_frfs(stage, modes, f), f, np.random.default_rng(SEED))
    nodes = _node_numbers(geometry)
    pts = {p.name: p for p in geometry.points}
    side = [p for p in geometry.points if p.normal != "+Z"]
    disp_cs = {p.name: 10 + k for k, p in enumerate(side)}
    cs_labels = [COARSE_CS] + [disp_cs[p.name] for p in side]
    cs_mats = [np.vstack([COARSE_AXES, COARSE_ORIGIN_MM])] + [
        np.vstack([p.frame_matrix, np.zeros(3)]) for p in side]
    sets = [pyuff.prepare_151(model_name="stage survey", description="roving hammer, "
                              "2 fixed accelerometers", db_app="make_stage_survey.py",
                              program="pyuff",
                              date_db_created="22-Dec-26", time_db_created="00:00:00",
                              date_db_saved="22-Dec-26", time_db_saved="00:00:00",
                              date_db_written="22-Dec-26", time_db_written="00:00:00"),
            pyuff.prepare_164(units_code=5, units_description="mm (milli newton)",
                              temp_mode=2, length=1000.0, force=1000.0, temp=1.0,
                              temp_offset=273.15),
            pyuff.prepare_2420(Part_UID=1, Part_Name="stage survey",
                               CS_sys_labels=cs_labels, CS_types=[0] * len(cs_labels),
                               CS_colors=[8] * len(cs_labels),
                               CS_names=["coarse"] + [f"{p.name} local" for p in side],
                               CS_matrices=cs_mats)]
    num, def_cs, dcs, xyz = [], [], [], []
    for p in geometry.points:
        at_mm = 1000.0 * np.asarray(p.at_m)
        if p.body == "coarse":            # defined in the coarse stage's component frame
            at_mm = COARSE_AXES @ (at_mm - COARSE_ORIGIN_MM)
            def_cs.append(COARSE_CS)
        else:
            def_cs.append(0)
        num.append(nodes[p.name])
        dcs.append(disp_cs.get(p.name, 0))
        xyz.append(at_mm)
    xyz = np.array(xyz)
    sets.append(pyuff.prepare_2411(node_nums=num, def_cs=def_cs, disp_cs=dcs,
                                   color=[1] * len(num), x=xyz[:, 0], y=xyz[:, 1],
                                   z=xyz[:, 2]))
    for k, line in enumerate(geometry.trace_lines):
        seq = [nodes[n] if n is not None else 0 for n in line.points]
        sets.append(pyuff.prepare_82(trace_num=k + 1, n_nodes=len(seq), color=2,
                                     id=line.label, nodes=np.array(seq)))
    for a, (ap, ad) in enumerate(ACCELEROMETERS):
        for h, (hp, hd) in enumerate(HAMMER):
            rsp, ref = pts[ap], pts[hp]
            common = dict(
                binary=1, id3="", id4="", id5="", ver_num=0, load_case_id=0,
                rsp_ent_name=COMPONENT[rsp.body], rsp_node=nodes[ap],
                rsp_dir=_dir_code(rsp, ad), ref_ent_name=COMPONENT[ref.body],
                ref_node=nodes[hp], ref_dir=_dir_code(ref, hd), num_pts=f.size,
                abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=DF_HZ, z_axis_value=0.0,
                abscissa_spec_data_type=18, abscissa_len_unit_exp=0,
                abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0,
                abscissa_axis_units_lab="Hz", z_axis_spec_data_type=0,
                z_axis_len_unit_exp=0, z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0,
                z_axis_axis_units_lab="", x=f)
            name = f"{COMPONENT[rsp.body]}:{ap.split('_')[1]}:{ad}/" \
                   f"{COMPONENT[ref.body]}:{hp.split('_')[1]}:{hd}"
            sets.append(pyuff.prepare_58(
                id1=f"FRF {name}", id2=f"roving hammer, {N_HITS} averages", func_type=4,
                ord_data_type=6, ordinate_spec_data_type=12, ordinate_len_unit_exp=1,
                ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0,
                ordinate_axis_units_lab="g", orddenom_spec_data_type=13,
                orddenom_len_unit_exp=0, orddenom_force_unit_exp=1,
                orddenom_temp_unit_exp=0, orddenom_axis_units_lab="N",
                data=(H1[a, h] / G), **common))
            sets.append(pyuff.prepare_58(
                id1=f"Coherence {name}", id2=f"roving hammer, {N_HITS} averages",
                func_type=6, ord_data_type=4, ordinate_spec_data_type=0,
                ordinate_len_unit_exp=0, ordinate_force_unit_exp=0,
                ordinate_temp_unit_exp=0, ordinate_axis_units_lab="",
                orddenom_spec_data_type=0, orddenom_len_unit_exp=0,
                orddenom_force_unit_exp=0, orddenom_temp_unit_exp=0,
                orddenom_axis_units_lab="", data=coh[a, h], **common))
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    if tmp.exists():
        tmp.unlink()
    pyuff.UFF(str(tmp)).write_sets(sets, mode="add")
    tmp.write_bytes(_true_byte_counts(tmp.read_bytes()))
    tmp.replace(p)
    return p, modes


_58B = re.compile(rb"^    58b(\s+\d+\s+\d+\s+\d+)(\s+\d+)(.*)$", re.MULTILINE)


def _true_byte_counts(raw: bytes) -> bytes:
    """pyuff's 58b headers count half the bytes of complex values; write the count of the
    bytes that follow (a correct exporter's), from each record's data type and number of
    points (record 7)."""
    out, at = [], 0
    for m in _58B.finditer(raw):
        rec7 = raw[m.end():].split(b"\n")[7].split()
        size = {2: 4, 4: 8, 5: 8, 6: 16}[int(rec7[0])] * int(rec7[1])
        out.append(raw[at:m.start(2)] + b"%12d" % size)
        at = m.end(2)
    return b"".join(out) + raw[at:]


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else \
        Path(__file__).with_name("stage_survey.uff")
    out, modes = write(target)
    for k, (fn, z, rigid) in enumerate(zip(modes.frequency_hz, modes.damping_ratio,
                                           modes.rigid)):
        if not rigid and fn <= F_MAX_HZ:
            print(f"model mode {k + 1}: {fn:.3f} Hz, damping {100 * z:.3f} %, "
                  f"{modes.labels[k].text()}")
    print(f"wrote {out} ({out.stat().st_size} bytes)")
