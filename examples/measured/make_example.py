"""Write chain_frf.uff: the FRFs of a closed-form 3-DOF spring-mass chain as a measured
impact test exports them, written with pyuff (not by hammerlab's writer).

The model: three masses on a chain of springs along global x with proportional
(Rayleigh) damping, its own M, K, C here; its modes from `scipy.linalg.eig` of the
state-space matrix. The hammer hits node 1 along +X; each node is measured along its +X.
The file holds 151 (header), 164 (units: SI), 18 (node 3's local system, rotated 30 deg
about global z, so its +X reads cos 30 deg of the chain's motion), 15 (three nodes), 82
(a trace line) and one dataset 58 per response in g/N (ordinate label ``g``), the third
as binary 58b.

    python examples/measured/make_example.py          # rewrites chain_frf.uff
    hammerlab identify examples/measured/chain_frf.uff

The modes this script prints are what ``hammerlab identify`` should find.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.linalg

G = 9.80665

#: the model [chosen]: masses kg, springs N/m (ground-1, 1-2, 2-3), Rayleigh damping
MASSES = np.array([2.0, 1.5, 1.0])
SPRINGS = np.array([4.0e5, 2.5e5, 1.5e5])
ALPHA, BETA = 4.0, 2.0e-5                     # C = alpha M + beta K
#: the local system of node 3: rotated by this angle about global z
ANGLE_DEG = 30.0
F_MAX_HZ, N_LINES = 200.0, 801


def model():
    """(M, K, C) of the 3-DOF chain (all motion along the global x axis)."""
    k1, k2, k3 = SPRINGS
    K = np.array([[k1 + k2, -k2, 0], [-k2, k2 + k3, -k3], [0, -k3, k3]], float)
    M = np.diag(MASSES)
    return M, K, ALPHA * M + BETA * K


def modes():
    """(frequency Hz, damping ratio, complex displacement shapes (3, n)) from the
    state-space eigenproblem (scipy.linalg.eig)."""
    M, K, C = model()
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vec = scipy.linalg.eig(A)
    keep = lam.imag > 0
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    wn = np.abs(lam)
    return wn / (2 * np.pi), -lam.real / wn, vec


def accelerance(f_hz, ref: int = 0):
    """(3, n_lines) accelerance (m/s^2)/N of the three masses to a force on ``ref``."""
    M, K, C = model()
    out = []
    for f in f_hz:
        w = 2 * np.pi * f
        out.append(-(w ** 2) * np.linalg.solve(K - w ** 2 * M + 1j * w * C, np.eye(3)[ref]))
    return np.array(out).T


def write(path, *, rotated_node: int = 3):
    import pyuff
    f = np.linspace(0.0, F_MAX_HZ, N_LINES)
    H = accelerance(f)
    a = np.deg2rad(ANGLE_DEG)
    # node 3's local x axis is rotated by ANGLE about z: along it, node 3 reads cos(a) of
    # the chain's global x motion
    rot = np.array([np.cos(a), np.sin(a), 0.0])
    scale = np.array([1.0, 1.0, np.cos(a)])
    sets = [pyuff.prepare_151(model_name="3-DOF chain", description="closed-form example",
                              db_app="make_example.py", program="pyuff",
                              # fixed dates (pyuff stamps its own write time anyway)
                              date_db_created="01-Jan-26", time_db_created="00:00:00",
                              date_db_saved="01-Jan-26", time_db_saved="00:00:00",
                              date_db_written="01-Jan-26", time_db_written="00:00:00"),
            pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=2,
                              length=1.0, force=1.0, temp=1.0, temp_offset=273.15),
            pyuff.prepare_18(cs_num=[rotated_node], cs_type=[0], ref_cs_num=[0], color=[1],
                             method=[1], cs_name=["rotated"], ref_o=[[0.6, 0.0, 0.0]],
                             x_point=[[0.6 + rot[0], rot[1], 0.0]], xz_point=[[0.6, 0.0, 1.0]]),
            pyuff.prepare_15(node_nums=[1, 2, 3], def_cs=[0, 0, 0],
                             disp_cs=[0, 0, rotated_node], color=[1, 1, 1],
                             x=[0.0, 0.3, 0.6], y=[0.0, 0.0, 0.0], z=[0.0, 0.0, 0.0]),
            pyuff.prepare_82(trace_num=1, n_nodes=3, color=1, id="chain",
                             nodes=np.array([1, 2, 3]))]
    for i in range(3):
        sets.append(pyuff.prepare_58(
            binary=1 if i == 2 else 0, id1=f"FRF {i + 1}+X / 1+X", id2="example",
            id3="", id4="", id5="", func_type=4, ver_num=0, load_case_id=0,
            rsp_ent_name=f"{i + 1}+X", rsp_node=i + 1, rsp_dir=1, ref_ent_name="1+X",
            ref_node=1, ref_dir=1, ord_data_type=6, num_pts=f.size, abscissa_spacing=1,
            abscissa_min=0.0, abscissa_inc=float(f[1] - f[0]), z_axis_value=0.0,
            abscissa_spec_data_type=18, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
            abscissa_temp_unit_exp=0, abscissa_axis_units_lab="Hz",
            ordinate_spec_data_type=12, ordinate_len_unit_exp=1, ordinate_force_unit_exp=0,
            ordinate_temp_unit_exp=0, ordinate_axis_units_lab="g",
            orddenom_spec_data_type=13, orddenom_len_unit_exp=0, orddenom_force_unit_exp=1,
            orddenom_temp_unit_exp=0, orddenom_axis_units_lab="N",
            z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
            z_axis_temp_unit_exp=0, z_axis_axis_units_lab="",
            data=H[i] * scale[i] / G, x=f))
    p = Path(path)
    if p.exists():
        p.unlink()
    pyuff.UFF(str(p)).write_sets(sets, mode="add")
    return p


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("chain_frf.uff")
    out = write(target)
    fn, z, _ = modes()
    for k, (a, b) in enumerate(zip(fn, z)):
        print(f"mode {k + 1}: {a:.4f} Hz, damping {100 * b:.4f} %")
    print(f"wrote {out} ({out.stat().st_size} bytes)")
