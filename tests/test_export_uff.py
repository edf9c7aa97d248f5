"""The UFF export: read back with pyuff (values, DOFs, function types, units), the 58b bytes
checked without pyuff, every fixed-width field's width, and no two functions alike.

One short test 3 (2 runs of 5 hits) is written to HDF5 once; the UFFs are made from that
file: the default (run average), ``runs=True`` in ASCII and ``runs=True`` in binary 58b.
"""

from __future__ import annotations

import re
from collections import Counter

import numpy as np
import pytest
from click.testing import CliRunner

pyuff = pytest.importorskip("pyuff")

from hammerlab.cli import cli  # noqa: E402
from hammerlab.export.hdf5 import read_result, write_result  # noqa: E402
from hammerlab.export.uff import (FREQUENCY_AXIS, Function58, TraceLine,  # noqa: E402
                                  dataset58, write_uff)
from hammerlab.virtual_test.chain import run_test  # noqa: E402
from hammerlab.virtual_test.config import load_test  # noqa: E402

SMALL = {"acquisition": {"runs": 2, "hits_per_run": 5}}
FRF_REL = 1e-11        # 4E20.12: 13 significant digits
SHAPE_REL = 1e-5       # 6E13.5 / 1P3E13.5: 6 significant digits
POOL_REL = 1e-14       # the average's spectra pooled here and by the writer: round-off
TESTLAB_ORDER = [151, 164, 18, 15]   # a Testlab geometry export (pyuff's test data,
#                                      "TestLab 161 164 18 15 82.uff") starts so; then
#                                      2420 and 2411 (SDynPy's geometry), then the 82s


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    result = run_test(load_test("test3", overrides=SMALL))
    d = tmp_path_factory.mktemp("uff")
    h5 = write_result(result, d / "test3.h5")
    paths = {"average": write_uff(h5, d / "average.uff"),
             "runs": write_uff(h5, d / "runs.uff", runs=True),
             "binary": write_uff(h5, d / "binary.uff", runs=True, binary=True)}
    sets = {k: pyuff.UFF(str(p)).read_sets() for k, p in paths.items()}
    return result, read_result(h5), paths, sets


def _by_type(sets, t):
    return [s for s in sets if s["type"] == t]


def _name(s):
    """The function's name: the first word of ID line 1 (H1, H2, Coherence, Gff, ...)."""
    return s["id1"].split()[0]


def _expected(stored):
    """(version, name, channel or None) -> the data a function must hold, computed here:
    the runs' stored estimates, the stored average H1/H2/coherence, and the average's
    spectral densities as the runs' densities weighted by their hits."""
    want = {}
    for r in stored.runs:
        f = r.frf
        want[(r.run, "Gff", None)] = f.Gff
        for k in range(f.n_channels):
            for name, arr in (("H1", f.H1), ("H2", f.H2), ("Coherence", f.coherence),
                              ("Gyy", f.Gyy), ("Gfy", f.Gfy)):
                want[(r.run, name, k)] = arr[k]
    w = np.array([r.frf.n_averages for r in stored.runs], float)
    avg = {"H1": stored.average["H1"], "H2": stored.average["H2"],
           "Coherence": stored.average["coherence"]}
    for name in ("Gff", "Gyy", "Gfy"):
        avg[name] = sum(wi * getattr(r.frf, name) for wi, r in zip(w, stored.runs)) / w.sum()
    want[(0, "Gff", None)] = avg["Gff"]
    for k in range(stored.runs[0].frf.n_channels):
        for name in ("H1", "H2", "Coherence", "Gyy", "Gfy"):
            want[(0, name, k)] = avg[name][k]
    return want


def _rtol(key, binary: bool) -> float:
    """Binary data are the file's doubles: bit for bit, but for the average's spectra,
    which this test pools on its own (the writer with `pool`): round-off apart."""
    if not binary:
        return FRF_REL
    return POOL_REL if key[0] == 0 and key[1] in ("Gff", "Gyy", "Gfy") else 0.0


def _channel_of(stored, s):
    if _name(s) == "Gff":
        return None
    node = {c["uff_node"]: c["index"] for c in stored.channels if c["role"] == "response"}
    return node[s["rsp_node"]]


