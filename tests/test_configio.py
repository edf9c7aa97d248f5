"""The one config layer: shipped configs, the resolver, extends, provenance, strictness."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest
import yaml

from hammerlab import configio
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
    deep.write_text("deep: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InputError, match="nested deeper"):
        load_yaml(deep)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(InputError, match="UTF-8|binary"):
        load_yaml(binary)
    with pytest.raises(InputError, match="mapping of keys at the top"):
        load_yaml(write(tmp_path / "list.yaml", "- 1\n- 2\n"))
    with pytest.raises(InputError, match="malformed YAML: line 2"):
        load_yaml(write(tmp_path / "bad.yaml", "a: [\n  b: :\n"))
    assert load_yaml(write(tmp_path / "units.yaml", "size: [1, 2, 3] mm  # c\n")) == \
        {"size": "[1, 2, 3] mm"}


def test_alias_bomb_loads_in_linear_time(tmp_path):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    bomb = write(tmp_path / "bomb.yaml", "\n".join(lines) + "\n")
    data = load_yaml(bomb)                       # 9^10 leaves if expanded: not expanded
    sec = Section(data, str(bomb))
    with pytest.raises(InputError) as e:
        sec.finish()
    assert len(e.value.one_line()) < 300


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
