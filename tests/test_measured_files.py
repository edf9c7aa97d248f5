"""Universal files hammerlab did not write, through `hammerlab identify` (a real process):
a file SDynPy wrote from its own beam model (tests/data/third_party) identified within
tolerance of the modes SDynPy wrote beside it; files with the pitfalls pyuff's users met
(58b byte counts and stray line ends, no 164, local coordinate systems by 2420 and by 18,
uneven abscissa flags, real ordinates, zero-padded and truncated records, CRLF lines),
each read right with its assumption printed as a note or refused in one line naming the
file and the record; and a survey's own UFF export read back and identified."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pyuff = pytest.importorskip("pyuff")

DATA = Path(__file__).resolve().parent / "data" / "third_party"


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *args], capture_output=True, text=True)


def _sdynpy_modes(path):
    """(frequency Hz, damping ratio, {node: +Z shape}) of the modes SDynPy wrote in the
    file's datasets 55 that move the FRFs' +Z DOFs (not the rigid-body modes), read with
    pyuff."""
    out = []
    for s in pyuff.UFF(str(path)).read_sets():
        if s["type"] == 55 and float(s["freq"]) > 1.0 and np.max(np.abs(s["r3"])) > 1e-6:
            out.append((float(s["freq"]), float(s["modal_damp_vis"]),
                        dict(zip((int(n) for n in s["node_nums"]), s["r3"]))))
    return sorted(out, key=lambda m: m[0])


def _mac(a, b):
    return abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)


def test_sdynpy_beam_frfs_give_sdynpys_modes(tmp_path):
    """SDynPy's free-free steel beam: the accelerance FRFs SDynPy computed and wrote
    (single precision, 2420 / 2411 / 82 geometry, no 164) identified by `hammerlab
    identify`: every z-bending mode SDynPy wrote, frequency within 3 std or 0.5 %,
    damping within 3 std or 10 %, shape MAC > 0.999 with SDynPy's, and nothing else."""
    path = DATA / "sdynpy_beam.uff"
    assert path.stat().st_size < 300_000
    want = _sdynpy_modes(path)
    assert len(want) == 5, want
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"))
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert len(rows) == len(want), rows
    for r, (f0, z0, _) in zip(rows, want):
        assert abs(r["frequency_hz"] - f0) <= max(3 * r["frequency_hz_std"], 0.005 * f0), \
            (r, f0)
        assert abs(r["damping_ratio"] - z0) <= max(3 * r["damping_ratio_std"], 0.1 * z0), \
            (r, z0)
        assert not r["doubtful"], r
    assert "no dataset 164" in p.stderr
    import csv
    with open(tmp_path / "id" / "shapes.csv", newline="") as fh:
        shapes = list(csv.DictReader(fh))
    for k, (_, _, phi) in enumerate(want):
        mine = [s for s in shapes if int(s["mode"]) == k + 1]
        psi = np.array([float(s["real"]) + 1j * float(s["imag"]) for s in mine])
        ref = np.array([phi[int(s["dof"].split("+")[0])] for s in mine])
        assert len(mine) == 9 and _mac(psi, ref) > 0.999, k


def test_sdynpy_local_systems_place_the_dofs_where_sdynpy_does():
    """Nodes defined in and displacing along rotated, shifted 2420 systems (written by
    SDynPy): each FRF's DOF has the global position and direction SDynPy computes."""
    from hammerlab.measured.uff import read_uff
    truth = json.loads((DATA / "sdynpy_frames.json").read_text())["nodes"]
    got = read_uff(DATA / "sdynpy_frames.uff")
    assert len(got.channels) == 12
    for c in got.channels:
        t = truth[str(c.node)]
        np.testing.assert_allclose(c.position_m, t["position_m"], atol=1e-12)
        np.testing.assert_allclose(c.vector, t["directions"][c.direction - 1], atol=1e-12)
    # the systems are not the identity: a reader that ignored them would be far off
    assert np.linalg.norm(got.channels[3].vector - [1, 0, 0]) > 0.5


# ---- pitfalls: files written by pyuff from the closed-form chain of test_measured, then
# edited byte by byte where a pitfall needs it