def test_average_by_default_every_run_on_request(files):
    _, stored, _, sets = files
    n_ch = stored.runs[0].frf.n_channels
    per_set = 1 + 5 * n_ch          # Gff, then H1, H2, coherence, Gyy, Gfy per channel
    default = _by_type(sets["average"], 58)
    assert len(default) == per_set
    assert {s["ver_num"] for s in default} == {0}
    runs = _by_type(sets["runs"], 58)
    assert len(runs) == per_set * (1 + len(stored.runs))
    assert Counter(s["ver_num"] for s in runs) == Counter(
        {v: per_set for v in [0, *(r.run for r in stored.runs)]})
    for s in runs:
        v = s["ver_num"]
        assert s["id2"].startswith(f"test3/run_{v:02d} " if v else "test3/average ")


@pytest.mark.parametrize("kind", ["runs", "binary"])
def test_every_function_reads_back_with_its_values(files, kind):
    result, stored, _, sets = files
    want = _expected(stored)
    seen = set()
    for s in _by_type(sets[kind], 58):
        key = (s["ver_num"], _name(s), _channel_of(stored, s))
        seen.add(key)
        ref = want[key]
        assert s["binary"] == (kind == "binary")
        assert np.iscomplexobj(s["data"]) == np.iscomplexobj(ref)
        assert s["ord_data_type"] == (6 if np.iscomplexobj(ref) else 4)
        np.testing.assert_allclose(s["data"], ref, rtol=_rtol(key, kind == "binary"), atol=0)
        np.testing.assert_allclose(s["x"], result.frequency_hz, rtol=0, atol=1e-9)
        assert s["num_pts"] == result.frequency_hz.size and s["abscissa_spacing"] == 1
    assert seen == set(want)


def test_pooled_spectra_give_the_stored_average_frf(files):
    """The average's Gff/Gyy/Gfy (pooled here, not in the HDF5) and its stored H1, H2 and
    coherence are one estimate: H1 = Gfy/Gff, H2 = Gyy/conj(Gfy), coh = |Gfy|^2/(Gff Gyy)."""
    _, stored, _, sets = files
    avg = {(_name(s), _channel_of(stored, s)): s["data"]
           for s in _by_type(sets["binary"], 58) if s["ver_num"] == 0}
    gff = avg[("Gff", None)]
    for k in range(stored.runs[0].frf.n_channels):
        gfy, gyy = avg[("Gfy", k)], avg[("Gyy", k)]
        np.testing.assert_allclose(avg[("H1", k)], gfy / gff, rtol=1e-12)
        np.testing.assert_allclose(avg[("H2", k)], gyy / np.conj(gfy), rtol=1e-12)
        np.testing.assert_allclose(avg[("Coherence", k)], abs(gfy) ** 2 / (gff * gyy),
                                   rtol=1e-12)


# name -> (function type, ordinate (type, length exp, force exp, units label),
#          denominator (type, length exp, force exp, units label))
CHARACTERISTICS = {
    "H1": (4, (12, 1, 0, "m/s^2"), (13, 0, 1, "N")),
    "H2": (4, (12, 1, 0, "m/s^2"), (13, 0, 1, "N")),
    "Coherence": (6, (1, 0, 0, "1"), (0, 0, 0, "NONE")),
    "Gff": (2, (1, 0, 2, "N^2/Hz"), (0, 0, 0, "NONE")),
    "Gyy": (2, (1, 2, 0, "(m/s^2)^2/Hz"), (0, 0, 0, "NONE")),
    "Gfy": (3, (1, 1, 1, "N (m/s^2)/Hz"), (0, 0, 0, "NONE")),
}


