"""The one config layer: shipped configs, the resolver, extends, provenance, strictness."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest
import re
import yaml

from hammerlab import configio, units
from hammerlab.configio import (Section, Tree, deep_merge, load_tree, load_yaml,
                                resolve_config, shipped, shipped_names)
from hammerlab.errors import InputError
from hammerlab.virtual_test.config import load_test

ROOT = Path(__file__).resolve().parents[1]


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def test_shipped_configs_are_package_data_and_match_the_repository():
    assert shipped_names("test") == [f"test{i}" for i in range(1, 8)]
    assert shipped("stage", "stage").read_bytes() == (ROOT / "configs" / "stage.yaml").read_bytes()
    assert "air_foot" in shipped_names("bearing")
    assert {"paper", "smoke"} <= set(shipped_names("campaign"))


def test_resolver_names_and_paths(tmp_path, monkeypatch):
    assert resolve_config("test3", "test") == shipped("test", "test3")
    assert resolve_config("stage.calibrated", "stage") == shipped("stage", "stage.calibrated")
    mine = write(tmp_path / "mine.yaml", "name: x\n")
    assert resolve_config("mine.yaml", "test", base_dir=tmp_path) == mine
    assert resolve_config("mine", "test", base_dir=tmp_path) == mine      # beside the writer
    monkeypatch.chdir(tmp_path)
    assert resolve_config("mine.yaml", "test") == mine                  # command line: cwd
    with pytest.raises(InputError, match="no test config of that name.*test1"):
        resolve_config("test99", "test", file="x.yaml", key="extends")
    with pytest.raises(InputError, match="file not found"):
        resolve_config("nowhere/x.yaml", "test")
    with pytest.raises(InputError, match="name or path"):
        resolve_config("", "test")
    with pytest.raises(InputError, match="folder"):
        resolve_config(str(tmp_path), "test")


def test_a_users_test_extends_a_shipped_one_by_name(tmp_path):
    t = write(tmp_path / "t.yaml", """\
        extends: test3
        name: mine
        stage: stage.calibrated
        acquisition: {runs: 2}
        """)
    spec = load_test(str(t))
    assert spec.name == "mine" and spec.acquisition.runs == 2
    assert spec.acquisition.hits_per_run == 20                       # from common.yaml
    assert spec.stage_path == shipped("stage", "stage.calibrated")
    assert spec.excitation.point == "y_slider_top"                   # from test3.yaml


def test_provenance_names_the_file_that_wrote_the_value(tmp_path):
    base = write(tmp_path / "base.yaml", """\
        stage: stage
        table: modal_table
        seed: 1
        processing: {prominence_db: -3}
        """)
    common = configio.plain(load_yaml(shipped("test", "common")))
    common.pop("stage"), common.pop("table"), common.pop("seed")
    common["processing"].pop("prominence_db")
    (tmp_path / "common2.yaml").write_text(yaml.safe_dump({**common, "extends": "base.yaml"}))
    t = write(tmp_path / "t.yaml", """\
        extends: common2.yaml
        excitation: {point: y_slider_top, direction: -Z}
        responses: [{point: y_stator_top, direction: +Z}]
        """)
    with pytest.raises(InputError) as e:
        load_test(str(t))
    assert e.value.file == str(base) and e.value.key == "processing.prominence_db"
    # an override from the command line is named as such
    with pytest.raises(InputError) as e:
        load_test("test3", {"acquisition.runs": 0})
    assert e.value.file == configio.COMMAND_LINE and e.value.key == "acquisition.runs"


def test_deep_merge_keeps_origins():
    a = Tree({"x": 1, "m": Tree({"p": 1, "q": 2}, {"p": "a", "q": "a"})}, {"x": "a", "m": "a"})
    b = Tree({"m": Tree({"q": 3}, {"q": "b"}), "y": 4}, {"m": "b", "y": "b"})
    c = deep_merge(a, b)
    assert c == {"x": 1, "m": {"p": 1, "q": 3}, "y": 4}
    assert c.source("x") == "a" and c.source("y") == "b"
    assert c["m"].source("p") == "a" and c["m"].source("q") == "b"
    assert a["m"]["q"] == 2                       # the base is not changed
    d = deep_merge(a, {"m": {"p": 9}}, "override.yaml")
    assert d["m"].source("p") == "override.yaml" and d["m"].source("q") == "a"


def test_strict_yaml_loading(tmp_path):
    dup = write(tmp_path / "dup.yaml", "a: 1\nb: 2\na: 3\n")
    with pytest.raises(InputError, match="line 3: key written twice") as e:
        load_yaml(dup)
    assert e.value.file == str(dup)
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: 1\ndeep: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InputError) as e:        # our own line, whatever the YAML library's limit
        load_yaml(deep)
    assert (e.value.file, e.value.key) == (str(deep), "deep")
    assert e.value.message == f"line 2: nested deeper than {configio.MAX_DEPTH} levels"
    ok = tmp_path / "ok.yaml"                   # exactly MAX_DEPTH levels are read
    ok.write_text("a: " + "[" * (configio.MAX_DEPTH - 1) + "1" + "]" * (configio.MAX_DEPTH - 1))
    assert load_yaml(ok)["a"] is not None
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(InputError, match="UTF-8|binary"):
        load_yaml(binary)
    with pytest.raises(InputError, match="mapping of keys at the top"):
        load_yaml(write(tmp_path / "list.yaml", "- 1\n- 2\n"))
    with pytest.raises(InputError, match="malformed YAML: line 2"):
        load_yaml(write(tmp_path / "bad.yaml", "a: [\n  b: :\n"))
    assert load_yaml(write(tmp_path / "units.yaml", 'size: "[1, 2, 3] mm"  # c\n')) == \
        {"size": "[1, 2, 3] mm"}


@pytest.mark.parametrize("text, line, key, write_as", [
    ("a: 1\nsize: [1, 2, 3] mm  # [paper]\n", 2, "size", 'size: "[1, 2, 3] mm"'),
    ("pads:\n  - name: p\n    at: [[1, 2, 3], [4, 5, 6]] mm\n", 3, "at",
     'at: "[[1, 2, 3], [4, 5, 6]] mm"'),
    ("gaps:\n  - [4, 6] um\n", 2, None, '- "[4, 6] um"'),
    ("dynamic: {frequencies: [1, 100] Hz, ratio: [1, 2]}\n", 1, "frequencies",
     'frequencies: "[1, 100] Hz"'),
    ("# size: [9, 9] mm (a comment is not read)\ninertia: [1, 2, 3] kg m^2\n", 2,
     "inertia", 'inertia: "[1, 2, 3] kg m^2"'),
])
def test_old_dialect_is_refused_saying_how_to_write_it(tmp_path, text, line, key, write_as):
    p = write(tmp_path / "old.yaml", text)
    with pytest.raises(yaml.YAMLError):          # it is not YAML: nothing else could read it
        yaml.safe_load(text)
    with pytest.raises(InputError) as e:
        load_yaml(p)
    assert (e.value.file, e.value.key) == (str(p), key)
    assert e.value.message.startswith(f"line {line}: ")
    assert e.value.message.endswith(f"write it as a string: {write_as}")
    assert len(e.value.one_line().splitlines()) == 1


def test_an_old_dialect_file_is_told_how_many_lines_to_convert(tmp_path):
    p = write(tmp_path / "old.yaml", 'a: "[1, 2] mm"\nb: [1, 2] mm\nc:\n  - [3] s\n'
                                     '# d: [4] s\ne: {f: [5, 6] Hz}\n')
    with pytest.raises(InputError) as e:
        load_yaml(p)
    assert e.value.key == "b"
    assert e.value.message == ('line 2: a list followed by a unit is not YAML; write it as a '
                               'string: b: "[1, 2] mm" (2 more lines like it)')


def test_a_long_old_dialect_value_is_shortened_but_keeps_its_unit(tmp_path):
    at = "[" + ", ".join(f"[{i}, {i + 1}, {i + 2}]" for i in range(30)) + "] mm"
    p = write(tmp_path / "old.yaml", f"at: {at}\n")
    with pytest.raises(InputError) as e:
        load_yaml(p)
    suggestion = e.value.message.split("write it as a string: ")[1]
    assert "more lines" not in suggestion
    assert suggestion.startswith('at: "[[0, 1, 2], ') and suggestion.endswith(', ...] mm"')
    assert len(suggestion) < len(at)


def test_old_dialect_from_the_command_line_is_one_line_and_exit_2(tmp_path):
    p = write(tmp_path / "mine.yaml", """\
        extends: test3
        hammer:
          double_hit_delay: [2, 8] ms
        """)
    r = subprocess.run([sys.executable, "-m", "hammerlab", "run", str(p), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert str(p) in lines[0] and "line 3" in lines[0]
    assert lines[0].endswith('write it as a string: double_hit_delay: "[2, 8] ms"')
    assert not (tmp_path / "out").exists()


def _quantities(node, path=""):
    """(key path, value) of every value in a parsed config that is written as a quantity:
    a text starting with a number or ``[``, or a ``{value, unit}`` mapping."""
    if isinstance(node, dict) and set(node) == {"value", "unit"}:
        yield path, node
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _quantities(v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _quantities(v, f"{path}[{i}]")
    elif isinstance(node, str) and re.match(r"\s*(?:[-+]?\.?\d|\[)", node):
        yield path, node


def _numbers_and_unit(value):
    """The numbers and the unit of a quantity, split without `hammerlab.units`."""
    if isinstance(value, dict):
        return value["value"], value["unit"]
    m = re.fullmatch(r"\s*(\[.*\]|[-+0-9.eE]+)\s*(.*?)\s*", value)
    return yaml.safe_load(m.group(1)), m.group(2)


SHIPPED = sorted((ROOT / "configs").glob("**/*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT / "configs")))
def test_every_shipped_config_is_plain_yaml_and_its_quantities_read(path):
    data = yaml.safe_load(path.read_text(encoding="utf-8"))   # plain YAML, no preprocessing
    assert isinstance(data, dict)
    assert load_yaml(path) == data                            # our reader sees the same
    dims = {tuple(float(x) for x in d): q for q, d in units.DIMENSIONS.items()}
    for key, value in _quantities(data):
        nums, unit = _numbers_and_unit(value)
        u = units.parse_unit(unit) if unit else None
        quantity = dims.get(tuple(float(x) for x in u.dim)) if u else "dimensionless"
        assert quantity is not None, f"{path.name}: {key}: no quantity has the unit {unit!r}"
        got = Section(Tree({"v": value}, {"v": str(path)}), str(path)).quantity(
            "v", quantity, shape=None if np.ndim(nums) == 0 else (None,) * np.ndim(nums))
        np.testing.assert_allclose(got, np.asarray(nums, float) * (u.factor if u else 1.0),
                                   rtol=1e-12, err_msg=f"{path.name}: {key}: {value!r}")


def test_shipped_configs_hold_quantities_with_units():
    """The walk above is not vacuous: the shipped configs hold hundreds of quantities."""
    total = sum(len(list(_quantities(yaml.safe_load(p.read_text())))) for p in SHIPPED)
    assert total > 400
    found = dict(_quantities(yaml.safe_load((ROOT / "configs" / "stage.yaml").read_text())))
    assert found["bodies[0].parts[0].size"] == "[740, 566, 100] mm"


def test_a_quantity_may_be_a_value_unit_mapping(tmp_path):
    p = write(tmp_path / "q.yaml", """\
        size: {value: [288, 319, 33], unit: mm}
        stiffness:
          value: 75
          unit: N/um
        bad: {value: 1, units: mm}
        """)
    sec = Section(load_yaml(p), str(p))
    np.testing.assert_allclose(sec.quantity("size", "length", shape=(3,)),
                               [0.288, 0.319, 0.033])
    assert sec.quantity("stiffness", "stiffness") == pytest.approx(7.5e7)
    with pytest.raises(InputError) as e:
        sec.quantity("bad", "length")
    assert (e.value.file, e.value.key, e.value.value) == (str(p), "bad",
                                                          {"value": 1, "units": "mm"})


def test_declared_fields_are_read_by_one_reader(tmp_path):
    table = (configio.Field("force", "force", bounds="force", positive=True),
             configio.Field("delay", "time", shape=(2,), nonnegative=True, bounds=(None, 1.0)),
             configio.Field("runs", "integer", 4, bounds=(1, None)),
             configio.Field("tip", "text", choices=("soft", "hard")),
             configio.Field("off", "boolean", False, attr="switched_off"))
    p = write(tmp_path / "f.yaml", 'force: 2 kN\ndelay: "[2, 8] ms"\ntip: hard\n')
    sec = Section(load_yaml(p), str(p))
    got = sec.fields(table)
    sec.finish()
    assert got["force"] == 2000.0 and got["runs"] == 4 and got["tip"] == "hard"
    np.testing.assert_allclose(got["delay"], [0.002, 0.008])
    assert got["switched_off"] is False
    for text, key, value in [("force: -1 N", "force", "-1 N"),
                             ('delay: "[2, 8000] ms"', "delay", "[2, 8000] ms"),
                             ("runs: 0", "runs", 0), ("tip: medium", "tip", "medium")]:
        data = {"force": "1 N", "delay": "[1, 2] ms", "tip": "soft", **yaml.safe_load(text)}
        p.write_text(yaml.safe_dump(data))
        with pytest.raises(InputError) as e:
            Section(configio.parse_yaml_file(p), str(p)).fields(table)
        assert (e.value.file, e.value.key, e.value.value) == (str(p), key, value)


def test_alias_bomb_is_refused_before_it_is_built(tmp_path):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    bomb = write(tmp_path / "bomb.yaml", "\n".join(lines) + "\n")
    with pytest.raises(InputError, match="100,000 values") as e:
        load_yaml(bomb)                          # 9^10 leaves if expanded
    assert e.value.key.startswith("a5") and len(e.value.one_line()) < 300


def test_extends_loops_are_refused(tmp_path):
    write(tmp_path / "a.yaml", "extends: b.yaml\nx: 1\n")
    write(tmp_path / "b.yaml", "extends: a.yaml\ny: 2\n")
    with pytest.raises(InputError, match="loops"):
        load_tree(tmp_path / "a.yaml", "test")


def test_section_readers_refuse_nonsense():
    sec = Section(Tree({"n": float("nan"), "i": 2.5, "b": "yes", "q": "1e300 GHz",
                        "big": 1e9}, {}), "f.yaml")
    with pytest.raises(InputError, match="finite"):
        sec.number("n")
    with pytest.raises(InputError, match="whole number"):
        sec.number("i", integer=True)
    with pytest.raises(InputError, match="true or false"):
        sec.boolean("b")
    with pytest.raises(InputError, match="finite"):
        sec.quantity("q", "frequency")
    with pytest.raises(InputError, match="at most 1000"):
        sec.number("big", hi=1000)


def test_non_editable_install_runs_from_another_folder(tmp_path):
    """`pip install .` (a wheel, not the checkout) into a fresh venv, then `hammerlab modes`
    and the start of `hammerlab run test3` from an unrelated folder find the shipped configs."""
    if os.environ.get("HAMMERLAB_SKIP_INSTALL_TEST"):
        pytest.skip("HAMMERLAB_SKIP_INSTALL_TEST is set")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    # the dependencies are those of the environment running the tests (a venv's own
    # site-packages, not the base interpreter's): a .pth file makes them visible, and
    # the checkout itself is kept off the path so the wheel is what runs
    inner = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                           capture_output=True, text=True, check=True).stdout.strip()
    outer = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    Path(inner, "outer-env.pth").write_text("\n".join(sorted(outer)) + "\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", str(ROOT)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"pip install . failed here (no build backend offline?): {r.stderr[-300:]}")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    exe = venv / "bin" / "hammerlab"
    code = ("import hammerlab, sys; from hammerlab.configio import shipped; "
            "print(hammerlab.__file__); print(shipped('test', 'test3'))")
    where = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=elsewhere,
                           env=env)
    assert str(venv) in where.stdout, where.stdout + where.stderr   # the wheel, not the checkout
    m = subprocess.run([str(exe), "modes", "--format", "csv"], capture_output=True, text=True,
                       cwd=elsewhere, env=env)
    assert m.returncode == 0, m.stderr
    assert len(m.stdout.strip().splitlines()) > 20
    r = subprocess.run([str(exe), "run", "test3", "--runs", "1", "--hits", "2", "--no-plots",
                        "--out", str(elsewhere / "out"), "--format", "csv"],
                       capture_output=True, text=True, cwd=elsewhere, env=env)
    assert r.returncode == 0, r.stderr
    assert (elsewhere / "out" / "test3" / "test3.h5").is_file()


def test_a_value_unit_mapping_in_a_test_file_or_an_override_is_its_text(tmp_path):
    text = load_test("test3", {"hammer.double_hit_delay": "[3, 7] ms"})
    p = write(tmp_path / "mine.yaml", """\
        extends: test3
        hammer:
          double_hit_delay: {value: [3, 7], unit: ms}
        """)
    assert load_test(p).hammer == text.hammer
    nested = load_test("test3", {"hammer": {"double_hit_delay": {"value": [3, 7], "unit": "ms"}}})
    assert nested.hammer == text.hammer
    assert text.hammer.double_hit_delay_s == pytest.approx((0.003, 0.007))
