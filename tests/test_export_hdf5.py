"""The HDF5 result file: round trip, independence from hammerlab, the layout document,
atomic writes and bad files."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from hammerlab.errors import InputError
from hammerlab.export.hdf5 import writer as hdf5_writer
from hammerlab.export.hdf5 import FORMAT, check_file, read_result, write_result
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "hdf5-layout.md"
SMALL = {"acquisition": {"runs": 2, "hits_per_run": 5}}
H1_REL = 1e-9                     # the brief's bound for recomputing H1 from time/
META = {"unit", "quantity", "sha256"}   # attributes every dataset has (not listed per path)


@pytest.fixture(scope="module")
def result():
    return run_test(load_test("test3", overrides=SMALL))


@pytest.fixture(scope="module")
def h5file(result, tmp_path_factory):
    return write_result(result, tmp_path_factory.mktemp("h5") / "test3.h5")


def _digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _same(a, b) -> bool:
    """Equal values, NaN equal to NaN (a row's std over one run is NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (np.isnan(a) and np.isnan(b))
    return a == b and type(a) is type(b)


def _rows_equal(got, want) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert set(g) == set(w)
        for k in w:
            wv = w[k].item() if isinstance(w[k], np.generic) else w[k]
            assert _same(g[k], wv), (k, g[k], wv)


# ----------------------------------------------------------------------------- round trip
def test_round_trip_brings_back_everything_bit_for_bit(result, h5file):
    s = read_result(h5file)
    spec, m = result.spec, result.modes
    assert s.attrs["format"] == FORMAT
    assert s.attrs["seed"] == spec.seed
    assert _without_paths(s.config) == _without_paths(spec.resolved)
    _paths_resolve_back(s.config, spec, h5file)
    assert s.stage_config == result.stage.config
    assert s.attrs["elapsed_s"] == result.elapsed_s
    assert s.test == spec.name
    # model
    for k, want in (("M", m.assembly.M), ("K", m.assembly.K), ("C", m.damping_matrix())):
        np.testing.assert_array_equal(s.model[k], want)
    np.testing.assert_array_equal(s.model["modes"]["frequency_hz"], m.frequency_hz)
    np.testing.assert_array_equal(s.model["modes"]["damping_ratio"], m.damping_ratio)
    np.testing.assert_array_equal(s.model["modes"]["shapes"], m.shapes)
    np.testing.assert_array_equal(s.model["modes"]["kinetic_energy"], m.kinetic_energy)
    np.testing.assert_array_equal(s.model["modes"]["rigid"], m.rigid)
    assert s.model["modes"]["label"] == tuple(lab.text() for lab in m.labels)
    assert s.model["dof_labels"] == tuple(result.stage.dof_labels())
    pts = {p["name"]: p for p in s.model["points"]}
    assert list(pts) == list(result.stage.points)
    for name, p in result.stage.points.items():
        pos = result.stage.point_position_m(name)
        assert (pts[name]["x_m"], pts[name]["y_m"], pts[name]["z_m"]) == tuple(pos)
        assert pts[name]["body"] == p.body
    assert [(a["name"], a["point"], a["mass_kg"]) for a in s.model["added_masses"]] == \
        [(a.name, a.point, a.mass_kg) for a in result.stage.added_masses]
    # test settings
    sec = s.section_attrs
    assert sec["sample_rate_hz"] == result.sample_rate_hz
    assert sec["n_samples"] == result.n_samples
    assert (sec["force_range_v"], sec["response_range_v"]) == tuple(result.ranges_v)
    assert sec["hammer_sensitivity_v_per_n"] == result.force_v_per_n
    assert sec["response_sensitivity_v_per_ms2"] == result.response_v_per_ms2
    assert sec["excitation_dof_id"] == spec.excitation.dof_id
    assert sec["response_dof_ids"] == [c.dof_id for c in spec.responses]
    # runs
    assert len(s.runs) == len(result.runs)
    for got, run in zip(s.runs, result.runs):
        assert got.run == run.run
        for name in ("force_n", "response_ms2", "accepted", "window_force", "window_response"):
            np.testing.assert_array_equal(getattr(got, name), getattr(run, name))
            assert getattr(got, name).dtype == np.asarray(getattr(run, name)).dtype
        for name in ("frequency_hz", "H1", "H2", "coherence", "Gff", "Gyy", "Gfy"):
            np.testing.assert_array_equal(getattr(got.frf, name), getattr(run.frf, name))
        assert got.frf.n_averages == run.frf.n_averages
        assert got.reject_reason == tuple(h.reason for h in run.hits)
        _rows_equal(got.hits, [h.as_dict() for h in run.hits])
        assert len(got.peaks) == len(run.peaks)
        for gp, wp in zip(got.peaks, run.peaks):
            _rows_equal(gp, [dataclasses.asdict(p) for p in wp])
    H1, H2, coh = (result.average.H1, result.average.H2, result.average.coherence)
    np.testing.assert_array_equal(s.average["H1"], H1)
    np.testing.assert_array_equal(s.average["coherence"], coh)
    # tables
    _rows_equal(s.summary, [r.as_dict() for r in result.summary])
    want_cmp = [r.as_dict() for r in result.summary if r.table_row is not None]
    _rows_equal(s.comparison, want_cmp)
    assert s.comparison, "test3 matches some of the paper's rows"


IDENT_ARRAYS = ("frequency_hz", "damping_ratio", "frequency_hz_std", "damping_ratio_std",
                "mpc", "mpd_deg", "complexity", "cluster_size", "shapes", "residues",
                "lower_residual", "upper_residual")


def test_round_trip_brings_back_the_identification_and_synthesis(result, h5file):
    """The wide-band identification read back: the pooled FRF's diagram and its modes,
    each run's modes and the modes over the runs, bit for bit; the synthesis as the test
    made it."""
    s = read_result(h5file)
    ident, got = result.identification, s.identification
    assert got.method == result.spec.processing.method == "polymax"
    d, gd = ident.diagram, got.diagram
    for k in ("pole_order", "pole_frequency_hz", "pole_damping_ratio", "pole_stability",
              "pole_selected", "indicator_frequency_hz", "mode_indicator",
              "modal_pole_rad_s", "background_pole_rad_s", "background_residues",
              *IDENT_ARRAYS):
        np.testing.assert_array_equal(getattr(gd, k), np.asarray(getattr(d, k)), err_msg=k)
    assert gd.settings.band_hz == tuple(d.settings.band_hz)
    assert gd.settings.max_order == d.settings.max_order
    assert len(got.runs) == len(ident.runs)
    for (name, gr), r, run in zip(got.runs.items(), ident.runs, result.runs):
        assert name == f"run_{run.run:02d}"
        for k in IDENT_ARRAYS:
            np.testing.assert_array_equal(gr[k], np.asarray(getattr(r, k)), err_msg=k)
    for k in ("frequency_hz", "frequency_hz_std", "damping_ratio", "damping_ratio_std",
              "n_runs", "mpc"):
        np.testing.assert_array_equal(got.modes[k], [getattr(m, k) for m in ident.modes])
    syn, want = s.synthesis, result.synthesis
    np.testing.assert_array_equal(syn.H, want.H)
    np.testing.assert_array_equal(syn.frequency_hz, want.frequency_hz)
    np.testing.assert_array_equal(syn.correlation, want.correlation)
    assert syn.band_hz == tuple(want.band_hz) and syn.n_modes == want.n_modes


def test_reading_as_a_summary_file_reads_only_what_one_keeps(result, h5file):
    """``read_result(store="summary")`` of a full file is what a summary file of the
    same test reads back: the model and the tables, each run's peaks and hits, no arrays
    of the runs, no average and no identification."""
    s = read_result(h5file, store="summary")
    full = read_result(h5file)
    assert s.store == "summary" and s.average == {} and s.identification is None
    assert s.synthesis is None
    for run, frun in zip(s.runs, full.runs):
        assert run.frf is None and run.force_n is None and run.window_force is None
        np.testing.assert_array_equal(run.accepted, frun.accepted)
        _rows_equal(run.hits, frun.hits)
        assert len(run.peaks) == len(frun.peaks)
        for got, want in zip(run.peaks, frun.peaks):
            _rows_equal(got, want)
    _rows_equal(s.summary, full.summary)
    _rows_equal(s.model_rows, full.model_rows)
    np.testing.assert_array_equal(s.model["K"], full.model["K"])


def test_runs_keep_rejected_hits(result, h5file):
    with h5py.File(h5file) as f:
        for run in result.runs:
            g = f[f"sections/test3/runs/run_{run.run:02d}"]
            assert g["time/force"].shape == (len(run.hits), result.n_samples)
            assert g["time/response"].shape == (len(run.hits), len(result.spec.responses),
                                                result.n_samples)
            assert g.attrs["n_accepted"] == 5
            assert g["time"].attrs["sample_rate_hz"] == result.sample_rate_hz
            assert g["time"].attrs["pretrigger_s"] == result.spec.acquisition.pretrigger_s


def test_stored_runs_give_every_hit_s_force_amplitude_spectrum(result, h5file, tmp_path):
    """`StoredRun.force_amplitude`: ``dt |rfft(w x)|`` of every stored hit (rejected ones
    too) with the stored force window, against numpy's FFT of the result's own records;
    None for a file without records (store frf)."""
    stored = read_result(h5file)
    for run, got in zip(result.runs, stored.runs):
        f, amp = got.force_amplitude()
        dt = 1.0 / result.sample_rate_hz
        want = dt * np.abs(np.fft.rfft(np.asarray(run.force_n) * run.window_force, axis=-1))
        assert amp.shape == (len(run.hits), result.n_samples // 2 + 1)
        np.testing.assert_allclose(amp, want, rtol=1e-12, atol=0)
        np.testing.assert_allclose(f, np.arange(f.size) * result.sample_rate_hz
                                   / result.n_samples, rtol=1e-15)
    reduced = write_result(result, tmp_path / "frf.h5", store="frf")
    assert all(r.force_amplitude() is None for r in read_result(reduced).runs)


def test_the_writer_solves_no_eigenproblem(result, tmp_path, monkeypatch):
    """The file's ``model_rows`` are the result's own (`TestResult.bare`, made by
    `run_test`): writing solves no stage model."""
    import hammerlab.structure.modal as modal
    assert result.bare is not None

    def no_solve(*a, **k):
        raise AssertionError("the writer solved an eigenproblem")
    monkeypatch.setattr(modal, "modes", no_solve)
    path = write_result(result, tmp_path / "t.h5")
    m, assignment = result.bare
    assert ({r["table_row"]: r["model_hz"] for r in read_result(path).model_rows}
            == {mt.table.row: mt.frequency_hz for mt in assignment.matches})


# ----------------------------------------------------------------------------- independence
INDEPENDENT_H1 = textwrap.dedent("""
    import sys
    import h5py
    import numpy as np

    worst = 0.0
    with h5py.File(sys.argv[1], "r") as f:
        sec = f["sections"][f.attrs["test"]]
        for name in sec["runs"]:
            g = sec["runs"][name]
            t, frf = g["time"], g["frf"]
            a = t["accepted"][()]
            x, y = t["force"][()][a], t["response"][()][a]
            fs = t.attrs["sample_rate_hz"]
            n = x.shape[-1]
            dt = 1.0 / fs
            F = dt * np.fft.rfft(frf["window_force"][()] * x, axis=-1)
            Y = dt * np.fft.rfft(frf["window_response"][()] * y, axis=-1)
            k = np.full(n // 2 + 1, 2.0)
            k[0] = 1.0
            if n % 2 == 0:
                k[-1] = 1.0
            Gff = k / (n * dt) * np.mean(np.abs(F) ** 2, axis=0)
            Gfy = k / (n * dt) * np.mean(np.conj(F)[:, None, :] * Y, axis=0)
            lines = frf["frequency_hz"].shape[0]
            H1 = (Gfy / Gff)[:, :lines]
            stored = frf["H1"][()]
            assert stored.shape == H1.shape, (stored.shape, H1.shape)
            assert np.allclose(np.fft.rfftfreq(n, dt)[:lines], frf["frequency_hz"][()])
            worst = max(worst, float(np.max(np.abs(H1 - stored) / np.abs(stored))))
    assert not any(m == "hammerlab" or m.startswith("hammerlab.") for m in sys.modules)
    print(worst)
""")


def test_h1_recomputed_from_time_records_with_h5py_and_numpy_only(h5file):
    proc = subprocess.run([sys.executable, "-c", INDEPENDENT_H1, str(h5file)],
                          capture_output=True, text=True, cwd="/")
    assert proc.returncode == 0, proc.stderr
    assert float(proc.stdout) < H1_REL


# ----------------------------------------------------------------------------- conventions
def _objects(f):
    out = []
    f.visititems(lambda name, obj: out.append(obj))
    return out


def test_every_dataset_has_unit_and_quantity(h5file):
    with h5py.File(h5file) as f:
        for ds in (o for o in _objects(f) if isinstance(o, h5py.Dataset)):
            assert {"unit", "quantity"} <= set(ds.attrs), ds.name
            assert ds.attrs["quantity"], ds.name
            unit = ds.attrs["unit"]
            if ds.dtype.names:
                cu = list(ds.attrs["column_units"])
                assert len(cu) == len(ds.dtype.names), ds.name
                tri = set(filter(None, str(ds.attrs.get("tristate_bool_columns", ""))
                                 .split(",")))
                for c, u in zip(ds.dtype.names, cu):
                    kind = ds.dtype[c]
                    text = (h5py.check_string_dtype(kind) is not None or kind == np.bool_
                            or c in tri)
                    assert (u == "") == text, (ds.name, c, u)
            elif h5py.check_string_dtype(ds.dtype) is not None or ds.dtype == np.bool_:
                assert unit == "", ds.name
            else:
                assert unit != "", ds.name


def test_tables_are_compound_and_read_by_pandas(h5file):
    with h5py.File(h5file) as f:
        for ds in (o for o in _objects(f) if isinstance(o, h5py.Dataset) and o.dtype.names):
            frame = pd.DataFrame(ds[()])
            assert list(frame.columns) == list(ds.dtype.names)
            for c in ds.dtype.names:
                if h5py.check_string_dtype(ds.dtype[c]) is not None:
                    assert h5py.check_string_dtype(ds.dtype[c]).encoding == "utf-8"
        s = pd.DataFrame(f["sections/test3/summary"][()])
        assert (s["peak_hz_mean"] > 0).all()
        ch = f["sections/test3/channels"][()]
        assert ch["dof_id"][0].decode() == "y_stator_top:+Z"


def _without_paths(cfg: dict) -> dict:
    return {k: v for k, v in cfg.items() if k not in ("stage", "table")}


def _paths_resolve_back(cfg: dict, spec, h5file):
    """The stored stage and table names carry no absolute path of this machine and resolve
    (as shipped names or relative to the result file) to the files the test read."""
    from hammerlab.configio import resolve_config
    for key, kind, want in (("stage", "stage", spec.stage_path), ("table", "table", spec.table_path)):
        assert not str(cfg[key]).startswith("/"), cfg[key]
        assert resolve_config(cfg[key], kind, base_dir=Path(h5file).parent) == Path(want)


def test_config_attribute_is_the_resolved_yaml(result, h5file):
    with h5py.File(h5file) as f:
        stored = yaml.safe_load(f.attrs["config_yaml"])
        assert _without_paths(stored) == _without_paths(result.spec.resolved)
        _paths_resolve_back(stored, result.spec, h5file)
        assert "/" not in f.attrs["config_file"] or not f.attrs["config_file"].startswith("/")
        assert yaml.safe_load(f.attrs["config_yaml"])["acquisition"]["hits_per_run"] == 5
        assert yaml.safe_load(f.attrs["stage_yaml"]) == result.stage.config


# ----------------------------------------------------------------------------- the document
def _normalise(name: str, test: str) -> str:
    name = name.replace(f"/sections/{test}", "/sections/<test>")
    return re.sub(r"/run_\d\d(?=/|@|$)", "/run_NN", name)


def _linked(group, prefix=""):
    """Every object of ``group`` by every name it has (a hard link too), with that name."""
    for key in group:
        obj = group[key]
        yield f"{prefix}/{key}", obj
        if isinstance(obj, h5py.Group):
            yield from _linked(obj, f"{prefix}/{key}")


def _written_layout(path):
    paths, columns = set(), {}
    with h5py.File(path) as f:
        test = f.attrs["test"]
        paths |= {"/"} | {f"/@{a}" for a in f.attrs}
        for full, obj in _linked(f):
            name = _normalise(full, test)
            paths.add(name)
            paths |= {f"{name}@{a}" for a in obj.attrs
                      if not (isinstance(obj, h5py.Dataset) and
                              a in META | {"column_units", "nullable_columns", "integer_columns",
                                           "tristate_bool_columns"})}
            if isinstance(obj, h5py.Dataset) and obj.dtype.names:
                columns[name] = list(obj.dtype.names)
    return paths, columns


def _declared_layout(store: str):
    """The test file's paths and table columns as the layout table declares them for a
    file of store mode ``store`` written by the wide-band method (no picks: `hammerlab
    run`'s automatic selection), of a test that is not a driving point (test3: no
    ``checks`` group)."""
    from hammerlab.export.hdf5.layout import DERIVED_H2_ATTR, IMPACT
    paths, columns = set(), {}
    for e in IMPACT:
        if not e.kept(store) or e.path.endswith(("@pick_hz", "/picks")) or "/picks" in e.path:
            continue
        if e.path.startswith("/sections/<test>/checks"):
            continue
        paths.add(e.path)
        if e.columns:
            columns[e.path] = e.columns.split()
    if store == "frf":      # H2 is exactly Gyy / conj(Gfy) of test3's spectra: derived
        paths -= {p for p in paths if p.endswith("/H2")}
    else:
        paths -= {p for p in paths if p.endswith("@" + DERIVED_H2_ATTR)}
    return paths, columns


@pytest.mark.parametrize("store", ["full", "frf", "summary"])
def test_a_written_file_holds_exactly_the_layout_tables_paths(result, tmp_path, store):
    written, wcols = _written_layout(write_result(result, tmp_path / "test3.h5", store=store))
    declared, dcols = _declared_layout(store)
    assert sorted(written - declared) == [], "written but not in the layout table"
    assert sorted(declared - written) == [], "in the layout table but not written"
    assert {k: wcols[k] for k in dcols} == dcols
    untabled = {"/sections/<test>/summary", "/sections/<test>/comparison"}  # summary.csv's
    assert set(dcols) == set(wcols) - untabled


def test_every_dataset_carries_the_unit_and_quantity_of_its_entry(h5file):
    from hammerlab.export.hdf5.layout import entry_for
    with h5py.File(h5file) as f:
        for ds in (o for o in _objects(f) if isinstance(o, h5py.Dataset)):
            e = entry_for(ds.name)
            assert e.kind == ("table" if ds.dtype.names else "dataset"), ds.name
            if not ds.dtype.names:
                assert ds.attrs["unit"] == e.unit, ds.name
            if "{" not in e.quantity:
                assert ds.attrs["quantity"] == e.quantity, ds.name


def test_the_layout_document_is_the_one_generated_from_the_table():
    from hammerlab.export.hdf5.layout_doc import markdown
    assert DOC.read_text(encoding="utf-8") == markdown(), \
        "run: python -m hammerlab.export.hdf5.layout_doc --markdown docs/hdf5-layout.md"


# ----------------------------------------------------------------------------- atomic writes
def _leftovers(folder: Path) -> list:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".partial"))