def test_function_types_units_and_dofs(files):
    _, stored, _, sets = files
    pts = {p["name"]: p["uff_node"] for p in stored.model["points"]}
    rsp = (pts["y_stator_top"], 3)          # test 3: response y_stator_top +Z
    ref = (pts["y_slider_top"], -3)         # reference y_slider_top -Z
    for s in _by_type(sets["runs"], 58):
        name = _name(s)
        ftype, (o_t, o_l, o_f, o_u), (d_t, d_l, d_f, d_u) = CHARACTERISTICS[name]
        assert s["func_type"] == ftype
        assert (s["abscissa_spec_data_type"], s["abscissa_axis_units_lab"]) == (18, "Hz")
        assert (s["ordinate_spec_data_type"], s["ordinate_len_unit_exp"],
                s["ordinate_force_unit_exp"], s["ordinate_temp_unit_exp"],
                s["ordinate_axis_units_lab"]) == (o_t, o_l, o_f, 0, o_u)
        assert (s["orddenom_spec_data_type"], s["orddenom_len_unit_exp"],
                s["orddenom_force_unit_exp"], s["orddenom_axis_units_lab"]) == \
            (d_t, d_l, d_f, d_u)
        assert s["load_case_id"] == 0       # the reference DOF counts only at load case 0
        want_rsp, want_ref = {"Gff": (ref, ref), "Gyy": (rsp, rsp)}.get(name, (rsp, ref))
        assert (s["rsp_node"], s["rsp_dir"]) == want_rsp
        assert (s["ref_node"], s["ref_dir"]) == want_ref
        assert s["rsp_ent_name"] == f"{want_rsp[0]}{'+' if want_rsp[1] > 0 else '-'}Z"
        assert s["ref_ent_name"] == f"{want_ref[0]}{'+' if want_ref[1] > 0 else '-'}Z"
        pair = "y_slider_top:-Z" if name == "Gff" else (
            "y_stator_top:+Z" if name == "Gyy" else "y_stator_top:+Z / y_slider_top:-Z")
        assert s["id1"] == f"{name} {pair}"
        assert name.split()[0] in s["id4"] or name == "Coherence"


def test_no_two_functions_can_be_mistaken_for_each_other(files):
    """What an importer sees of a function: type, DOF pair, load case, version, ID line 1.
    Any two exported functions must differ there, and their ids must be unique."""
    for kind in ("average", "runs", "binary"):
        f58 = _by_type(files[3][kind], 58)
        seen = Counter((s["func_type"], s["rsp_node"], s["rsp_dir"], s["ref_node"],
                        s["ref_dir"], s["load_case_id"], s["ver_num"], s["id1"], s["id2"])
                       for s in f58)
        twins = [k for k, n in seen.items() if n > 1]
        assert not twins, f"{kind}: functions that cannot be told apart: {twins}"
        ids = Counter(s["func_id"] for s in f58)
        assert all(n == 1 for n in ids.values()) and min(ids) >= 1, f"{kind}: {ids}"


def test_nodes_coordinate_systems_and_trace_lines(files):
    result, stored, _, sets = files
    s = sets["average"]
    assert [d["type"] for d in s[:len(TESTLAB_ORDER)]] == TESTLAB_ORDER
    types = [d["type"] for d in s]
    first55, first58 = types.index(55), types.index(58)
    assert types[4:6] == [2420, 2411]
    assert set(types[6:first55]) == {82} and set(types[first55:first58]) == {55}
    stage = result.stage
    want = {i + 1: stage.reference_m(b.name) for i, b in enumerate(stage.bodies)}
    want.update({101 + i: stage.point_position_m(n) for i, n in enumerate(stage.points)})
    (nodes,) = _by_type(s, 15)
    got = {int(n): np.array([x, y, z]) for n, x, y, z in
           zip(nodes["node_nums"], nodes["x"], nodes["y"], nodes["z"])}
    assert set(got) == set(want)
    for n, xyz in want.items():
        np.testing.assert_allclose(got[n], xyz, rtol=SHAPE_REL, atol=1e-9)
    # every node displaces in its own system (dataset 18, numbered like the node)
    assert list(map(int, nodes["disp_cs"])) == list(map(int, nodes["node_nums"]))
    assert set(map(int, nodes["def_cs"])) == {0}
    (cs,) = _by_type(s, 18)
    assert sorted(map(int, cs["cs_num"])) == sorted(want)
    assert set(map(int, cs["cs_type"])) == {0} and set(map(int, cs["method"])) == {1}
    for num, o, xp, xzp in zip(cs["cs_num"], cs["ref_o"], cs["x_point"], cs["xz_point"]):
        np.testing.assert_allclose(o, want[int(num)], rtol=SHAPE_REL, atol=1e-9)
        np.testing.assert_allclose(xp - o, [1, 0, 0], atol=SHAPE_REL)   # axes = global
        np.testing.assert_allclose(xzp - o, [1, 0, 1], atol=SHAPE_REL)
    # 2411: the same nodes and positions, in system 1 = the global system of 2420
    (n2411,) = _by_type(s, 2411)
    assert list(map(int, n2411["node_nums"])) == list(map(int, nodes["node_nums"]))
    assert set(map(int, n2411["def_cs"])) == {1}
    assert list(map(int, n2411["disp_cs"])) == list(map(int, nodes["node_nums"]))
    for n, x, y, z in zip(n2411["node_nums"], n2411["x"], n2411["y"], n2411["z"]):
        np.testing.assert_allclose([x, y, z], want[int(n)], rtol=1e-15, atol=1e-15)
    (c2420,) = _by_type(s, 2420)
    mats = dict(zip(map(int, c2420["CS_sys_labels"]), c2420["CS_matrices"]))
    assert set(mats) == set(want) and set(map(int, c2420["CS_types"])) == {0}
    np.testing.assert_array_equal(mats[1], np.vstack([np.eye(3), np.zeros(3)]))
    for num, m in mats.items():
        np.testing.assert_array_equal(m[:3], np.eye(3))            # axes = global
        if num != 1:
            np.testing.assert_allclose(m[3], want[num], rtol=1e-15, atol=1e-15)
    # one closed loop per body with points, through them in point-table order
    loops = {}
    for i, name in enumerate(stage.points):
        loops.setdefault(stage.points[name].body, []).append(101 + i)
    want_lines = [v + [v[0]] if len(v) > 2 else v for b in stage.bodies
                  if len(v := loops.get(b.name, [])) >= 2]
    lines = _by_type(s, 82)
    assert [list(map(int, t["nodes"])) for t in lines] == want_lines
    assert [int(t["n_nodes"]) for t in lines] == [len(v) for v in want_lines]


