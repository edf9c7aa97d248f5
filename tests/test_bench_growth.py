"""The growth bench's synthetic chain (bench/bench_growth.py) is a valid stage of the
project's own structure API: 6 DOF per block, finite positive modes, test 3's points.
No timing is asserted."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import bench_growth  # noqa: E402

from hammerlab.structure.modal import RIGID_BODY_HZ, modes  # noqa: E402
from hammerlab.structure.model import assemble  # noqa: E402


@pytest.mark.parametrize("n_bodies", [4, 20])
def test_synthetic_chain_has_its_dofs_and_finite_positive_modes(n_bodies, tmp_path):
    stage = bench_growth.chain_stage(n_bodies, tmp_path)
    assert stage.n_dof == 6 * n_bodies
    assert {"y_stator_top", "y_slider_top"} <= set(stage.points)
    m = modes(assemble(stage))
    assert m.n_modes == 6 * n_bodies
    f = m.frequency_hz
    assert np.all(np.isfinite(f)) and np.all(f > RIGID_BODY_HZ)
    assert not np.any(m.rigid)
    assert np.all(np.isfinite(m.damping_ratio)) and np.all(m.damping_ratio > 0)