from test_measured import (F, G, READS, _58, _geometry_sets,  # noqa: E402
                           accelerance, closed_form_modes)


def _write(path, sets):
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def _chain_h():
    return accelerance(F) * READS[:, None]


def _assert_closed_form_modes(p):
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    fn, zeta, _ = closed_form_modes()
    assert len(rows) == 3, rows
    for r, f0, z0 in zip(rows, fn, zeta):
        assert abs(r["frequency_hz"] - f0) <= max(3 * r["frequency_hz_std"], 0.005 * f0), r
        assert abs(r["damping_ratio"] - z0) <= max(3 * r["damping_ratio_std"], 0.1 * z0), r


def _block_end(raw: bytes, nth: int) -> int:
    """The offset of the closing -1 of the ``nth`` (0-based) dataset 58b."""
    at = -1
    for _ in range(nth + 1):
        at = raw.index(b"    58b", at + 1)
    return raw.index(b"    -1", at + 7)


def test_58b_byte_counts_and_line_ends_after_the_bytes(tmp_path):
    """Three 58b as pyuff writes them (its header's byte count is half the data's for
    complex doubles), one with CR LF between its last byte and the closing -1 (as some
    commercial exporters write), one whose byte count was overwritten: identified to the
    closed-form modes, the mismatched byte counts named in a note."""
    H = _chain_h()
    path = _write(tmp_path / "b.uff", _geometry_sets() + [_58(i, H[i] / G, binary=1)
                                                          for i in range(3)])
    raw = path.read_bytes()
    count = f"{F.size * 16:12d}".encode()
    assert raw.count(b"    58b") == 3 and count not in raw     # pyuff's own byte count
    end = _block_end(raw, 0)
    raw = raw[:end] + b"\r\n" + raw[end:]
    head = raw.index(b"    58b", raw.index(b"    58b") + 1)
    line = raw[head:raw.index(b"\n", head)]
    fields = line.split()
    bad = line.replace(b" " + fields[4], b" " + b"9" * len(fields[4]))
    raw = raw.replace(line, bad, 1)
    edited = tmp_path / "edited.uff"
    edited.write_bytes(raw)
    from hammerlab.measured.uff import read_uff
    got = read_uff(edited)
    np.testing.assert_allclose(got.pooled.H1, H, rtol=1e-12)
    p = _cli("identify", str(edited), "--format", "json", "--out", str(tmp_path / "id"))
    _assert_closed_form_modes(p)
    assert "3 dataset 58b give a byte count that does not match" in p.stderr


def _single_precision(record: bytes, values, pad: int) -> bytes:
    """An ASCII dataset 58 of pyuff's turned single precision (ordinate data type 5,
    6E13.5, three complex values a line), its last line padded with ``pad`` zero
    fields, as some writers fill a line."""
    lines = record.split(b"\n")
    head = lines[:13]                     # -1, 58, 5 ID lines, records 6 to 11
    assert head[8].split()[0] == b"6"
    head[8] = b"         5" + head[8][10:]
    v = np.column_stack([values.real, values.imag]).ravel()
    v = np.concatenate([v, np.zeros(pad)])
    body = [b"".join(b"%13.5E" % x for x in v[i:i + 6]) for i in range(0, v.size, 6)]
    return b"\n".join(head + body + [b"    -1", b""])


def test_mixed_58_and_58b_single_precision_and_padding(tmp_path):
    """One ASCII 58 in double precision, one 58b, one ASCII 58 in single precision
    (6E13.5) whose last line the writer padded with zeros: all read, the padding
    dropped with a note, the single-precision FRF within its six digits."""
    from hammerlab.measured.uff import read_uff
    H = _chain_h()
    path = _write(tmp_path / "m.uff", _geometry_sets() + [
        _58(0, H[0] / G), _58(1, H[1] / G, binary=1)])
    third = _write(tmp_path / "third.uff", [_58(2, H[2] / G)]).read_bytes()
    assert F.size % 3 == 1                # the last line holds one complex value
    path.write_bytes(path.read_bytes() + _single_precision(third, H[2] / G, pad=4))
    got = read_uff(path)
    np.testing.assert_allclose(got.pooled.H1[:2], H[:2], rtol=1e-10)
    np.testing.assert_allclose(got.pooled.H1[2], H[2], rtol=0,
                               atol=1e-5 * abs(H[2]).max())
    assert np.max(np.abs(got.pooled.H1[2] - H[2])) > 0       # single precision indeed
    assert any("past their header's num_pts" in n for n in got.notes), got.notes