def test_model_modes_at_body_and_point_nodes(files):
    result, stored, _, sets = files
    modes = result.modes
    f55 = [s for s in _by_type(sets["average"], 55) if s["analysis_type"] == 2]
    assert len(f55) == modes.n_modes
    stage = result.stage
    for s in f55:
        r = s["mode_n"] - 1
        assert s["freq"] == pytest.approx(modes.frequency_hz[r], rel=SHAPE_REL)
        assert s["modal_damp_vis"] == pytest.approx(modes.damping_ratio[r], rel=SHAPE_REL)
        vals = {int(n): np.array([s[f"r{k}"][i] for k in range(1, 7)])
                for i, n in enumerate(s["node_nums"])}
        phi = modes.shapes[:, r]
        scale = np.max(np.abs(phi))
        for i in range(len(stage.bodies)):
            np.testing.assert_allclose(vals[i + 1], phi[6 * i:6 * i + 6], rtol=SHAPE_REL,
                                       atol=SHAPE_REL * scale)
        for i, name in enumerate(stage.points):
            for k, d in enumerate(np.eye(3)):
                want = modes.participation(name, d)[r]      # the model's own point rows
                assert vals[101 + i][k] == pytest.approx(want, rel=SHAPE_REL,
                                                         abs=SHAPE_REL * scale)


def test_header_and_units(files):
    _, stored, paths, sets = files
    (units,) = _by_type(sets["average"], 164)
    assert units["units_code"] == 1
    assert (units["length"], units["force"], units["temp"]) == (1.0, 1.0, 1.0)
    (head,) = _by_type(sets["average"], 151)
    assert head["model_name"] == paths["average"].parent.joinpath("test3.h5").name
    assert head["program"].startswith("hammerlab ")
    created = stored.attrs["created_utc"]           # 2026-12-15T16:02:44+00:00
    y, mo, d = created[:10].split("-")
    month = "Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split()[int(mo) - 1]
    assert head["date_db_created"] == f"{d}-{month}-{y[2:]}"
    assert head["time_db_created"] == created[11:19]
    for s in _by_type(sets["average"], 58):
        assert s["id3"] == f"{d}-{month}-{y[2:]} {created[11:19]}"


# ------------------------------------------------------------------ bytes, not pyuff

def _ascii_line(buf: bytes, pos: int) -> tuple[str, int]:
    end = buf.index(b"\n", pos)
    return buf[pos:end].decode("ascii"), end + 1


