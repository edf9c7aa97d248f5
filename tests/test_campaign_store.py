"""Campaign storage modes: ``store: full | frf | summary``.

The same case (same config and seed) written in each mode: the frf file is under 1 MB
for a whole test3 case (4 runs x 20 hits) and its FRFs, spectra and coherence read back
bit for bit equal to the full file's; the summary file has the same summary rows; the
checker, inspect, report and UFF export read every mode; a bad ``store:`` value is one
line naming file, key and value, exit code 2, from a real CLI process.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hammerlab.campaigns import load_campaign, run_campaign
from hammerlab.campaigns import runner, worker
from hammerlab.campaigns.case_index import INDEX_JSONL
from hammerlab.errors import InputError
from hammerlab.export.hdf5 import check_file, describe, read_result, write_result
from hammerlab.export.uff import uff_records
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

FRF_KEYS = ("frequency_hz", "H1", "H2", "coherence", "Gff", "Gyy", "Gfy")
MB = 1_000_000

CAMPAIGN = """
name: store_test
{store}
tests: [test3]
set: {{acquisition.runs: 1, acquisition.hits_per_run: 3}}
sweep:
  repeats: 2
"""


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """One whole test3 case (the paper's 4 runs x 20 hits, seed 7) in each store mode."""
    d = tmp_path_factory.mktemp("store")
    result = run_test(load_test("test3", {"seed": 7}))
    return {s: write_result(result, d / f"{s}.h5", store=s) for s in ("full", "frf",
                                                                      "summary")}


def _same(a, b) -> bool:
    """Tables equal value for value, NaN equal to NaN (repr shows every digit)."""
    return repr(a) == repr(b)


def _bits(a) -> bytes:
    a = np.asarray(a)
    return a.dtype.str.encode() + repr(a.shape).encode() + a.tobytes()


def test_frf_file_is_under_1_mb_and_its_frfs_are_bit_identical_to_the_full_file(files):
    sizes = {s: p.stat().st_size for s, p in files.items()}
    assert sizes["frf"] < 1 * MB < sizes["full"]
    assert sizes["summary"] < sizes["frf"] / 5
    full, frf = read_result(files["full"]), read_result(files["frf"])
    assert (full.store, frf.store) == ("full", "frf")
    assert len(frf.runs) == len(full.runs) == 4
    for a, b in zip(full.runs, frf.runs):
        for k in FRF_KEYS:
            assert _bits(getattr(b.frf, k)) == _bits(getattr(a.frf, k)), (a.run, k)
        assert b.frf.n_averages == a.frf.n_averages
        assert _bits(b.accepted) == _bits(a.accepted) and _same(b.hits, a.hits)
        assert _same(b.peaks, a.peaks)
        assert b.force_n is None and b.response_ms2 is None and b.time_s is None
        assert a.force_n is not None
    assert set(frf.average) == set(full.average)
    for k in full.average:
        assert _bits(frf.average[k]) == _bits(full.average[k]), k
    assert _same(frf.summary, full.summary) and _same(frf.comparison, full.comparison)
    for k in ("frequency_hz", "damping_ratio", "shapes"):
        assert _bits(frf.identification.modes[k]) == _bits(full.identification.modes[k])
    np.testing.assert_array_equal(frf.model["K"], full.model["K"])


def test_frf_file_holds_no_time_records_and_says_its_mode(files):
    with h5py.File(files["frf"]) as f:
        assert f.attrs["store"] == "frf"
        run = f["sections/test3/runs/run_01"]
        assert "time/force" not in run and "time/response" not in run
        assert "frf/H1" in run and "frf/coherence" in run and "hits" in run
    with h5py.File(files["full"]) as f:
        assert f.attrs["store"] == "full"
        assert "time/force" in f["sections/test3/runs/run_01"]


def test_summary_file_has_the_same_summary_rows_and_no_frfs(files):
    full, summ = read_result(files["full"]), read_result(files["summary"])
    assert summ.store == "summary"
    assert _same(summ.summary, full.summary)
    assert _same(summ.comparison, full.comparison)
    assert summ.summary, "test3 picks modes"
    assert summ.average == {} and summ.identification is None
    assert _same([r.peaks for r in summ.runs], [r.peaks for r in full.runs])
    assert _same([r.hits for r in summ.runs], [r.hits for r in full.runs])
    assert all(r.frf is None for r in summ.runs)
    assert [_bits(r.accepted) for r in summ.runs] == [_bits(r.accepted) for r in full.runs]


def test_every_mode_passes_the_checker_inspect_and_uff(files):
    for store, p in files.items():
        check_file(p)
        text = "\n".join(describe(p))
        assert "runs         4 (accepted/hits:" in text
        assert ("store " + store in text) == (store != "full")
    n58 = {s: sum(b.lstrip().startswith(b"-1\n    58") for b in
                  uff_records(p, written=None)) for s, p in files.items()}
    assert n58["frf"] == n58["full"] > 0 and n58["summary"] == 0


def test_report_draws_what_each_mode_keeps(files, tmp_path):
    names = {}
    for store, p in files.items():
        res = _cli("report", p, "--out", tmp_path / store)
        assert res.returncode == 0, res.stderr
        names[store] = sorted(Path(x).name for x in res.stdout.split())
    assert "force_hits.png" in names["full"] and "force_hits.png" not in names["frf"]
    assert "frf_ch01.png" in names["frf"] and "stabilization.png" in names["frf"]
    assert names["summary"] == ["hits.png", "index.html"]
    assert "store summary" in (tmp_path / "summary" / "index.html").read_text()


def test_checker_refuses_a_reduced_file_that_lacks_what_its_mode_keeps(files, tmp_path):
    p = tmp_path / "cut.h5"
    p.write_bytes(files["frf"].read_bytes())
    with h5py.File(p, "r+") as f:
        del f["sections/test3/runs/run_02/frf/Gyy"]
    with pytest.raises(InputError) as e:
        check_file(p, verify_content=False)
    assert e.value.key.endswith("run_02/frf/Gyy")
    q = tmp_path / "bad_mode.h5"
    q.write_bytes(files["summary"].read_bytes())
    with h5py.File(q, "r+") as f:
        f.attrs["store"] = "everything"
    with pytest.raises(InputError) as e:
        check_file(q, verify_content=False)
    assert e.value.key == "/@store" and e.value.value == "everything"


def test_bad_store_value_exits_2_with_one_line_naming_file_key_value(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(CAMPAIGN.format(store="store: compressed"))
    res = _cli("campaign", f, "--out", tmp_path / "out", "--workers", "1")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert str(f) in lines[0] and "store" in lines[0] and "compressed" in lines[0]
    assert "full" in lines[0] and "frf" in lines[0] and "summary" in lines[0]
    assert not (tmp_path / "out" / "cases").exists()


def test_campaign_default_is_frf_and_summary_keeps_the_same_index(tmp_path):
    default = load_campaign(_write(tmp_path, "d.yaml", ""))
    summ = load_campaign(_write(tmp_path, "s.yaml", "store: summary"))
    assert default.store == "frf" and summ.store == "summary"
    assert [c.case_id for c in default.cases] == [c.case_id for c in summ.cases]
    run_campaign(default, tmp_path / "frf", workers=1)
    run_campaign(summ, tmp_path / "summary", workers=1)
    assert (tmp_path / "frf" / "index.csv").read_text() == \
        (tmp_path / "summary" / "index.csv").read_text()
    for c in default.cases:
        with h5py.File(tmp_path / "frf" / "cases" / f"{c.case_id}.h5") as f:
            assert f.attrs["store"] == "frf"
        with h5py.File(tmp_path / "summary" / "cases" / f"{c.case_id}.h5") as f:
            assert f.attrs["store"] == "summary"
    plan = json.loads((tmp_path / "summary" / "campaign.json").read_text())
    assert plan["store"] == "summary"
    # the folder report reads reduced files too
    res = _cli("report", tmp_path / "summary")
    assert res.returncode == 0, res.stderr


def test_resume_reruns_cases_stored_with_less_than_asked(tmp_path):
    summ = load_campaign(_write(tmp_path, "s.yaml", "store: summary"))
    out = tmp_path / "c"
    run_campaign(summ, out, workers=1)
    assert runner.complete_ids(out, "summary") == {c.case_id for c in summ.cases}
    assert runner.complete_ids(out, "frf") == set()
    full = load_campaign(_write(tmp_path, "f.yaml", "store: full"))
    res = run_campaign(full, out, workers=1, resume=True)
    assert (res.skipped, res.done) == (0, len(full.cases))
    assert runner.complete_ids(out, "frf") == {c.case_id for c in full.cases}
    again = run_campaign(load_campaign(_write(tmp_path, "d.yaml", "")), out, workers=1,
                         resume=True)
    assert again.skipped == len(full.cases) and again.done == 0    # full keeps all of frf
    recs = [json.loads(x) for x in (out / INDEX_JSONL).read_text().splitlines()]
    assert [r["store"] for r in recs] == ["summary"] * 2 + ["full"] * 2


def test_free_space_estimate_follows_the_mode():
    assert runner.CASE_BYTES["frf"] < runner.CASE_BYTES["full"] / 5
    assert runner.CASE_BYTES["summary"] < runner.CASE_BYTES["frf"]
    assert runner.CASE_BYTES["frf"] >= MB           # above the measured ~0.95 MB


def test_cached_chain_gives_the_same_case_as_a_fresh_build(tmp_path):
    """A worker builds a chain once per distinct stage config; a case run on a chain
    cached by an earlier case (other seed) equals the case run on a fresh build."""
    def case(seed, out):
        p = {"case_id": f"s{seed}", "test": "test3", "store": "frf",
             "overrides": {"acquisition.runs": 1, "acquisition.hits_per_run": 3,
                           "seed": seed}}
        res = worker.run_case(p, str(out))
        assert res["status"] == "done", res["error"]
        return res, read_result(worker.case_path(out, f"s{seed}"))

    worker._CHAINS.clear()
    fresh, fresh_file = case(2, tmp_path / "a")
    assert len(worker._CHAINS) == 1
    worker._CHAINS.clear()
    case(1, tmp_path / "b")
    cached, cached_file = case(2, tmp_path / "b")
    assert len(worker._CHAINS) == 1                  # the second case reused the first's
    assert cached["modes"] == fresh["modes"]
    assert _same(cached_file.summary, fresh_file.summary)
    for k in FRF_KEYS:
        assert _bits(getattr(cached_file.runs[0].frf, k)) == \
            _bits(getattr(fresh_file.runs[0].frf, k))


def _write(tmp_path, name, store) -> Path:
    p = tmp_path / name
    p.write_text(CAMPAIGN.format(store=store))
    return p


def test_incremental_index_table_equals_the_full_rewrite(tmp_path):
    """The runner formats each row once (`IndexTable`); its text must be `csv_text`'s."""
    from hammerlab.campaigns.case_index import IndexTable, csv_text
    from hammerlab.comparison.table import load_table
    camp = load_campaign(_write(tmp_path, "d.yaml", ""))
    table = load_table(camp.table_path or None)
    a, b = camp.cases[0].case_id, camp.cases[1].case_id
    recs = {b: {"case_id": b, "status": "failed", "error": "ValueError: x", "modes": {}}}
    t = IndexTable(camp.cases, recs, camp.swept, table)
    assert t.text() == csv_text(camp.cases, recs, camp.swept, table)
    for rec in ({"case_id": a, "status": "done", "error": "",
                 "modes": {"2": {"hz_mean": 86.123456789, "hz_std": None,
                                 "damping_ratio_mean": 0.01, "damping_ratio_std": 0.5}}},
                {"case_id": b, "status": "done", "error": "", "modes": {}}):
        t.update(rec)
        recs[rec["case_id"]] = rec
        assert t.text() == csv_text(camp.cases, recs, camp.swept, table)
    assert "86.123456789" in t.text() and "pending" not in t.text()


def test_a_campaign_case_draws_nothing(tmp_path):
    """A worker's case runs the test and writes its file: no plotting library is even
    imported (a plot per case would cost more than the case), no image is written."""
    code = ("import sys\n"
            "from hammerlab.campaigns.worker import run_case\n"
            "r = run_case({'case_id': 'x', 'test': 'test3', 'store': 'frf', 'overrides': "
            "{'acquisition.runs': 1, 'acquisition.hits_per_run': 2}}, sys.argv[1])\n"
            "assert r['status'] == 'done', r\n"
            "print(sorted(m for m in sys.modules if m.startswith('matplotlib')))\n")
    res = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["x.h5"]


def test_small_datasets_of_reduced_files_are_compact_and_a_flipped_byte_is_caught(files,
                                                                                  tmp_path):
    """Reduced files (1.10 format, checksummed object headers) keep their small datasets
    in the object header (no chunk, no fletcher32); a full file keeps fletcher32 on every
    numeric dataset. A byte flipped in a compact dataset's values fails the check."""
    name = "sections/test3/identification/modes/frequency_hz"
    with h5py.File(files["frf"], "r") as f:
        layouts = []
        f.visititems(lambda n, o: layouts.append(o.id.get_create_plist().get_layout())
                     if isinstance(o, h5py.Dataset) else None)
        values = f[name][()]
        assert f[name].id.get_create_plist().get_layout() == h5py.h5d.COMPACT
    assert layouts.count(h5py.h5d.COMPACT) >= 50
    with h5py.File(files["full"], "r") as f:
        assert f[name].id.get_create_plist().get_layout() == h5py.h5d.CHUNKED
        assert f[name].fletcher32
    raw = bytearray(files["frf"].read_bytes())
    # (the pooled model's mode frequencies are also the diagram's: the first copy is
    # flipped, and either is a compact, checksummed dataset)
    at = raw.find(values.tobytes())
    assert at > 0
    raw[at + 5] ^= 0x01
    bad = tmp_path / "flipped.h5"
    bad.write_bytes(bytes(raw))
    with pytest.raises(InputError, match="corrupt|damaged"):
        check_file(bad)


def test_text_attributes_written_directly_read_back_as_h5py_writes_them(tmp_path):
    from hammerlab.export.hdf5.codec import put_attr
    with h5py.File(tmp_path / "a.h5", "w") as f:
        g = f.create_group("g")
        for k, v in [("unit", "Hz"), ("unit", "m/s^2"), ("qüantity", "ñandú, 10 µm"),
                     ("empty", "")]:
            put_attr(g, k, v)
        f.attrs["ref"] = "ñandú"
        assert dict(g.attrs) == {"unit": "m/s^2", "qüantity": "ñandú, 10 µm", "empty": ""}
        assert g.attrs.get_id("qüantity").get_type() == f.attrs.get_id("ref").get_type()
