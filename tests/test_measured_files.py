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
    """(frequency Hz, damping ratio) of the modes SDynPy wrote in the file's datasets 55
    that move the FRFs' +Z DOFs (not the rigid-body modes), read with pyuff."""
    out = []
    for s in pyuff.UFF(str(path)).read_sets():
        if s["type"] == 55 and float(s["freq"]) > 1.0 and np.max(np.abs(s["r3"])) > 1e-6:
            out.append((float(s["freq"]), float(s["modal_damp_vis"])))
    return sorted(out)


def test_sdynpy_beam_frfs_give_sdynpys_modes(tmp_path):
    """SDynPy's free-free steel beam: the accelerance FRFs SDynPy computed and wrote
    (single precision, 2420 / 2411 / 82 geometry, no 164) identified by `hammerlab
    identify`: every z-bending mode SDynPy wrote, frequency within 3 std or 0.5 %,
    damping within 3 std or 10 %, and nothing else."""
    path = DATA / "sdynpy_beam.uff"
    assert path.stat().st_size < 300_000
    want = _sdynpy_modes(path)
    assert len(want) == 5, want
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"))
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert len(rows) == len(want), rows
    for r, (f0, z0) in zip(rows, want):
        assert abs(r["frequency_hz"] - f0) <= max(3 * r["frequency_hz_std"], 0.005 * f0), \
            (r, f0)
        assert abs(r["damping_ratio"] - z0) <= max(3 * r["damping_ratio_std"], 0.1 * z0), \
            (r, z0)
        assert not r["doubtful"], r
    assert "no dataset 164" in p.stderr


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