def test_58b_byte_counts_checked_byte_by_byte(files):
    """Walk the binary file without pyuff: each 58b identifier line names the bytes that
    follow its 11 ASCII lines; exactly that many bytes of little-endian doubles come next,
    then the closing -1 right away; the values are the HDF5's, bit for bit (`_rtol`)."""
    _, stored, paths, _ = files
    want = _expected(stored)
    node = {c["uff_node"]: c["index"] for c in stored.channels if c["role"] == "response"}
    buf = paths["binary"].read_bytes()
    pos, n58 = 0, 0
    while pos < len(buf):
        start, pos = _ascii_line(buf, pos)
        assert start == "    -1", (pos, start)
        ident, pos = _ascii_line(buf, pos)
        if ident[:7] != "    58b":
            assert "b" not in ident
            end = buf.index(b"\n    -1\n", pos)       # an ASCII dataset: to its -1
            pos = end + len(b"\n    -1\n")
            continue
        n58 += 1
        # Format (I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12): 79 characters
        widths = [6, 1, 6, 6, 12, 12, 6, 6, 12, 12]
        assert len(ident) == sum(widths)
        cuts = np.cumsum([0, *widths])
        f = [ident[a:b] for a, b in zip(cuts[:-1], cuts[1:])]
        assert f[1] == "b" and int(f[2]) == 1 and int(f[3]) == 2   # little endian, IEEE
        assert int(f[4]) == 11 and all(int(x) == 0 for x in f[6:])
        n_bytes = int(f[5])
        lines = []
        for _ in range(11):
            line, pos = _ascii_line(buf, pos)
            lines.append(line)
        rec6, rec7 = lines[5], lines[6]
        kind, n_pts = int(rec7[0:10]), int(rec7[10:20])
        assert kind in (4, 6)
        assert n_bytes == n_pts * (16 if kind == 6 else 8)
        raw = buf[pos:pos + n_bytes]
        assert len(raw) == n_bytes
        pos += n_bytes
        assert buf[pos:pos + 7] == b"    -1\n", "closing -1 must follow the data directly"
        pos += 7
        values = np.frombuffer(raw, dtype="<f8")
        data = values[0::2] + 1j * values[1::2] if kind == 6 else values
        name, version = lines[0].split()[0], int(rec6[15:20])
        rsp_node = int(rec6[41:51])
        key = (version, name, None if name == "Gff" else node[rsp_node])
        np.testing.assert_allclose(data, want[key], rtol=_rtol(key, True), atol=0)
    assert pos == len(buf) and n58 == len(want)


# the layout of every record, per dataset: the record's length, or a regex of its fields
FIELD = {"I5": r"[ -]*\d+", "E13": r".{13}", "E20": r".{20}"}