def test_crlf_lines_read_like_lf(tmp_path):
    """A universal file with Windows line ends (CR LF) reads as the LF one."""
    from hammerlab.measured.uff import read_uff
    H = _chain_h()
    lf = _write(tmp_path / "lf.uff", _geometry_sets() + [_58(i, H[i] / G) for i in range(3)])
    crlf = tmp_path / "crlf.uff"
    crlf.write_bytes(lf.read_bytes().replace(b"\n", b"\r\n"))
    a, b = read_uff(lf), read_uff(crlf)
    np.testing.assert_array_equal(a.pooled.H1, b.pooled.H1)
    np.testing.assert_array_equal(a.channels[2].vector, b.channels[2].vector)


def test_uneven_flag_on_even_lines(tmp_path):
    """Lines 1/3 Hz apart written with the uneven flag (abscissa spacing 0, each line's
    frequency in E13.5, six digits): read as evenly spaced with a note; `identify`
    recovers the closed-form modes."""
    from hammerlab.measured.uff import read_uff
    f = np.arange(900) / 3.0
    H = accelerance(f) * READS[:, None]
    path = _write(tmp_path / "u.uff", _geometry_sets() + [
        _58(i, H[i] / G, x=f, spacing=0) for i in range(3)])
    got = read_uff(path)
    # E13.5 rounds each line to 5e-4 Hz near 300 Hz; the fitted axis is far closer
    np.testing.assert_allclose(got.frequency_hz, f, atol=5e-5)
    assert np.ptp(np.diff(got.frequency_hz)) < 1e-9
    assert any("uneven abscissa" in n for n in got.notes)
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"))
    _assert_closed_form_modes(p)
    assert "read as evenly spaced" in p.stderr


def test_chained_18_systems(tmp_path):
    """A dataset 18 system defined in another local system (18's reference system): the
    node's position and direction are those of the two rotations and shifts composed
    here by hand."""
    from hammerlab.measured.uff import read_uff

    def rz(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])

    def rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    # system 3: rotated 50 deg about global z, origin (0.6, 0, 0); system 7, given in
    # system 3's axes: rotated 30 deg about 3's x, origin (0, 0.2, 0.1) in 3's axes
    a3, o3 = rz(np.deg2rad(50)), np.array([0.6, 0, 0])
    a7, o7 = rx(np.deg2rad(30)), np.array([0.0, 0.2, 0.1])
    # columns of a3 are system 3's axes in global; of a7, 7's axes in 3's
    sets = [pyuff.prepare_18(
        cs_num=[3, 7], cs_type=[0, 0], ref_cs_num=[0, 3], color=[1, 1], method=[1, 1],
        cs_name=["turned", "tilted"], ref_o=[o3, o7],
        x_point=[o3 + a3[:, 0], o7 + a7[:, 0]], xz_point=[o3 + a3[:, 2], o7 + a7[:, 2]]),
        pyuff.prepare_15(node_nums=[1, 2], def_cs=[0, 7], disp_cs=[0, 7], color=[1, 1],
                         x=[0.0, 0.1], y=[0.0, 0.0], z=[0.0, 0.05])]
    H = _chain_h()
    path = _write(tmp_path / "c.uff", sets + [_58(0, H[0], rsp=(1, 3), ref=(1, 3)),
                                              _58(0, H[1], rsp=(2, 2), ref=(1, 3))])
    got = read_uff(path)
    node2 = o3 + a3 @ (o7 + a7 @ np.array([0.1, 0.0, 0.05]))
    y7 = a3 @ a7[:, 1]
    c = got.channels[1]
    # dataset 18 writes its points E13.5
    np.testing.assert_allclose(c.position_m, node2, atol=2e-5)
    np.testing.assert_allclose(c.vector, y7, atol=2e-5)
    assert abs(y7[2]) > 0.4        # the tilt matters


