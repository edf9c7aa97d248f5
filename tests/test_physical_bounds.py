"""Physical bounds checked where the values sit, before anything is simulated or solved.

Each refusal is asserted by the full key path it names, the value it echoes and the unit
of its bound (docs/limits.md, "Plausibility bounds"). Most tests call the config readers
in process; a few run the real CLI to see one line, exit 2 and nothing simulated.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from hammerlab.bearing.config import load_bearing
from hammerlab.campaigns.spec import load_campaign
from hammerlab.comparison.table import load_table
from hammerlab.configio import shipped
from hammerlab.errors import InputError
from hammerlab.structure.config import load_stage
from hammerlab.virtual_test.config import load_test

REPO = Path(__file__).resolve().parents[1]
SHIPPED = shipped("stage", "stage").parent
TEST3 = SHIPPED / "tests" / "test3.yaml"
BEARINGS = SHIPPED / "bearings"


def refused(call, *args, **kw) -> InputError:
    with pytest.raises(InputError) as exc:
        call(*args, **kw)
    return exc.value


def write(tmp_path: Path, name: str, data) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def variant_of_test3(tmp_path: Path, body: dict) -> Path:
    """A test file extending the shipped test3 with ``body`` over it."""
    return write(tmp_path, "t.yaml", {"extends": str(TEST3), **body})


def bearing_variant(tmp_path: Path, name: str, change) -> Path:
    data = yaml.safe_load((BEARINGS / f"{name}.yaml").read_text())
    change(data)
    return write(tmp_path, f"{name}.yaml", data)


# ----------------------------------------------------------------------- acquisition
@pytest.mark.parametrize("key", ["force_range", "response_range"])
def test_an_input_range_above_1_kV_is_refused(key):
    e = refused(load_test, "test3", {f"acquisition.{key}": "2000 V"})
    assert e.key == f"acquisition.{key}"
    assert "(got '2000 V')" in str(e) and "at most 1000 V" in e.message


def test_a_range_of_1e20_V_is_one_error_not_a_traceback():
    e = refused(load_test, "test3", {"acquisition.force_range": "1e20 V"})
    assert e.key == "acquisition.force_range" and "at most 1000 V" in e.message


def test_a_range_below_1_uV_is_refused():
    e = refused(load_test, "test3", {"acquisition.force_range": "1e-9 V"})
    assert e.key == "acquisition.force_range"
    assert "at least 1e-06 V" in e.message and "(got '1e-9 V')" in str(e)


def test_a_force_range_below_the_nominal_hit_is_refused_with_the_peak_it_must_hold():
    # 150 N x 10 mV/lbf (2.248 mV/N) = 0.337 V
    e = refused(load_test, "test3", {"acquisition.force_range": "0.2 V"})
    assert e.key == "acquisition.force_range" and "(got '0.2 V')" in str(e)
    assert "0.337 V" in e.message and "150 N" in e.message and "2.248 mV/N" in e.message
    spec = load_test("test3", {"acquisition.force_range": "0.5 V"})   # holds the hit
    assert spec.acquisition.force_range_v == pytest.approx(0.5)


def test_a_response_range_within_the_noise_floor_is_refused():
    # 5 x 0.003 m/s^2 rms x 5 mV/(m/s^2) (CA-YD-117 at 0.1 mV/pC) = 75 uV
    e = refused(load_test, "test3", {"acquisition.response_range": "50 uV"})
    assert e.key == "acquisition.response_range" and "(got '50 uV')" in str(e)
    assert "7.5e-05 V" in e.message and "0.003 m/s^2" in e.message
    assert load_test("test3", {"acquisition.response_range": "1 V"}).acquisition \
        .response_range_v == pytest.approx(1.0)


def test_a_response_range_every_hit_fills_is_refused_by_the_ranging_hits():
    # above the noise floor, but test3's response reaches ~16 mV even 3 sigma low
    from hammerlab.virtual_test.chain import build_chain, measure, test_stream
    spec = load_test("test3", {"acquisition.response_range": "0.1 mV"})
    chain = build_chain(spec)
    with pytest.raises(InputError) as exc:
        measure(chain, test_stream(spec), 1)
    e = exc.value
    assert e.key == "acquisition.response_range" and str(e).endswith("(got '0.1 mV')")
    assert "every hit would overload" in e.message and " V; autorange" in e.message
    ok = load_test("test3", {"acquisition.response_range": "0.5 V"})   # holds the hits
    ranges, _ = measure(build_chain(ok), test_stream(ok), 1)
    assert ranges[1] == pytest.approx(0.5)


def test_a_double_hit_threshold_of_zero_is_refused():
    e = refused(load_test, "test3", {"processing.double_hit_threshold": 0})
    assert e.key == "processing.double_hit_threshold" and str(e).endswith("(got 0)")
    assert "double hit" in e.message and "0.01 N rms" in e.message and "150 N" in e.message
    # above 5 x 0.01 N / 150 N = 3.3e-4 it is a (strict) threshold the test accepts
    assert load_test("test3", {"processing.double_hit_threshold": 0.01}) \
        .processing.double_hit_threshold == 0.01



# A check between two values from different files names the one written last: the value
# the user just changed, not the shipped one it now disagrees with.
def test_a_force_noise_set_on_the_command_line_is_named_not_the_shipped_threshold():
    # 5 x 5 N rms / 150 N = 0.167 > the shipped 0.075 of common.yaml
    e = refused(load_test, "test3", {"noise.force": "5 N"})
    assert e.key == "noise.force" and e.file == "command line" and str(e).endswith("(got '5 N')")
    assert "processing.double_hit_threshold (0.075, shipped common.yaml)" in e.message
    assert "must exceed 0.167" in e.message


def test_a_force_noise_swept_by_a_campaign_is_named_by_its_grid_key(tmp_path):
    path = campaign(tmp_path, [{"name": "a", "tests": ["test3"], "set": {
        "acquisition.runs": 1, "acquisition.hits_per_run": 1}, "sweep": {"grid": {
            "noise.force": ["0.01 N", "5 N"]}}}])
    e = refused(load_campaign, path)
    assert e.file == str(path) and e.key == "studies[0].sweep.grid.noise.force"
    assert str(e).endswith("(got '5 N')")
    assert "with it, processing.double_hit_threshold (0.075, shipped common.yaml) must " \
           "exceed 0.167" in str(e)              # the cause first, before any cut line


def test_of_two_values_in_one_derived_file_the_checked_one_is_named(tmp_path):
    # both written by the test file itself: the threshold, whose rule it is, is named
    path = variant_of_test3(tmp_path, {"noise": {"force": "5 N", "response": "0.003 m/s^2"},
                                       "processing": {"double_hit_threshold": 0.1}})
    e = refused(load_test, path)
    assert e.file == str(path) and e.key == "processing.double_hit_threshold"
    assert "5 x 5 N rms force noise / 150 N nominal force" in e.message


def test_a_hammer_sensitivity_raised_over_a_fixed_force_range_is_named(tmp_path):
    # the test file fixes a 0.5 V range, holding 150 N x 2.248 mV/N = 0.34 V; a command
    # line sensitivity of 10 mV/N makes the peak 1.5 V: the sensitivity is the change
    path = variant_of_test3(tmp_path, {"acquisition": {"force_range": "0.5 V"}})
    e = refused(load_test, path, {"hammer.sensitivity": "10 mV/N"})
    assert e.key == "hammer.sensitivity" and e.file == "command line"
    assert f"acquisition.force_range ('0.5 V', {os.path.relpath(path)}" in e.message or \
        f"acquisition.force_range ('0.5 V', {path}" in e.message
    assert "is below the nominal hit's peak 1.5 V" in e.message

# ----------------------------------------------------------------- the right key named
def test_a_stage_override_is_named_by_its_full_key_path(tmp_path):
    path = variant_of_test3(tmp_path, {"stage_overrides": {"bearings": {
        "coarse_vertical": {"damping_ratio": 5}}}})
    spec = load_test(path)
    e = refused(load_stage, spec.stage_path, overrides=spec.stage_overrides)
    assert e.file == str(path)
    assert e.key == "stage_overrides.bearings.coarse_vertical.damping_ratio"
    assert str(e).endswith("(got 5)")


def test_a_stage_error_of_the_stage_file_keeps_its_own_key(tmp_path):
    # the override touches the bearings too, but the bad value is the stage file's
    stage = yaml.safe_load((SHIPPED / "stage.yaml").read_text())
    stage["bearings"]["coarse_horizontal"]["damping_ratio"] = 5
    stage_path = write(tmp_path, "stage.yaml", stage)
    path = variant_of_test3(tmp_path, {"stage": str(stage_path), "stage_overrides": {
        "bearings": {"coarse_vertical": {"damping_ratio": 0.02}}}})
    spec = load_test(path)
    e = refused(load_stage, spec.stage_path, overrides=spec.stage_overrides)
    assert e.file == str(stage_path)
    assert e.key == "bearings.coarse_horizontal.damping_ratio" and str(e).endswith("(got 5)")


def test_a_section_a_base_file_wrote_as_a_list_is_named_there(tmp_path):
    cfg = tmp_path / "configs"
    shutil.copytree(SHIPPED, cfg)
    common = cfg / "tests" / "common.yaml"
    data = yaml.safe_load(common.read_text())
    data["sensor"] = [1, 2]
    common.write_text(yaml.safe_dump(data))
    e = refused(load_test, cfg / "tests" / "test3.yaml")   # test3 writes sensor.model
    assert os.path.realpath(e.file) == os.path.realpath(common)
    assert e.key == "sensor" and str(e).endswith("(got [1, 2])")
    assert "mapping" in e.message


@pytest.mark.parametrize("test", ["test3", "test5"])
def test_a_section_renamed_in_a_base_file_is_named_there_not_as_a_missing_key(tmp_path,
                                                                              test):
    """common.yaml's ``sensor:`` renamed ``sensr:``: test3 (no sensor of its own) and
    test5 (only sensor.model) then miss sensor.amplifier_gain; the cause named is the
    unknown key in common.yaml, with the key it resembles."""
    cfg = tmp_path / "configs"
    shutil.copytree(SHIPPED, cfg)
    common = cfg / "tests" / "common.yaml"
    data = yaml.safe_load(common.read_text())
    data["sensr"] = data.pop("sensor")
    common.write_text(yaml.safe_dump(data))
    e = refused(load_test, cfg / "tests" / f"{test}.yaml")
    assert os.path.realpath(e.file) == os.path.realpath(common)
    assert e.key == "sensr" and "unknown key (did you mean sensor?)" in e.message



def test_the_top_level_keys_named_as_unknown_are_those_the_test_reader_reads(monkeypatch):
    """`TOP_KEYS` (which names a renamed section as unknown before its missing key) must
    be the top-level keys `_spec` reads: a key it reads but TOP_KEYS lacks would be called
    unknown in a file that is right."""
    from hammerlab import configio
    from hammerlab.virtual_test import config as test_config
    read: set = set()
    real_raw = configio.Section.raw

    def recording_raw(self, key, *args, **kw):
        if self.path == "" and self.file and self.file.endswith(".yaml") \
                and "/tests/" in self.file.replace(os.sep, "/"):
            read.add(key)
        return real_raw(self, key, *args, **kw)
    monkeypatch.setattr(configio.Section, "raw", recording_raw)
    for name in ["test1", "test3", "test7"]:
        load_test(name)
    load_test("test3", {"motors": "free"})      # the one top-level key no shipped test sets
    assert read, "the recording saw no key"
    assert read <= set(test_config.TOP_KEYS), read - set(test_config.TOP_KEYS)
    # and TOP_KEYS holds nothing the reader ignores (besides extends, taken by the loader)
    assert set(test_config.TOP_KEYS) - read == {"extends"}

def campaign(tmp_path: Path, studies: list) -> Path:
    return write(tmp_path, "c.yaml", {"name": "c", "studies": studies})


def test_an_unknown_bearing_in_a_campaign_grid_names_the_grid_key_and_the_known_ones(tmp_path):
    path = campaign(tmp_path, [{"name": "a", "tests": ["test3"], "set": {
        "acquisition.runs": 1, "acquisition.hits_per_run": 1}, "sweep": {"grid": {
            "stage.bearings.nosuch.stiffness": ["70 N/um", "80 N/um"]}}}])
    e = refused(load_campaign, path)
    assert e.file == str(path)
    assert e.key == "studies[0].sweep.grid.stage.bearings.nosuch.stiffness"
    assert "no bearing 'nosuch'" in e.message
    assert "air_foot, coarse_horizontal, coarse_vertical" in e.message


def test_two_studies_of_one_name_are_refused(tmp_path):
    study = {"name": "same", "tests": ["test3"], "set": {"acquisition.runs": 1}}
    path = campaign(tmp_path, [study, {**study, "set": {"acquisition.runs": 2}}])
    e = refused(load_campaign, path, validate=False)
    assert e.key == "studies[1].name" and str(e).endswith("(got 'same')")
    assert "studies[0]" in e.message


# ------------------------------------------------------------------------- bearings
def test_a_pocket_depth_of_1e300_um_is_refused(tmp_path):
    path = bearing_variant(tmp_path, "coarse_vertical",
                           lambda d: d["geometry"].update(pocket_depth="1e300 um"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.pocket_depth" and "(got '1e300 um')" in str(e)
    assert "at most 0.01 m" in e.message


def test_a_pocket_deeper_than_it_is_wide_is_refused(tmp_path):
    path = bearing_variant(tmp_path, "coarse_vertical",
                           lambda d: d["geometry"].update(pocket_depth="3 mm"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.pocket_depth" and "(got '3 mm')" in str(e)
    assert "wide (2 mm)" in e.message


def test_a_chamber_depth_is_bounded_like_a_pocket(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["geometry"]["chamber"].update(depth="1 m"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.chamber.depth" and "at most 0.01 m" in e.message


def test_a_vacuum_larger_than_the_bearing_is_refused(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["load"]["preload"].update(vacuum_radius="150 mm"))
    e = refused(load_bearing, path)
    assert e.key == "load.preload.vacuum_radius" and "(got '150 mm')" in str(e)
    assert "inner_radius (80 mm)" in e.message


def test_a_vacuum_area_larger_than_the_bearing_is_refused(tmp_path):
    def change(d):
        pre = d["load"]["preload"]
        del pre["vacuum_radius"]
        pre["vacuum_area"] = "0.1 m^2"
    e = refused(load_bearing, bearing_variant(tmp_path, "air_foot", change))
    assert e.key == "load.preload.vacuum_area" and "mm^2" in e.message
    assert "(got '0.1 m^2')" in str(e)


def test_a_pocket_outside_its_pad_names_its_feed(tmp_path):
    path = bearing_variant(tmp_path, "coarse_vertical",
                           lambda d: d["geometry"]["feeds"][2].update(x="39.5 mm"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.feeds[2]" and "80 x 50 mm pad" in e.message


def test_overlapping_pockets_name_the_later_feed(tmp_path):
    path = bearing_variant(tmp_path, "coarse_vertical",
                           lambda d: d["geometry"]["feeds"][1].update(x="-19 mm"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.feeds[1]" and "feeds[0]" in e.message


def test_chambers_outside_the_land_name_the_feed_radius(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["geometry"].update(feed_radius="116.5 mm"))
    e = refused(load_bearing, path)
    assert e.key == "geometry.feed_radius" and "(got '116.5 mm')" in str(e)
    assert "80 .. 117 mm" in e.message


def test_overlapping_chambers_name_their_tangential_length(tmp_path):
    path = bearing_variant(tmp_path, "air_foot", lambda d: d["geometry"]["chamber"].update(
        tangential_length="60 mm"))   # 12 feeds at 98.5 mm are 51.6 mm apart
    e = refused(load_bearing, path)
    assert e.key == "geometry.chamber.tangential_length" and "51.6 mm apart" in e.message
    assert str(e).endswith("(got '60 mm')")


def test_a_coarse_grid_names_the_grid_key_that_is_too_coarse(tmp_path):
    path = bearing_variant(tmp_path, "coarse_vertical",
                           lambda d: d["grid"].update(cells_y=20))
    e = refused(load_bearing, path)
    assert e.key == "grid.cells_y" and str(e).endswith("(got 20)")
    assert "too coarse" in e.message and "mm" in e.message


def test_a_tilt_that_lifts_the_rim_past_the_gap_is_refused(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["analysis"].update(tilt="1 mrad"))
    e = refused(load_bearing, path)   # 1 mrad x 117 mm = 117 um > 2 um
    assert e.key == "analysis.tilt" and "117 um" in e.message and "2 um" in e.message


def test_a_tilt_step_above_the_tilt_is_refused(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["analysis"].update(tilt_step="20 urad"))
    e = refused(load_bearing, path)
    assert e.key == "analysis.tilt_step" and "10 urad" in e.message


def test_a_modal_table_frequency_of_1e30_Hz_is_refused(tmp_path):
    data = yaml.safe_load((SHIPPED / "modal_table.yaml").read_text())
    data["modes"][0]["experiment"] = "1e30 Hz"
    e = refused(load_table, write(tmp_path, "table.yaml", data))
    assert e.key == "modes[0].experiment" and "at most 1e+06 Hz" in e.message


# ---------------------------------------------- every unit-carrying key of the configs
sys.path.insert(0, str(REPO / "bench"))
from bounds_sweep import assign, dotted, leaves, reader, value_of  # noqa: E402

# the shipped files read quickly in process (bench/bounds_sweep.py reads them all)
_SWEPT = ["tests/common.yaml", "stage.yaml",
          *(f"bearings/{b.name}" for b in sorted(BEARINGS.glob("*.yaml")))]
_CASES = [(rel, path, n, unit) for rel in _SWEPT
          for path, _, n, unit in leaves(yaml.safe_load((SHIPPED / rel).read_text())) if unit]


@pytest.fixture(scope="module")
def config_copy(tmp_path_factory):
    root = tmp_path_factory.mktemp("bounds") / "configs"
    shutil.copytree(SHIPPED, root)
    return root


def test_the_sweep_finds_the_unit_carrying_keys():
    keys = {(rel, dotted(p)) for rel, p, _, _ in _CASES}
    assert ("tests/common.yaml", "acquisition.pretrigger") in keys
    assert ("bearings/coarse_vertical.yaml", "geometry.pocket_depth") in keys
    assert ("bearings/air_foot.yaml", "load.preload.vacuum_radius") in keys
    assert ("stage.yaml", "bodies[0].parts[0].size") in keys
    assert len(_CASES) > 150


@pytest.mark.parametrize("rel,path,n,unit", _CASES,
                         ids=[f"{c[0]}:{dotted(c[1])}" for c in _CASES])
def test_every_unit_carrying_key_refuses_1e30_of_its_unit_by_name(config_copy, rel, path,
                                                                   n, unit):
    file = config_copy / rel
    text = file.read_text()
    data = yaml.safe_load(text)
    assign(data, path, value_of("1e30", n, unit))
    file.write_text(yaml.safe_dump(data, sort_keys=False))
    try:
        e = refused(reader(rel, config_copy))
    finally:
        file.write_text(text)
    named = path[:-1] if isinstance(path[-1], int) else path
    assert e.key.endswith(dotted(named[-1:])), str(e)
    assert os.path.realpath(e.file) == os.path.realpath(file), str(e)
    assert "1e30" in str(e)


# ----------------------------------------------------------------- real CLI processes
def cli(*args, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "hammerlab", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=120)


@pytest.mark.parametrize("body,key,echo", [
    ({"acquisition": {"force_range": "2000 V"}}, "acquisition.force_range", "'2000 V'"),
    ({"processing": {"double_hit_threshold": 0}}, "processing.double_hit_threshold", "0"),
])
def test_run_refuses_an_impossible_acquisition_before_simulating(tmp_path, body, key, echo):
    path = variant_of_test3(tmp_path, body)
    out = tmp_path / "out"
    proc = cli("run", str(path), "--out", str(out), "--no-plots", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"{path}: {key}: " in lines[0] and lines[0].endswith(f"(got {echo})")
    assert proc.stdout == ""                       # no progress, no table: nothing ran
    assert not (out / "t").exists()


def test_bearing_refuses_a_vacuum_larger_than_the_bearing(tmp_path):
    path = bearing_variant(tmp_path, "air_foot",
                           lambda d: d["load"]["preload"].update(vacuum_radius="150 mm"))
    proc = cli("bearing", str(path), cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{path}: load.preload.vacuum_radius: " in lines[0]
    assert "80 mm" in lines[0] and lines[0].endswith("(got '150 mm')")
    assert proc.stdout == ""


def test_a_large_survey_names_the_key_that_makes_it_large():
    from hammerlab.survey.config import load_survey
    e = refused(load_survey, "survey", {"acquisition.runs": 100000})
    assert e.key == "acquisition.runs" and str(e).endswith("(got 100000)")
    assert "GiB" in e.message


def test_an_implausible_uniform_draw_is_blamed_on_the_end_that_made_it(tmp_path):
    path = campaign(tmp_path, [{"name": "a", "tests": ["test3"], "sweep": {"random": {
        "draws": 2, "seed": 1, "parameters": {
            "acquisition.pretrigger": {"distribution": "uniform", "low": "1 ms",
                                       "high": "1e9 ms"}}}}}])
    e = refused(load_campaign, path)
    assert e.key == "studies[0].sweep.random.parameters.acquisition.pretrigger.high"
    assert "at most 3600 s" in e.message
