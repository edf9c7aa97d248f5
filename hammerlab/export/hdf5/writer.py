"""Writing a `TestResult` as one self-describing hammerlab-impact HDF5 file.

The writer writes what the result carries (the stage, modes, sensor figures, pooled
average, table rows and summary rows); it never rebuilds the chain or re-reads a config.
The file is built in memory (HDF5's core driver, `memory_file`), so the HDF5 library
never writes to the disk itself (on a full disk it used to fail mid-way, print pages of
errors and at times crash the process). Its exact size is then checked against the free
space, and its bytes are written under a hidden temporary name in the target folder,
flushed to disk and renamed over the final name with `os.replace`: an interrupted or
failed write never leaves a truncated file under the final name, and a previous file
there survives until the new one is complete.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np
import yaml

from ... import __version__
from ...atomic import atomic_path
from ...identification.peaks import Peak
from ...sensors.accelerometer import sensor_overload_acceleration_ms2
from ...virtual_test.result import SummaryRow, TestResult
from ..uffnodes import direction_code, point_nodes
from ...configio import plain, portable_ref
from ...errors import InputError
from .codec import (ATTRS_DIGEST_ATTR, COMPRESS_ABOVE, attributes_digest, compact_datasets,
                    compresses, compression, dataset, file_digest, logging_attributes,
                    put_attr, set_attrs, strings, write_table)
from .layout import (CORRELATION_TEXT, DERIVED_H2_ATTR, DERIVED_H2_TEXT, ERROR_TEXT, FORMAT,
                     H1_RECIPE, STORE_ATTR, STORE_MODES, SYNTHESIS, USERBLOCK_MAGIC,
                     USERBLOCK_SIZE, entry_for)

__all__ = ["write_result", "STORE_COMPRESSION", "memory_file"]

#: (compress arrays above this many values, gzip level) per store mode. A full file keeps
#: its large time records compressed and its FRFs plain (fast to read); the reduced files
#: of a campaign compress every numeric array above 256 values: gzip with shuffle saves 14 % on
#: the complex FRFs, 20-25 % on the real spectra and 95 % on frequency axes, and levels
#: above 1 save under 0.5 % more for 1.5-3x the time (measured on test3, docs/campaigns.md)
STORE_COMPRESSION = {"full": (COMPRESS_ABOVE, 1, "fc"), "frf": (256, 1, "fciu"),
                     "summary": (256, 1, "fciu")}
#: the oldest HDF5 file format a file may use, per store mode. A full file stays readable by
#: any HDF5; the reduced files use the 1.10 format (HDF5 >= 1.10, 2016; h5py >= 2.7), whose
#: compact object headers and chunk indexes take about 60 % less than the 1.8 ones: the
#: metadata of the ~300 small datasets of a test3 file was a third of a frf file.
STORE_LIBVER = {"full": "earliest", "frf": "v110", "summary": "v110"}
#: datasets up to this many bytes are compact (`codec.compact_datasets`) where the format's
#: object headers are checksummed (1.10); a full file keeps fletcher32 on every one
STORE_COMPACT_BYTES = {"full": 0, "frf": 4096, "summary": 4096}


def _put(group, name: str, data, *, fields: dict | None = None, **kw):
    """``codec.dataset`` with the ``unit`` and ``quantity`` of the path's entry in the
    layout table (`layout.entry_for`; ``fields`` fill the quantity's ``{name}`` fields)."""
    e = entry_for(f"{group.name.rstrip('/')}/{name}")
    q = e.quantity.format(**fields) if fields else e.quantity
    return dataset(group, name, data, e.unit, q, **kw)


def _table(group, name: str, rows, *, fields: dict | None = None, columns=None, **kw):
    """``codec.write_table`` with the ``quantity`` and the columns of the path's entry (as
    `_put`; ``columns`` where the entry leaves them to a row type, `SummaryRow`)."""
    e = entry_for(f"{group.name.rstrip('/')}/{name}")
    q = e.quantity.format(**fields) if fields else e.quantity
    return write_table(group, name, rows, q, columns=columns or e.columns.split() or None,
                       **kw)


def write_result(result: TestResult, path, store: str = "full",
                 compress: tuple | None = None) -> Path:
    """Write a `TestResult` to an HDF5 file (format `FORMAT`, see docs/hdf5-layout.md).

    Parameters
    ----------
    result:
        The result of `hammerlab.virtual_test.chain.run_test`.
    path:
        The file to write; its folder is created if needed. An existing file there is
        replaced atomically once the new one is complete.

    store:
        What the file keeps (`layout.STORE_MODES`, recorded as the root attribute
        ``store``): ``full`` everything; ``frf`` all but the time records and windows;
        ``summary`` the model and the tables only (docs/hdf5-layout.md, "Store modes").
    compress:
        ``(above, level)``: gzip level for float arrays of more than ``above`` values
        (default `STORE_COMPRESSION` of the mode; level 0: none).

    Returns
    -------
    Path
        The path written.
    """
    if store not in STORE_MODES:
        raise ValueError(f"store must be one of {', '.join(STORE_MODES)}, not {store!r}")
    path = Path(path)
    with compression(*(compress or STORE_COMPRESSION[store])), \
            compact_datasets(STORE_COMPACT_BYTES[store]), logging_attributes() as log:
        with memory_file(path, libver=(STORE_LIBVER[store], "latest")) as f:
            _write_root(f, result)
            put_attr(f, STORE_ATTR, store)
            _write_model(f.create_group("model"), result)
            sec = f.create_group("sections").create_group(result.spec.name)
            _write_section(sec, result, store)
            # the digest of what was logged while writing, not read back (0.1-0.2 s of a
            # full test3 file); a reader recomputes it by reading, and
            # tests/test_export_hdf5.py checks that both agree in every store mode
            f.attrs[ATTRS_DIGEST_ATTR] = attributes_digest(f, log)
    return path


#: the steps in which the core driver grows a file in memory (HDF5's default, 64 KiB, makes
#: a 6.5 MiB test3 file in about 100 reallocations)
CORE_BLOCK_BYTES = 1 << 20


@contextlib.contextmanager
def memory_file(path, *, sealed: bool = True, **kw):
    """Yield a new HDF5 file for ``path`` built in memory (the core driver without a
    backing store: ``f.filename`` is ``path``, nothing touches the disk). When the block
    ends without an error, the file's image (``FileID.get_file_image``), after a user
    block with its SHA-256 if ``sealed`` (`seal_block`), is written to ``path`` whole:
    `write_image`. It costs memory of twice the file's size for a moment (the driver's
    buffer and the image)."""
    path = Path(path)
    if sealed:
        kw["userblock_size"] = USERBLOCK_SIZE
    with h5py.File(str(path), "w", driver="core", backing_store=False,
                   block_size=CORE_BLOCK_BYTES, **kw) as f:
        yield f
        f.flush()
        image = f.id.get_file_image()
    write_image(path, (seal_block(image), image) if sealed else (image,))


def seal_block(image: bytes) -> bytes:
    """The user block of an HDF5 image made with a `USERBLOCK_SIZE` user block (the
    image holds what follows it): the SHA-256 of the image, padded with zeros."""
    head = USERBLOCK_MAGIC + hashlib.sha256(image).hexdigest().encode() + b"\n"
    return head.ljust(USERBLOCK_SIZE, b"\0")


def seal(path: Path) -> None:
    """Write the SHA-256 of a file after its user block into the user block."""
    digest = file_digest(path)
    head = USERBLOCK_MAGIC + digest.encode() + b"\n"
    with open(path, "r+b") as fh:
        fh.write(head.ljust(USERBLOCK_SIZE, b"\0"))


def write_image(path: Path, parts) -> None:
    """Write the bytes ``parts``, one after the other, to ``path`` atomically
    (`atomic_path`) once its file system is seen to have room for exactly that many bytes
    (`outputs.check_free`): a full disk is one error line before anything is written, and
    a disk that fills up anyway fails in a plain write, the temporary file removed."""
    from ...outputs import check_free
    check_free(path, sum(len(b) for b in parts))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            for b in parts:
                fh.write(b)


def _creation_time() -> tuple[str, bool]:
    """The creation time to record, and whether it is a reproducible-build time:
    ``SOURCE_DATE_EPOCH`` (seconds since 1970, the reproducible-builds convention) when it
    is set, so that two runs with it set write byte-identical files."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch is not None:
        try:
            t = datetime.fromtimestamp(int(epoch.strip()), timezone.utc)
            return t.isoformat(timespec="seconds"), True
        except (ValueError, OverflowError, OSError):
            raise InputError("SOURCE_DATE_EPOCH must be whole seconds since 1970",
                             key="SOURCE_DATE_EPOCH", value=epoch) from None
    return datetime.now(timezone.utc).isoformat(timespec="seconds"), False


def _write_root(f, result: TestResult) -> None:
    spec = result.spec
    # config files named without the user's absolute paths (docs/hdf5-layout.md)
    base = Path(f.filename).parent
    config = dict(spec.resolved)
    config["stage"] = portable_ref(spec.stage_path, "stage", base)
    config["table"] = portable_ref(spec.table_path, "table", base)
    created, reproducible = _creation_time()
    set_attrs(f, {
        "format": FORMAT,
        "hammerlab_version": __version__,
        "created_utc": created,
        "seed": int(spec.seed),
        "test": spec.name,
        "config_yaml": _yaml_text(config),
        "config_file": portable_ref(spec.file, "test", base),
        "stage_yaml": _yaml_text(_plain(result.stage.config)),
        "stage_file": config["stage"],
        "rerun": ("write stage_yaml to stage.yaml and config_yaml to test.yaml with its "
                  "'stage:' key pointing at that file, then: hammerlab run test.yaml"),
        # a wall time differs run to run: not recorded for a reproducible build
        "elapsed_s": 0.0 if reproducible else float(result.elapsed_s),
    })


#: libyaml's emitter with the safe representer: the text of `yaml.safe_dump` (the same
#: representer and settings; identical on the shipped configs) in a fifth of the time
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _yaml_text(data) -> str:
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, allow_unicode=True)


def _plain(data):
    return plain(data)


def _write_model(g, result: TestResult) -> None:
    m = result.modes
    asm = m.assembly
    stage = result.stage
    pose = asm.pose_m
    set_attrs(g, {
        "stage": stage.name, "source": stage.source, "motors": stage.motors,
        "pose_axes": [a.name for a in stage.pose_axes] or [""],
        "pose_m": np.array([float(pose.get(a.name, 0.0)) for a in stage.pose_axes]),
        "n_dof": int(asm.M.shape[0]),
    })
    _put(g, "M", asm.M)
    _put(g, "K", asm.K)
    _put(g, "C", m.damping_matrix())
    labels = stage.dof_labels()
    _put(g, "dof_labels", strings(labels))
    _put(g, "dof_units", strings("rad" if lab.rsplit(".", 1)[1].startswith("r") else "m"
                                 for lab in labels))
    mg = g.create_group("modes")
    _put(mg, "frequency_hz", m.frequency_hz)
    _put(mg, "damping_ratio", m.damping_ratio)
    _put(mg, "label", strings(lab.text() for lab in m.labels))
    _put(mg, "shapes", m.shapes)
    _put(mg, "kinetic_energy", m.kinetic_energy)
    _put(mg, "rigid", np.asarray(m.rigid, bool))
    bodies = []
    for i, b in enumerate(stage.bodies):
        ref = stage.reference_m(b.name, pose)
        bodies.append({"number": i + 1, "name": b.name, "label": b.label,
                       "mass_kg": float(b.props.mass_kg), "x_m": float(ref[0]),
                       "y_m": float(ref[1]), "z_m": float(ref[2]), "uff_node": i + 1})
    _table(g, "bodies", bodies)
    pts = []
    nodes = point_nodes(len(stage.points))
    for node, (name, p) in zip(nodes, stage.points.items()):
        pos = stage.point_position_m(name, pose)
        pts.append({"name": name, "body": p.body, "x_m": float(pos[0]), "y_m": float(pos[1]),
                    "z_m": float(pos[2]), "description": p.description,
                    "uff_node": int(node)})
    _table(g, "points", pts)
    _table(g, "added_masses",
           [{"name": a.name, "point": a.point, "mass_kg": float(a.mass_kg)}
            for a in stage.added_masses],
           kinds={"name": "str", "point": "str", "mass_kg": "float"})


def _section_attrs(result: TestResult) -> dict:
    spec = result.spec
    acq, proc, h = spec.acquisition, spec.processing, spec.hammer
    sensor, amp = result.sensor, result.amplifier
    tau = proc.exponential_tau_s
    return {
        "test": spec.name, "description": spec.description,
        "excitation_point": spec.excitation.point,
        "excitation_direction": spec.excitation.direction_name,
        "excitation_dof_id": spec.excitation.dof_id,
        "response_points": [c.point for c in spec.responses],
        "response_directions": [c.direction_name for c in spec.responses],
        "response_dof_ids": [c.dof_id for c in spec.responses],
        "shows": list(spec.shows) or [""],
        "hammer_model": result.hammer.name, "hammer_tip": result.tip.name,
        "hammer_sensitivity_v_per_n": float(result.force_v_per_n),
        "hammer_range_n": float(result.hammer.range_n),
        "hammer_head_mass_kg": float(result.hammer.head_mass_kg),
        "nominal_force_n": float(h.force_n),
        "sensor_model": sensor.model,
        "sensor_charge_sensitivity_c_per_ms2": float(sensor.charge_sensitivity_c_per_ms2),
        "amplifier_gain_v_per_c": float(amp.gain_v_per_c),
        "amplifier_range_v": float(amp.output_range_v),
        "response_sensitivity_v_per_ms2": float(result.response_v_per_ms2),
        "response_overload_ms2": float(sensor_overload_acceleration_ms2(sensor, amp)),
        "sensor_mass_kg": float(sensor.mass_kg), "sensor_added_mass": bool(spec.sensor.added_mass),
        "sample_rate_hz": float(result.sample_rate_hz), "n_samples": int(result.n_samples),
        "record_length_s": float(result.daq.record_length_s),
        "bandwidth_hz": float(acq.bandwidth_hz), "resolution_hz": float(acq.resolution_hz),
        "adc_bits": int(acq.adc_bits),
        "force_range_v": float(result.ranges_v[0]),
        "response_range_v": float(result.ranges_v[1]),
        "range_mode": _range_mode(acq),
        "trigger_level_n": float(acq.trigger_level_n), "pretrigger_s": float(acq.pretrigger_s),
        "runs": int(acq.runs), "hits_per_run": int(acq.hits_per_run),
        "force_window_s": float(proc.force_window_s), "force_taper_s": float(proc.force_taper_s),
        "exponential_tau_s": float("nan") if tau is None else float(tau),
        "exponential_on_force": bool(proc.exponential_on_force),
        "min_frequency_hz": float(proc.f_min_hz), "max_frequency_hz": float(proc.f_max_hz),
        "min_coherence": float(proc.min_coherence),
        "prominence_db": float(proc.prominence_db),
        "noise_force_n": float(spec.noise_force_n),
        "noise_response_ms2": float(spec.noise_response_ms2),
    }


def _range_mode(acq) -> str:
    """'auto' (both channels autoranged), 'fixed', or per channel."""
    f = "auto" if acq.force_range_v is None else "fixed"
    r = "auto" if acq.response_range_v is None else "fixed"
    return f if f == r else f"force {f}, response {r}"


def _write_summary(sec, name: str, rows) -> None:
    _table(sec, name, [r.as_dict() for r in rows],
           columns=list(SummaryRow.columns()), kinds=SummaryRow.kinds(),
           units=SummaryRow.units())


def _write_stage_rows(sec, result: TestResult) -> None:
    """The table's rows against the stage's own modes, without the accelerometers (what
    ``hammerlab modes --compare`` gives; the index page shows them beside the tests):
    ``result.bare``, as `chain.run_test` made it (none written without)."""
    if result.bare is None:
        return
    m, assignment = result.bare
    mode_of = {mt.table.row: i for i, mt in assignment.row_of.items()}
    rows = []
    for mt in assignment.matches:
        i = mode_of.get(mt.table.row)
        rows.append({"table_row": mt.table.row, "model_mode": None if i is None else i + 1,
                     "model_hz": mt.frequency_hz, "shape_agrees": mt.shape_ok,
                     "model_label": None if i is None else m.labels[i].text()})
    _table(sec, "model_rows", rows,
           kinds={"table_row": "int", "model_mode": "int", "model_hz": "float",
                  "shape_agrees": "bool", "model_label": "str"},
           units={"table_row": "1", "model_mode": "1", "model_hz": "Hz"})

def _write_section(sec, result: TestResult, store: str = "full") -> None:
    spec = result.spec
    set_attrs(sec, _section_attrs(result))
    dof_ids = [c.dof_id for c in spec.responses]
    stage = result.stage
    node_of = dict(zip(stage.points, (int(n) for n in point_nodes(len(stage.points)))))
    _table(sec, "channels", [
        {"index": i, "dof_id": c.dof_id, "point": c.point, "direction": c.direction_name,
    "role": "response", "uff_node": node_of[c.point],
    "uff_dir": direction_code(c.direction_name),
    "transducer": result.sensor.model,
    "sensitivity_v_per_unit": float(result.response_v_per_ms2), "unit": "m/s^2"}
        for i, c in enumerate(spec.responses)] + [
        {"index": -1, "dof_id": spec.excitation.dof_id, "point": spec.excitation.point,
    "direction": spec.excitation.direction_name, "role": "reference",
    "uff_node": node_of[spec.excitation.point],
    "uff_dir": direction_code(spec.excitation.direction_name),
    "transducer": result.hammer.name,
    "sensitivity_v_per_unit": float(result.force_v_per_n), "unit": "N"}],
        units={"sensitivity_v_per_unit": "V/N or V/(m/s^2): V per the channel's unit"})
    _table(sec, "paper_table", [
        {"row": t.row, "simulation_hz": t.simulation_hz, "experiment_hz": t.experiment_hz,
    "shape": " ".join(t.shape), "shape_text": t.shape_text} for t in result.table],
        fields={"table_file": Path(spec.table_path).name})
    _write_summary(sec, "summary", result.summary)
    _write_summary(sec, "comparison", result.comparison)
    _write_stage_rows(sec, result)
    _table(sec, "outside_band",
           [{"channel_index": c, "channel": dof_ids[c], "frequency_hz": f,
             "coherence": coh} for c, f, coh in result.outside_band],
           kinds={"channel_index": "int", "channel": "str", "frequency_hz": "float",
                  "coherence": "float"}, units={"coherence": "1"})
    driving = result.driving_points()
    if driving:                          # a driving point's test only (test 7)
        checks = sec.create_group("checks")
        set_attrs(checks, {"band_hz": np.array([spec.processing.f_min_hz,
                                                spec.processing.f_max_hz], float)})
        write_driving_points(checks, driving)
    if store == "summary":              # the tables and each run's peaks and hits only
        runs = sec.create_group("runs")
        for run in result.runs:
            g = runs.create_group(f"run_{run.run:02d}")
            _run_attrs(g, run)
            _write_run_tables(g, run, dof_ids)
        return
    av = result.average
    avg = sec.create_group("average")
    set_attrs(avg, {"n_runs": len(result.runs), "reference": spec.excitation.dof_id,
                    "channels": dof_ids, "n_averages": int(av.n_averages)})
    _put(avg, "frequency_hz", av.frequency_hz)
    _put_estimate(avg, av, store)
    if result.synthesis is not None:
        _write_synthesis(avg, result.synthesis)
    runs = sec.create_group("runs")
    for run in result.runs:
        _write_run(runs.create_group(f"run_{run.run:02d}"), run, result, dof_ids, store)
    _write_identification(sec.create_group("identification"), result, dof_ids)


def _write_synthesis(avg, syn) -> None:
    """The pooled H1 synthesised from the identified model beside the measured one
    (`layout.SYNTHESIS`): channels x lines, NaN outside the band, with the correlation and
    error per channel."""
    name = SYNTHESIS.split("/", 1)[1]
    _put(avg, name, syn.full_axis()[:, 0, :], fields={"label": syn.label},
         synthesis_correlation=np.asarray(syn.correlation[:, 0], float),
         synthesis_error_pct=np.asarray(syn.error_pct[:, 0], float),
         band_hz=np.array(syn.band_hz, float), n_modes=int(syn.n_modes),
         n_background_poles=int(syn.n_background),
         model=(f"identification/diagram/modes: {syn.n_modes} modes (modal_pole_rad_s, "
                f"residues), {syn.n_background} background poles (background_pole_rad_s, "
                f"background_residues), residual terms lower_residual + upper_residual "
                f"s^2, s = i w + 1/exp_window_tau_s (identification.lsfd.synthesize)"),
         correlation_definition=CORRELATION_TEXT, error_definition=ERROR_TEXT)


def write_mode_statistics(mg, ms) -> None:
    """The modes' mean and run-to-run spread (`ModeStatistics`) as datasets of ``mg``."""
    _put(mg, "frequency_hz", np.array([m.frequency_hz for m in ms]))
    _put(mg, "frequency_hz_std", np.array([m.frequency_hz_std for m in ms]))
    _put(mg, "damping_ratio", np.array([m.damping_ratio for m in ms]))
    _put(mg, "damping_ratio_std", np.array([m.damping_ratio_std for m in ms]))
    _put(mg, "n_runs", np.array([m.n_runs for m in ms], np.int64))
    _put(mg, "mpc", np.array([m.mpc for m in ms]))


def write_diagram(g, d, frf: str) -> None:
    """The stabilization diagram ``d`` (`Identification.diagram`) as ``g/diagram``: every
    pole of every order with its class and cluster, the mode indicator and the selected
    modes; ``frf`` says which FRF it was computed from (the test's and the survey's)."""
    dg = g.create_group("diagram")
    set_attrs(dg, {"frf": frf, "indicator_kind": d.indicator_kind})
    _put(dg, "pole_order", d.pole_order)
    _put(dg, "pole_frequency_hz", d.pole_frequency_hz)
    _put(dg, "pole_damping_ratio", d.pole_damping_ratio)
    _put(dg, "pole_stability", d.pole_stability)
    _put(dg, "pole_selected", d.pole_selected)
    _put(dg, "indicator_frequency_hz", d.indicator_frequency_hz)
    _put(dg, "mode_indicator", d.mode_indicator)
    _modes_datasets(dg.create_group("modes"), d)


def _modes_datasets(g, idf) -> None:
    """The selected modes of one `Identification` (units as docs/hdf5-layout.md)."""
    _put(g, "frequency_hz", idf.frequency_hz)
    _put(g, "damping_ratio", idf.damping_ratio)
    _put(g, "frequency_hz_std", idf.frequency_hz_std)
    _put(g, "damping_ratio_std", idf.damping_ratio_std)
    _put(g, "mpc", idf.mpc)
    _put(g, "mpd_deg", idf.mpd_deg)
    _put(g, "complexity", idf.complexity)
    _put(g, "cluster_size", idf.cluster_size)
    _put(g, "shapes", idf.shapes)
    _put(g, "residues", idf.residues)
    _put(g, "lower_residual", idf.lower_residual)
    _put(g, "upper_residual", idf.upper_residual)


def _write_identification(g, result: TestResult, dof_ids) -> None:
    """The wide-band identification: the pooled FRF's stabilization diagram and modes, each
    run's modes, and the modes paired over the runs (docs/hdf5-layout.md)."""
    write_identification_group(g, result.identification, [run.run for run in result.runs],
                               result.spec.processing.method, dof_ids)


def write_identification_group(g, ident, run_numbers, method: str, dof_ids) -> None:
    """A `TestIdentification` (or None: the method's name only) as the group ``g``, the
    layout of a section's ``identification/`` (docs/hdf5-layout.md); ``run_numbers`` the
    number of each run (``runs/run_NN``)."""
    set_attrs(g, {"method": method, "channels": dof_ids})
    if ident is None:
        return
    d = ident.diagram
    s = d.settings
    set_attrs(g, {"max_order": int(s.max_order), "min_order": int(s.min_order),
                  "band_hz": np.array(s.band_hz, float), "weighting": s.weighting,
                  "exp_window_tau_s": np.nan if s.exp_window_tau_s is None
                  else float(s.exp_window_tau_s), "n_runs": len(ident.runs),
                  "selection": d.selection})
    write_diagram(g, d, "the pooled FRF of all runs")
    if d.selection == "manual":
        write_picks(g, d)
    # the rest of the model the synthesis is made of (`layout.SYNTHESIS_MODEL`)
    dm = g["diagram"]["modes"]
    _put(dm, "modal_pole_rad_s", d.modal_pole_rad_s)
    _put(dm, "background_pole_rad_s", d.background_pole_rad_s)
    _put(dm, "background_residues", d.background_residues)
    mg = g.create_group("modes")
    set_attrs(mg, {"paired_over": "runs: each run re-estimates the pooled FRF's model "
                                  "(identification.identify_test); a mode is the pooled "
                                  "estimate, its std the larger of the runs' scatter and "
                                  "the pooled estimate's own"})
    ms = ident.modes
    write_mode_statistics(mg, ms)
    _put(mg, "shapes", np.array([m.shape for m in ms], complex).reshape(len(ms), -1).T)
    rg = g.create_group("runs")
    for run, idf in zip(run_numbers, ident.runs):
        _modes_datasets(rg.create_group(f"run_{int(run):02d}"), idf)


def write_picks(g, d) -> None:
    """The user's pick of an `Identification` (`identification.manual`): ``@pick_hz`` and
    the group ``picks`` (pick ``r`` is mode ``r`` of ``diagram/modes``)."""
    from ...identification.polymax import pole_to_modal
    set_attrs(g, {"pick_hz": np.asarray(d.pick_hz, float)})
    pg = g.create_group("picks")
    set_attrs(pg, {"rule": "each pick took the diagram pole of a stable column nearest to "
                           "it (identification.manual); the picks replace the automatic "
                           "selection, refined by maximum likelihood"})
    f0, z0 = pole_to_modal(d.pick_pole_rad_s)
    _put(pg, "frequency_hz", d.pick_hz)
    _put(pg, "pole_index", d.pick_pole_index)
    _put(pg, "pole_frequency_hz", f0)
    _put(pg, "pole_damping_ratio", z0)
    _put(pg, "refined", np.asarray(d.pick_refined, bool))


def _run_attrs(g, run) -> None:
    set_attrs(g, {"run": int(run.run), "n_hits": int(len(run.hits)),
                  "n_accepted": int(np.sum(run.accepted))})


def _put_estimate(g, est, store: str) -> None:
    """An `FRFEstimate`'s H1, H2 (`_write_h2`), coherence and spectral densities in ``g``
    (the average's and each run's ``frf`` group)."""
    _put(g, "H1", est.H1)
    _write_h2(g, est, store)
    _put(g, "coherence", est.coherence)
    _put(g, "Gff", est.Gff)
    _put(g, "Gyy", est.Gyy)
    _put(g, "Gfy", est.Gfy)


def _write_h2(g, est, store: str) -> None:
    """H2, or, in a reduced file, the note that it is left out because the stored spectra
    give it back bit for bit (``Gyy / conj(Gfy)``, `estimate_from_spectra`): checked here,
    so a file never relies on a recomputation that would differ."""
    if store != "full" and _h2_derivable(est):
        put_attr(g, DERIVED_H2_ATTR, DERIVED_H2_TEXT)
        return
    _put(g, "H2", est.H2)


def _h2_derivable(est) -> bool:
    from ...frf.estimators import estimate_from_spectra
    again = estimate_from_spectra(est.frequency_hz, est.Gff, est.Gyy, est.Gfy,
                                  est.n_averages).H2
    want = np.asarray(est.H2)
    return again.dtype == want.dtype and again.shape == want.shape and \
        again.tobytes() == want.tobytes()


#: byte shuffle before gzip for the time records (`codec.dataset`: off for the force)
FORCE_SHUFFLE, RESPONSE_SHUFFLE = False, True


#: records above this size are not compressed ahead (`precompress_run`): the compressor
#: keeps their chunks (about 0.7 of the records) until the write, memory
#: `limits.estimate_test_job` does not count; a test3 run's response records are 5 MB
PRECOMPRESS_MAX_BYTES = 64 << 20


def precompress_run(compressor, force_n, response_ms2) -> None:
    """Start building the chunks a full file stores for one run's records, with the
    settings `_write_run` writes them with (`chunks.RecordCompressor`; `hammerlab run`
    calls it with each run's read-only records as they are made)."""
    above, level, kinds = STORE_COMPRESSION["full"]
    for data, shuffle in ((force_n, FORCE_SHUFFLE), (response_ms2, RESPONSE_SHUFFLE)):
        data = np.asarray(data)
        if compresses(data, above, level, kinds) and data.nbytes <= PRECOMPRESS_MAX_BYTES:
            compressor.submit(data, level, shuffle)


def _write_run(g, run, result: TestResult, dof_ids, store: str = "full") -> None:
    time_records = store == "full"
    spec = result.spec
    fs = float(result.sample_rate_hz)
    ref = spec.excitation.dof_id
    _run_attrs(g, run)
    t = g.create_group("time")
    set_attrs(t, {"sample_rate_hz": fs, "pretrigger_s": float(spec.acquisition.pretrigger_s),
                  "trigger_level_n": float(spec.acquisition.trigger_level_n)})
    n = run.force_n.shape[-1]
    if time_records:
        _put(t, "time_s", np.arange(n) / fs)
        _put(t, "force", run.force_n,
             shuffle=FORCE_SHUFFLE,
             channel=ref, transducer=result.hammer.name,
             sensitivity_v_per_n=float(result.force_v_per_n))
        _put(t, "response", run.response_ms2,
             shuffle=RESPONSE_SHUFFLE, channels=dof_ids, transducer=result.sensor.model,
             sensitivity_v_per_ms2=float(result.response_v_per_ms2))
    _put(t, "accepted", np.asarray(run.accepted, bool))
    _put(t, "reject_reason", strings(h.reason for h in run.hits))
    est = run.frf
    fg = g.create_group("frf")
    set_attrs(fg, {"estimator": "hammerlab.frf.estimators.h1_h2", "recipe": H1_RECIPE,
                   "n_averages": int(est.n_averages),
                   "bandwidth_hz": float(spec.acquisition.bandwidth_hz),
                   "reference": ref, "channels": dof_ids})
    avg = g.parent.parent.get("average")
    if store != "full" and avg is not None and \
            np.array_equal(avg["frequency_hz"][()], est.frequency_hz):
        fg["frequency_hz"] = avg["frequency_hz"]    # a hard link: the same lines, stored once
    else:
        _put(fg, "frequency_hz", est.frequency_hz)
    _put_estimate(fg, est, store)
    if time_records:
        _put(fg, "window_force", run.window_force)
        _put(fg, "window_response", run.window_response)
    _write_run_tables(g, run, dof_ids)


def _write_run_tables(g, run, dof_ids) -> None:
    peak_fields = dataclasses.fields(Peak)
    rows = []
    for c, peaks in enumerate(run.peaks):
        for p in peaks:
            rows.append({"channel_index": c, "channel": dof_ids[c], **dataclasses.asdict(p)})
    kinds = {"channel_index": "int", "channel": "str"}
    kinds.update({f.name: ("int" if f.type in ("int", int) else "float") for f in peak_fields})
    _table(g, "peaks", rows,
           columns=["channel_index", "channel"] + [f.name for f in peak_fields],
           kinds=kinds, units={"magnitude": "(m/s^2)/N", "line_index": "1"})
    _table(g, "hits", [h.as_dict() for h in run.hits],
           units={"trigger_shift_samples": "1"})


def write_driving_points(g, driving) -> None:
    """The driving-point checks (`frf.checks.DrivingPoint`, of a test or a survey) as two
    tables in ``g``: per driving point its verdicts, per resonance its figures
    (docs/hdf5-layout.md); a survey without a driving point has empty tables."""
    drv, res = [], []
    for dp in driving:
        drv.append({"dof": dp.dof, "ok": dp.ok, "imag_one_sign": dp.imag_one_sign,
                    "residues_one_sign": dp.residues_one_sign,
                    "antiresonances_ok": dp.antiresonances_ok,
                    "phase_fraction": dp.phase_fraction})
        for rc in dp.resonances:
            res.append({"dof": dp.dof, "mode": rc.mode, "frequency_hz": rc.frequency_hz,
                        "imag_accelerance": rc.imag_accelerance,
                        "imag_residue": rc.imag_residue, "peaks": rc.peaks,
                        "antiresonance_hz": rc.antiresonance_hz,
                        "antiresonance_depth_db": rc.antiresonance_depth_db,
                        "antiresonance_ok": rc.antiresonance_ok})
    drv_kinds = {"dof": "str", "ok": "bool", "imag_one_sign": "bool",
                 "residues_one_sign": "bool", "antiresonances_ok": "bool",
                 "phase_fraction": "float"}
    _table(g, "driving_points", drv, kinds=drv_kinds,
           units={"phase_fraction": "1"})
    res_kinds = {"dof": "str", "mode": "int", "frequency_hz": "float",
                 "imag_accelerance": "float", "imag_residue": "float", "peaks": "bool",
                 "antiresonance_hz": "float", "antiresonance_depth_db": "float",
                 "antiresonance_ok": "bool"}
    _table(g, "driving_point_resonances", res, kinds=res_kinds,
           units={"mode": "1", "imag_accelerance": "(m/s^2)/N", "imag_residue": "m/(N s)"})