def _one_line_exit_2(p, path, record, words):
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert str(path) in lines[0] and record in lines[0] and words in lines[0], lines[0]


def test_truncated_real_and_cylindrical_files_are_refused(tmp_path):
    """A file cut inside its last dataset (pyuff alone would drop that FRF without a
    word), a dataset cut short and closed, a dataset with Fortran D exponents (pyuff
    cannot read it: the reader names it), an FRF whose ordinate is real (a magnitude),
    and cylindrical systems in 18 and in 2420: one line naming the file and the record,
    exit 2."""
    H = _chain_h()
    whole = _write(tmp_path / "whole.uff", _geometry_sets() + [_58(i, H[i] / G)
                                                               for i in range(3)])
    raw = whole.read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[:len(raw) - 5000])
    closed = tmp_path / "closed.uff"
    closed.write_bytes(raw[:len(raw) - 5000].rsplit(b"\n", 1)[0] + b"\n    -1\n")
    real = _write(tmp_path / "real.uff", _geometry_sets() + [
        _58(i, np.abs(H[i]) / G) for i in range(3)])
    real_text = real.read_bytes()
    assert b"         4      1201" in real_text              # ordinate data type 4: real
    cyl18 = _write(tmp_path / "cyl18.uff", [pyuff.prepare_18(
        cs_num=[3], cs_type=[1], ref_cs_num=[0], color=[1], method=[1], cs_name=["c"],
        ref_o=[[0, 0, 0]], x_point=[[1, 0, 0]], xz_point=[[0, 0, 1]])] + [_58(0, H[0])])
    cyl2420 = _write(tmp_path / "cyl2420.uff", [pyuff.prepare_2420(
        Part_UID=1, Part_Name="p", CS_sys_labels=[4], CS_types=[1], CS_colors=[1],
        CS_names=["c"], CS_matrices=[np.vstack([np.eye(3), np.zeros(3)])])] +
        [_58(0, H[0])])
    fortran = tmp_path / "fortran.uff"        # D exponents, as old Fortran writers give
    lines = raw.split(b"\n")
    at = [i for i, ln in enumerate(lines) if ln.strip() == b"58"][1] + 20
    lines[at] = lines[at].replace(b"e", b"D")
    fortran.write_bytes(b"\n".join(lines))
    cases = [(cut, "dataset 6", "truncated"),
             (fortran, "dataset 5 (58)", "not a universal file pyuff can read"),
             (closed, "dataset 6 (58, 3+X / 1+X)", "cut short"),
             (real, "dataset 4 (58, 1+X / 1+X)", "ordinate is real"),
             (cyl18, "dataset 1 (18)", "not cartesian"),
             (cyl2420, "dataset 1 (2420)", "not cartesian")]
    for path, record, words in cases:
        p = _cli("identify", str(path), "--out", str(tmp_path / (path.stem + "_id")))
        _one_line_exit_2(p, path, record, words)


# ---- round trip: a survey's own universal file

SURVEY_ONE_REFERENCE = """\
extends: survey
name: survey1
survey:
  references:
    - {point: coarse_1, direction: +Z}
"""


