"""`hammerlab identify` and the stored identification: the wide-band modes of a test from
its file, against the model's own modes, and the HDF5 `identification/` group."""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

from hammerlab.export.hdf5 import read_result, write_result
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

FIELDS = {"frequency_hz", "damping_ratio", "frequency_hz_std", "damping_ratio_std", "mpc",
          "model_mode", "model_mode_hz"}
MODEL_HZ = 0.5            # an identified mode of test3 lies this close to a model mode


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    # on the servo extension's well-separated modes; the paper's stage has a 892/934/945 Hz
    # cluster in test3 that the identifier places up to 1 Hz off (close-mode resolution)
    res = run_test(load_test("test3", {"acquisition.runs": 2, "acquisition.hits_per_run": 10,
                                       "stage": "stage.servo"}))
    path = write_result(res, tmp_path_factory.mktemp("id") / "test3" / "test3.h5")
    return res, path


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *args], capture_output=True, text=True)


def test_identify_json_finds_the_model_modes(stored, tmp_path):
    res, path = stored
    out = tmp_path / "id"
    p = _cli("identify", str(path), "--format", "json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert rows and all(FIELDS <= set(r) for r in rows)
    m = res.modes
    for r in rows:
        assert r["model_mode"] is not None
        # within MODEL_HZ, or within its 3 reported std, or flagged doubtful
        assert abs(r["frequency_hz"] - m.frequency_hz[r["model_mode"] - 1]) < \
            max(MODEL_HZ, 3 * r["frequency_hz_std"]) or r["doubtful"], r
        assert 0 < r["damping_ratio"] < 0.5
    # the run's own summary used the same identification
    assert [round(r["frequency_hz"], 6) for r in rows] == \
        sorted(round(s.peak_hz_mean, 6) for s in res.summary)
    assert (out / "stabilization.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = (out / "modes.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["frequency_hz", "frequency_hz_std"]


def test_identify_peaks_and_bad_input(stored, tmp_path):
    _, path = stored
    p = _cli("identify", str(path), "--method", "peaks", "--format", "csv",
             "--out", str(tmp_path / "pk"), "--band", "300Hz,1000Hz")
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert len(lines) > 1
    assert all(300 <= float(line.split(",")[0]) <= 1000 for line in lines[1:])
    bad = _cli("identify", str(path), "--band", "1000Hz,300Hz")
    assert bad.returncode == 2 and "--band" in bad.stderr and "Traceback" not in bad.stderr


def test_stored_identification_group(stored):
    res, path = stored
    ident = res.identification
    s = read_result(path).identification
    assert s.method == "polymax"
    d = s.diagram
    np.testing.assert_array_equal(d.pole_frequency_hz, ident.diagram.pole_frequency_hz)
    np.testing.assert_array_equal(d.frequency_hz, ident.diagram.frequency_hz)
    sel = d.pole_selected
    assert set(np.unique(sel)) <= {-1} | set(range(d.n_modes))
    assert d.shapes.shape == (1, d.n_modes) and np.iscomplexobj(d.shapes)
    np.testing.assert_allclose(s.modes["frequency_hz"], [m.frequency_hz for m in ident.modes])
    assert sorted(s.runs) == ["run_01", "run_02"]
    with h5py.File(path) as f:
        g = f["sections/test3/identification"]
        assert g["diagram/pole_frequency_hz"].attrs["unit"] == "Hz"
        assert g["modes/shapes"].attrs["unit"] == "1"
        assert g.attrs["method"] == "polymax"