def _check_fixed_width(block: list[str]) -> None:
    """Every line of one ASCII dataset has the width its format gives."""
    t = int(block[0])
    body = block[1:]
    if t == 151:
        assert [len(x) for x in body] == [80, 80, 80, 50, 20, 80, 20]
    elif t == 164:
        assert [len(x) for x in body] == [40, 75, 25]
        assert all(len(v) == 25 for v in re.findall(r".{25}", body[1]))
    elif t == 18:
        assert len(body) % 4 == 0
        for i in range(0, len(body), 4):
            assert [len(x) for x in body[i:i + 4]] == [50, 40, 78, 39]
    elif t == 15:
        assert all(len(x) == 79 for x in body)
    elif t == 2420:
        assert [len(x) for x in body[:2]] == [10, 80]
        rest = body[2:]
        assert len(rest) % 6 == 0
        for i in range(0, len(rest), 6):
            assert [len(x) for x in rest[i:i + 6]] == [30, 80] + [75] * 4
            for line in rest[i + 2:i + 6]:
                for cell in re.findall(r".{25}", line):
                    assert re.fullmatch(r" *-?\d\.\d{16}E[+-]\d\d", cell), cell
    elif t == 2411:
        assert len(body) % 2 == 0
        assert all(len(x) == (40 if i % 2 == 0 else 75) for i, x in enumerate(body))
    elif t == 82:
        n = int(body[0][10:20])
        assert len(body[0]) == 30 and len(body[1]) == 80
        rows = body[2:]
        assert [len(x) for x in rows] == [80] * (n // 8) + ([10 * (n % 8)] if n % 8 else [])
    elif t == 55 and int(body[5][10:20]) == 2:          # a model mode: normal mode
        assert [len(x) for x in body[:8]] == [80] * 5 + [60, 40, 52]
        assert all(len(x) == (10 if i % 2 == 0 else 78) for i, x in enumerate(body[8:]))
    elif t == 55:                     # an identified mode: complex eigenvalue
        assert int(body[5][10:20]) == 3
        assert [len(x) for x in body[:8]] == [80] * 5 + [60, 40, 78]
        assert re.fullmatch(r"[ \d-]{20} {9}8 {8}13 {40}", body[4]), body[4]   # 4I10
        assert all(len(x) == (10 if i % 2 == 0 else 78) for i, x in enumerate(body[8:]))
    elif t == 58:
        assert [len(x) for x in body[:5]] == [80] * 5
        rec6 = body[5]
        assert len(rec6) == 80 and rec6[30] == " " and rec6[55] == " "
        for name in (rec6[31:41], rec6[56:66]):      # 10A1 entity names: node + direction
            assert re.fullmatch(r"\d+[+-](X|Y|Z) *", name), name
        assert len(body[6]) == 69
        for rec in body[7:11]:
            assert len(rec) == 67 and rec[25] == " " and rec[46] == " "
        data = body[11:]
        assert all(len(x) == 80 for x in data[:-1]) and len(data[-1]) in (20, 40, 60, 80)
        for line in data:
            for cell in re.findall(r".{20}", line):
                assert re.fullmatch(r" *-?\d\.\d{12}E[+-]\d\d", cell), cell
    else:
        raise AssertionError(f"unexpected dataset {t}")


def test_every_fixed_width_field_has_its_width(files):
    _, _, paths, _ = files
    text = paths["runs"].read_text(encoding="ascii")
    lines = text.split("\n")
    assert lines[-1] == "" and all(len(x) <= 80 for x in lines)
    blocks, cur = [], None
    for line in lines[:-1]:
        if line == "    -1":
            if cur is None:
                cur = []
            else:
                blocks.append(cur)
                cur = None
        else:
            cur.append(line)
    assert cur is None and blocks
    assert {int(b[0]) for b in blocks} == {151, 164, 18, 15, 2420, 2411, 82, 55, 58}
    for b in blocks:
        _check_fixed_width(b)


def test_values_outside_a_two_digit_exponent():
    fn = Function58(("a", "b", "c", "d", "e"), 2, 1, 0, 0, ("1+Z", 1, 3), ("1+Z", 1, 3),
                    0.0, 0.5, FREQUENCY_AXIS, FREQUENCY_AXIS)
    text = dataset58(fn, np.array([1e-120, -2.5e-101, 2.5e-99, 3.0])).decode("ascii")
    cells = re.findall(r".{20}", text.splitlines()[-2])
    assert [float(c) for c in cells] == [0.0, 0.0, 2.5e-99, 3.0]
    with pytest.raises(ValueError):
        dataset58(fn, np.array([1e100]))
    with pytest.raises(ValueError):
        Function58(("a", "b", "c", "d", "e"), 2, 1, 0, 0, ("y_stator_top", 1, 3),
                   ("1+Z", 1, 3), 0.0, 0.5, FREQUENCY_AXIS, FREQUENCY_AXIS)


def test_explicit_trace_lines_with_moves(files, tmp_path):
    _, stored, paths, _ = files
    h5 = paths["average"].parent / "test3.h5"
    lines = [TraceLine(7, "x frame", (101, 102, 0, 104, 105, 106, 101, 102, 103, 104)),
             TraceLine(8, "pair", (105, 106), 3)]
    out = write_uff(h5, tmp_path / "traces.uff", trace_lines=lines)
    got = _by_type(pyuff.UFF(str(out)).read_sets(), 82)
    assert [(int(t["trace_num"]), int(t["n_nodes"]), t["id"], list(map(int, t["nodes"])))
            for t in got] == [(t.number, len(t.nodes), t.label, list(t.nodes)) for t in lines]
    with pytest.raises(ValueError):
        TraceLine(1, "too long", tuple(range(1, 252)))
    with pytest.raises(ValueError):
        TraceLine(1, "starts with a move", (0, 101, 102))


def test_cli_options(files, tmp_path):
    _, _, paths, _ = files
    h5 = paths["average"].parent / "test3.h5"
    target = tmp_path / "cli.uff"
    res = CliRunner().invoke(cli, ["export", str(h5), "--uff", str(target), "--runs",
                                   "--binary"])
    assert res.exit_code == 0, res.output
    assert target.stat().st_size == paths["binary"].stat().st_size
    sets = pyuff.UFF(str(target)).read_sets()
    assert {s["ver_num"] for s in _by_type(sets, 58)} == {0, 1, 2}
    assert all(s["binary"] == 1 for s in _by_type(sets, 58))