def test_survey_uff_identifies_like_the_survey(tmp_path):
    """`hammerlab run` of the shipped survey with one fixed accelerometer (a roving hammer
    on 36 DOFs, the geometry's rotated local frames in dataset 18), its survey1.uff read
    back and identified with the survey's exponential window and band: the survey's modes
    within 3 of its std; and each hammer DOF's global direction the
    survey's own (survey1.h5, survey/dofs)."""
    import csv

    import h5py

    from hammerlab.measured.uff import read_uff
    cfg = tmp_path / "survey1.yaml"
    cfg.write_text(SURVEY_ONE_REFERENCE)
    run = _cli("run", str(cfg), "--out", str(tmp_path / "out"), "--no-plots")
    assert run.returncode == 0, run.stderr
    folder = tmp_path / "out" / "survey1"
    with open(folder / "modes.csv", newline="") as fh:
        survey = list(csv.DictReader(fh))
    p = _cli("identify", str(folder / "survey1.uff"), "--format", "json", "--out",
             str(tmp_path / "id"), "--exp-window", "0.5s", "--band", "20Hz,1100Hz")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert survey and len(rows) == len(survey)
    for s, r in zip(survey, rows):
        std = float(s["frequency_hz_std"])
        assert abs(r["frequency_hz"] - float(s["frequency_hz"])) <= 3 * std + 1e-6, (s, r)
        assert abs(r["damping_ratio"] - float(s["damping_ratio"])) \
            <= 3 * float(s["damping_ratio_std"]) + 1e-9, (s, r)
        assert r["frequency_hz_std"] > 0
    got = read_uff(folder / "survey1.uff")
    with h5py.File(folder / "survey1.h5", "r") as h5:
        dofs = h5["survey/dofs"][()]
    want = {(int(d["uff_node"]), int(d["uff_dir"])): (d["dx"], d["dy"], d["dz"])
            for d in dofs}
    assert got.roving_hammer and len(got.channels) == len(want) == 36
    turned = 0
    for c in got.channels:
        np.testing.assert_allclose(c.vector, want[(c.node, c.direction)], atol=1e-5)
        turned += not np.allclose(c.vector, np.sign(c.direction)
                                  * np.eye(3)[abs(c.direction) - 1])
    assert turned > 0          # some hammer DOFs are along rotated local axes


def test_time_records_with_the_uneven_flag(tmp_path):
    """Hammer hits (58 type 1) whose time axis is written line by line (abscissa spacing
    0, E13.5) though evenly sampled: read as evenly sampled, with a note, and processed
    to the closed-form modes."""
    from test_measured import _time58
    fs, n = 1024.0, 4096
    t = np.arange(n) / fs
    f = np.fft.rfftfreq(n, 1 / fs)
    Hf = accelerance(f) * READS[:, None]
    sets = _geometry_sets()
    for hit, amp in enumerate((70.0, 85.0, 80.0, 95.0), start=1):
        force = amp * np.where(t <= 0.004, np.sin(np.pi * t / 0.004), 0.0)
        resp = np.fft.irfft(Hf * np.fft.rfft(force)[None, :], n)
        recs = [_time58(1, 1, hit, force, fs=fs, kind=13, label="N")] + [
            _time58(k + 1, 1, hit, resp[k] / G, fs=fs, kind=12, label="g") for k in range(3)]
        for r in recs:
            r["abscissa_spacing"] = 0
        sets += recs
    path = _write(tmp_path / "hits.uff", sets)
    assert b"  3.99902e+00" in path.read_bytes()        # the time of each sample, E13.5
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"),
             "--band", "20Hz,400Hz")
    _assert_closed_form_modes(p)
    assert "read as evenly spaced" in p.stderr and "4 hits: 4 accepted" in p.stderr


def test_spreadsheet_csv_with_a_byte_order_mark(tmp_path):
    """A CSV FRF set saved by a spreadsheet as "CSV UTF-8" (a byte-order mark before the
    header, CR LF rows) reads like the plain one."""
    import csv

    from hammerlab.measured import read_measured
    H = _chain_h()
    path = tmp_path / "frf.csv"
    with open(path, "w", newline="", encoding="utf-8-sig") as fh:
        wr = csv.writer(fh, lineterminator="\r\n")
        wr.writerow(["frequency [Hz]"] + [f"{i + 1}+X/1+X {q} [(m/s^2)/N]" for i in range(3)
                                          for q in ("re", "im")])
        for k, f in enumerate(F):
            wr.writerow([repr(float(f))] + [repr(float(v)) for i in range(3)
                                            for v in (H[i, k].real, H[i, k].imag)])
    assert path.read_bytes()[:3] == b"\xef\xbb\xbf"
    got = read_measured(path)
    np.testing.assert_allclose(got.pooled.H1, H, rtol=1e-15)