def test_failed_write_leaves_nothing_and_keeps_the_old_file(result, tmp_path, monkeypatch):
    target = tmp_path / "test3.h5"

    def boom(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(hdf5_writer, "_write_run", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_result(result, target)
    assert not target.exists()
    assert _leftovers(tmp_path) == []
    monkeypatch.undo()
    write_result(result, target)
    before = _digest(target)
    monkeypatch.setattr(hdf5_writer, "_write_run", boom)
    with pytest.raises(RuntimeError):
        write_result(result, target)
    assert _digest(target) == before
    assert _leftovers(tmp_path) == []
    read_result(target)


KILLED_WRITER = textwrap.dedent("""
    import sys, time
    from hammerlab.export.hdf5 import writer as hdf5_writer
    from hammerlab.virtual_test.chain import run_test
    from hammerlab.virtual_test.config import load_test

    result = run_test(load_test("test3", overrides={"acquisition": {"runs": 2, "hits_per_run": 5}}))
    real = hdf5_writer._write_run

    def slow(*args):
        real(*args)
        print("half written", flush=True)
        time.sleep(60)

    hdf5_writer._write_run = slow
    hdf5_writer.write_result(result, sys.argv[1])
""")


def test_sigkilled_write_leaves_the_previous_file_intact(h5file, tmp_path):
    target = tmp_path / "test3.h5"
    target.write_bytes(Path(h5file).read_bytes())
    before = _digest(target)
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(target)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.strip() == "half written", proc.stderr.read()
        # built in memory: nothing of the new file is on the disk yet
        assert _leftovers(tmp_path) == [] and _digest(target) == before
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert _digest(target) == before
    assert [p.name for p in tmp_path.glob("*.h5")] == ["test3.h5"]
    check_file(target)


# ----------------------------------------------------------------------------- bad files
def test_check_file_names_the_file_for_bad_input(tmp_path, h5file):
    with pytest.raises(InputError, match="no such file") as e:
        check_file(tmp_path / "missing.h5")
    assert "missing.h5" in str(e.value)
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5")
    with pytest.raises(InputError, match="not an HDF5 file"):
        check_file(text)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(InputError, match="another layout") as e:
        check_file(other)
    assert "other.h5" in str(e.value)
    future = tmp_path / "future.h5"
    future.write_bytes(Path(h5file).read_bytes())
    with h5py.File(future, "r+") as f:
        f.attrs["format"] = "hammerlab-impact/2"
    with pytest.raises(InputError, match="corrupt file"):     # edited after writing
        read_result(future)
    hdf5_writer.seal(future)                                  # as a future writer seals it
    with pytest.raises(InputError, match="version"):
        read_result(future)


def test_the_documented_pandas_snippet_works(h5file, result, tmp_path):
    """The five lines of docs/hdf5-layout.md load an FRF and the summary table: strings as
    str, missing values as NaN (never -1), the numbers equal to the result's."""
    text = DOC.read_text()
    code = re.search(r"## Reading it without hammerlab.*?```python\n(.*?)```", text, re.S).group(1)
    code = code.replace("results/test3/test3.h5", str(h5file))
    ns: dict = {}
    exec(code, ns)
    summary, H1, f_hz = ns["summary"], ns["H1"], ns["f_hz"]
    np.testing.assert_array_equal(H1, result.average.H1[0])
    np.testing.assert_array_equal(f_hz, result.frequency_hz)
    assert len(summary) == len(result.summary)
    assert all(isinstance(x, str) for x in summary["channel"])
    for row, want in zip(summary.to_dict("records"), result.summary):
        assert row["peak_hz_mean"] == want.peak_hz_mean
        if want.table_row is None:
            assert np.isnan(row["table_row"])
        else:
            assert row["table_row"] == want.table_row
        assert (np.isnan(row["shape_agrees"]) if want.shape_agrees is None
                else bool(row["shape_agrees"]) == want.shape_agrees)


@pytest.mark.parametrize("store", ["full", "frf", "summary"])
def test_the_attribute_digest_logged_while_writing_is_the_one_read_back(result, tmp_path,
                                                                       store):
    """The writer digests the attributes as it writes them; a reader (`check_file`)
    recomputes the digest by reading every attribute back. Both must agree in every store
    mode, and a changed attribute must break the agreement."""
    import h5py
    from hammerlab.export.hdf5.codec import ATTRS_DIGEST_ATTR, attributes_digest
    path = write_result(result, tmp_path / f"{store}.h5", store=store)
    with h5py.File(path, "r") as f:
        assert attributes_digest(f) == f.attrs[ATTRS_DIGEST_ATTR]
    with h5py.File(path, "r+") as f:
        f["model"].attrs["n_dof"] = 25
        assert attributes_digest(f) != f.attrs[ATTRS_DIGEST_ATTR]


@pytest.mark.parametrize("dtype, shape, shuffle", [
    ("<f8", (5, 8192), False), ("<f8", (4, 3, 8191), True), ("<i4", (3, 1001), True),
    ("<f4", (2, 7), False), ("<f8", (3, 4096), True)])
def test_prebuilt_chunks_are_the_bytes_hdf5s_filters_write(tmp_path, dtype, shape, shuffle):
    """`chunks.record_chunks` (shuffle, zlib, HDF5's Fletcher-32) against the chunks HDF5
    itself stores through its filters, read back raw; odd byte counts and a record of
    zeros included."""
    from hammerlab.export.hdf5.chunks import fletcher32, record_chunks
    rng = np.random.default_rng(7)
    data = (rng.standard_normal(shape) * 1000).round(2).astype(dtype)
    data[0] = 0
    with h5py.File(tmp_path / "ref.h5", "w") as f:
        ds = f.create_dataset("d", data=data, compression="gzip", compression_opts=1,
                              shuffle=shuffle, chunks=(1,) + shape[1:], fletcher32=True)
        zero = (0,) * (len(shape) - 1)
        stored = [ds.id.read_direct_chunk((i,) + zero) for i in range(shape[0])]
    assert [c for _, c in stored] == record_chunks(data, 1, shuffle)
    assert all(mask == 0 for mask, _ in stored)
    # the checksum alone, on odd lengths and on words whose sums wrap
    for b in (b"", b"\x01", b"ab", b"abc", b"\xff" * 721, bytes(range(256)) * 9):
        with h5py.File(tmp_path / "c.h5", "w") as f:
            raw = np.frombuffer(b, np.uint8)
            if raw.size == 0:
                continue
            ds = f.create_dataset("c", data=raw[None, :], chunks=(1, raw.size),
                                  fletcher32=True)
            chunk = ds.id.read_direct_chunk((0, 0))[1]
        assert chunk[:-4] == b and int.from_bytes(chunk[-4:], "little") == fletcher32(b)


@pytest.fixture(scope="module")
def compressed_result():
    """A test whose records are large enough to be stored compressed (> COMPRESS_ABOVE)."""
    return run_test(load_test("test3", overrides={"acquisition": {"runs": 2,
                                                                  "hits_per_run": 10}}))


def test_a_file_from_prebuilt_chunks_holds_what_the_filters_would_write(compressed_result,
                                                                        tmp_path):
    """`hammerlab run` compresses each run's records on a thread while the test goes on
    (chunks.precompressing + writer.precompress_run); the file must hold the same
    datasets, chunk for chunk, with valid checksums, and pass `check_file`."""
    from hammerlab.export.hdf5.chunks import precompressing
    from hammerlab.export.hdf5.writer import precompress_run
    result = compressed_result
    plain = write_result(result, tmp_path / "plain.h5")
    with precompressing() as comp:
        for run in result.runs:
            precompress_run(comp, run.force_n, run.response_ms2)
        taken = len(comp._jobs)
        fast = write_result(result, tmp_path / "fast.h5")
        assert taken == 2 * len(result.runs) and comp._jobs == []   # every one was used
    check_file(fast)
    with h5py.File(plain, "r") as a, h5py.File(fast, "r") as b:
        names = []
        a.visit(names.append)
        for name in names:
            x, y = a[name], b[name]
            assert x.attrs.keys() == y.attrs.keys()
            if not isinstance(x, h5py.Dataset):
                continue
            assert (x.compression, x.shuffle, x.fletcher32, x.chunks) == \
                (y.compression, y.shuffle, y.fletcher32, y.chunks), name
            for field in (x.dtype.names or (None,)):
                u = x[()] if field is None else x[()][field]
                v = y[()] if field is None else y[()][field]
                assert np.array_equal(u, v, equal_nan=u.dtype.kind in "fc"), (name, field)
            if x.chunks and x.ndim > 1 and x.compression:
                zero = (0,) * (x.ndim - 1)
                for i in range(x.shape[0]):
                    assert x.id.read_direct_chunk((i,) + zero) == \
                        y.id.read_direct_chunk((i,) + zero), name


def test_records_the_compressor_was_not_given_go_through_the_filters(compressed_result,
                                                                     tmp_path):
    """Chunks built from other bytes or settings are never used: a compressor handed a
    changed copy of the records leaves the file as the filters write it."""
    from hammerlab.export.hdf5.chunks import precompressing
    result = compressed_result
    with precompressing() as comp:
        run = result.runs[0]
        other = np.array(run.force_n)
        other[0, 0] += 1.0
        comp.submit(other, 1, False)                  # other bytes
        comp.submit(run.response_ms2, 1, False)       # other shuffle setting
        path = write_result(result, tmp_path / "t.h5")
        assert len(comp._jobs) == 2                   # neither was taken
    with h5py.File(path, "r") as f:
        assert np.array_equal(f["sections/test3/runs/run_01/time/force"][()], run.force_n)


def test_large_records_are_not_compressed_ahead(compressed_result, monkeypatch):
    """Records above `writer.PRECOMPRESS_MAX_BYTES` stay out of the compressor (it would
    hold them and their chunks until the write, memory the job estimate does not count)."""
    from hammerlab.export.hdf5 import writer
    from hammerlab.export.hdf5.chunks import precompressing
    run = compressed_result.runs[0]
    with precompressing() as comp:
        writer.precompress_run(comp, run.force_n, run.response_ms2)
        assert len(comp._jobs) == 2
    monkeypatch.setattr(writer, "PRECOMPRESS_MAX_BYTES", run.force_n.nbytes - 1)
    with precompressing() as comp:
        writer.precompress_run(comp, run.force_n, run.response_ms2)
        assert comp._jobs == []


def test_fletcher32_of_a_chunk_larger_than_int64_sums_allow(tmp_path):
    """Above ~46 MB the weighted sum of Fletcher-32 overflows int64; the checksum is
    summed in blocks and must still be HDF5's (one 48 MB chunk, stored by HDF5)."""
    from hammerlab.export.hdf5.chunks import fletcher32
    raw = np.random.default_rng(5).integers(0, 256, 48_000_001, dtype=np.uint8)
    with h5py.File(tmp_path / "big.h5", "w") as f:
        ds = f.create_dataset("c", data=raw[None, :], chunks=(1, raw.size), fletcher32=True)
        chunk = ds.id.read_direct_chunk((0, 0))[1]
    assert int.from_bytes(chunk[-4:], "little") == fletcher32(raw.tobytes())


def test_the_compressor_gets_the_results_own_records(compressed_result):
    """`run_test(on_records=...)` hands the result's own read-only arrays (no second copy
    of the records is kept while the test runs)."""
    seen = []
    result = run_test(compressed_result.spec,
                      on_records=lambda f, r: seen.append((f, r)))
    assert len(seen) == len(result.runs)
    for (f, r), run in zip(seen, result.runs):
        assert np.shares_memory(f, run.force_n) and np.shares_memory(r, run.response_ms2)
        assert not f.flags.writeable and not r.flags.writeable


def _through_h5py(monkeypatch):
    from hammerlab.export.hdf5 import codec
    monkeypatch.setattr(codec, "_DIRECT", False)


@pytest.mark.parametrize("store", ["full", "frf", "summary"])
def test_direct_datasets_and_attributes_are_the_bytes_h5py_writes(result, tmp_path, store,
                                                                  monkeypatch):
    """`codec` creates numeric attributes and datasets with HDF5's calls directly instead of
    h5py's high-level ones, for speed: the file must be the same bytes as h5py makes it, in
    every store mode (a reproducible time, so that the two writes can be compared)."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    direct = write_result(result, tmp_path / f"direct_{store}.h5", store=store)
    _through_h5py(monkeypatch)
    ref = write_result(result, tmp_path / f"h5py_{store}.h5", store=store)
    assert _digest(direct) == _digest(ref)


@pytest.mark.parametrize("libver", ["earliest", "v110"])
def test_direct_path_edge_values_are_the_bytes_h5py_writes(tmp_path, monkeypatch, libver):
    """Values the writers do not all use today: every numeric kind, big-endian, 0-d and
    empty arrays, compact and chunked storage, tables with text, and an attribute written
    twice (replaced)."""
    from hammerlab.export.hdf5 import codec

    def write(path):
        with h5py.File(path, "w", libver=(libver, "latest")) as f, \
                codec.compact_datasets(64 if libver == "v110" else 0), \
                codec.compression(16, 1, "fciu"):
            g = f.create_group("g")
            for i, v in enumerate([1.5, 3, True, np.float32(2.5), np.int16(-4), np.uint8(7),
                                   np.complex128(1 - 2j), np.bool_(False),
                                   np.arange(3.0), np.array([[1, 2], [3, 4]], ">i4"),
                                   np.zeros(0), np.array(5.0), np.nan, ["a", "b"], None]):
                codec.put_attr(g, f"a{i}", codec.attr_value(v))
            codec.put_attr(g, "a0", 2.5)                       # replaced
            for i, d in enumerate([np.arange(5.0), np.arange(40.0).reshape(2, 20),
                                   np.arange(7, dtype=">f8"), np.array([True, False]),
                                   np.arange(30, dtype=np.int32), np.zeros((0, 3)),
                                   np.array(4.0), np.ones(3, complex),
                                   np.asfortranarray(np.arange(12.0).reshape(3, 4)),
                                   # an h5py enum: a dtype equal to plain int8 but for its
                                   # metadata; then plain int8 (types cached per dtype)
                                   np.array([0, 1, 1], h5py.enum_dtype({"a": 0, "b": 1},
                                                                       basetype="i1")),
                                   np.array([0, 1, 1], np.int8)]):
                codec.dataset(g, f"d{i}", d, "1", "test")
            codec.write_table(g, "t", [{"name": "x", "hz": 1.0, "n": 2, "ok": True},
                                       {"name": "é", "hz": None, "n": None, "ok": None}],
                              "a table")
            codec.write_table(g, "empty", [], "no rows")
        return path

    direct = write(tmp_path / "direct.h5")
    _through_h5py(monkeypatch)
    ref = write(tmp_path / "h5py.h5")
    assert _digest(direct) == _digest(ref)
    with h5py.File(direct, "r") as f:
        assert f["g"].attrs["a0"] == 2.5 and f["g"].attrs["a9"].dtype == np.dtype(">i4")
        assert f["g/d8"][()].tolist() == np.arange(12.0).reshape(3, 4).tolist()
        assert h5py.check_enum_dtype(f["g/d9"].dtype) == {"a": 0, "b": 1}
        assert h5py.check_enum_dtype(f["g/d10"].dtype) is None


# ----------------------------------------------------------------------------- index page
def test_index_page_shows_the_stage_rows_the_file_stores_and_solves_no_model(
        result, h5file, tmp_path, monkeypatch):
    """The index's model column is the file's ``model_rows`` (the stage without its
    accelerometers against the table, as `hammerlab modes --compare` matches it): no
    eigenproblem is solved while the page is made."""
    import html
    import shutil
    import hammerlab.structure.modal as modal
    from hammerlab.comparison.matching import assign_rows
    from hammerlab.comparison.table import load_table
    from hammerlab.export.index_page import write_index
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.model import assemble
    bare = modal.modes(assemble(load_stage(result.spec.stage_path)))
    want = {mt.table.row: mt.frequency_hz
            for mt in assign_rows(load_table(result.spec.table_path), bare).matches}
    stored = {r["table_row"]: r["model_hz"] for r in read_result(h5file).model_rows}
    assert stored == want
    (tmp_path / "res" / "test3").mkdir(parents=True)
    shutil.copy(h5file, tmp_path / "res" / "test3" / "test3.h5")

    def no_solve(*a, **k):
        raise AssertionError("the index solved a model")
    monkeypatch.setattr(modal, "modes", no_solve)
    write_index(tmp_path / "res", tmp_path / "page")
    page = (tmp_path / "page" / "index.html").read_text(encoding="utf-8")
    table = next(t for t in re.findall(r"<table>(.*?)</table>", page, re.S)
                 if "paper experiment" in t)
    for tr in re.findall(r"<tr>(.*?)</tr>", table, re.S)[1:]:
        c = [html.unescape(re.sub("<[^>]+>", "", x)).strip()
             for x in re.findall(r"<td[^>]*>(.*?)</td>", tr, re.S)]
        hz = want[int(c[0])]
        assert (c[4] == "-") == (hz is None)
        if hz is not None:
            assert float(c[4].split()[0]) == pytest.approx(hz, abs=0.05)


# ----------------------------------------------------------------------------- the checker
def _drop(path: Path, concrete_path: str) -> None:
    with h5py.File(path, "r+") as f:
        if "@" in concrete_path:
            obj, attr = concrete_path.split("@", 1)
            del f[obj or "/"].attrs[attr]
        else:
            del f[concrete_path]


#: what the checker looks at before the layout table: the format and the one section
GATE = {"/", "/@format", "/model", "/sections", "/sections/<test>"}


@pytest.mark.parametrize("store", ["full", "frf", "summary"])
def test_the_checker_names_each_required_path_a_file_lacks(result, tmp_path, store):
    """Each path the layout table requires in a store mode, taken out of a file of that
    mode, is what the checker names (the first run's, the last run's), with its message."""
    import shutil
    from hammerlab.export.hdf5.layout import IMPACT, concrete
    src = write_result(result, tmp_path / "src.h5", store=store)
    check_file(src)
    last = f"run_{len(result.runs):02d}"
    checked = 0
    for e in IMPACT:
        if not (e.required and e.kept(store)) or e.path in GATE or e.path.endswith("run_NN"):
            continue                        # (a run group stands for each run there is)
        where = concrete(e.path, "test3", last)
        with h5py.File(src) as f:
            obj, _, attr = where.partition("@")
            if (obj or "/") not in f or (attr and attr not in f[obj or "/"].attrs):
                continue                    # left out where derivable (H2), the synthesis's
        bad = tmp_path / "bad.h5"
        shutil.copy(src, bad)
        _drop(bad, where)
        with pytest.raises(InputError) as exc:
            check_file(bad, verify_content=False)
        root_attr = e.path.startswith("/@")
        assert exc.value.message == ("incomplete hammerlab-impact file: missing"
                                     + (" attribute" if root_attr else "")), where
        assert exc.value.key == where, where
        checked += 1
    # every one but the H2 a reduced file derives from its spectra (test3's is derivable)
    want = [e for e in IMPACT if e.required and e.kept(store) and e.path not in GATE
            and not e.path.endswith("run_NN") and not (store == "frf" and e.derived)]
    assert checked == len(want) > 30


def test_the_checker_refuses_time_records_in_a_reduced_file(result, tmp_path):
    p = write_result(result, tmp_path / "frf.h5", store="frf")
    with h5py.File(p, "r+") as f:
        f["sections/test3/runs/run_01/time"].create_dataset("force", data=np.zeros(3))
    with pytest.raises(InputError) as exc:
        check_file(p, verify_content=False)
    assert exc.value.message == "holds time records although its store mode is frf"
    assert exc.value.key == "/sections/test3/runs/run_01/time/force"
