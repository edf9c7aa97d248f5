"""The config layer's work is bounded before it judges: what a file may expand to (values
and characters, aliases counted in full), which files it reads (regular files of at most
8 MiB), how long an ``extends`` chain may be, how many bytes a name may take, and error
lines that never expand a value to echo it."""

from __future__ import annotations

import os
import stat

import pytest
import yaml

from hammerlab import keypath
from hammerlab.configio import (MAX_EXTENDS, MAX_FILE_BYTES, MAX_NAME_BYTES, MAX_NODES,
                                Section, Tree, extends_bases, load_tree, load_yaml,
                                parse_yaml_file)
from hammerlab.errors import InputError, short_repr


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def bomb_text(key="lol", depth=9) -> str:
    """``key:`` holding 9**depth items as anchors and aliases (about 1 kB)."""
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, depth):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "anchors:\n" + "".join(f"  {line}\n" for line in lines) + \
        f"{key}: *a{depth - 1}\n"


def shared_bomb(depth=9):
    node = ["lol"] * 9
    for _ in range(depth - 1):
        node = [node] * 9
    return node


# ----------------------------------------------------------------------- expansion
def test_alias_bomb_is_refused_with_the_cap_and_the_key_path(tmp_path):
    p = write(tmp_path / "t.yaml", "name: x\n" + bomb_text())
    assert p.stat().st_size < 1500
    with pytest.raises(InputError) as e:
        load_yaml(p)
    assert f"{MAX_NODES:,} values" in e.value.message
    assert e.value.file == str(p) and e.value.key.startswith("anchors.a")
    assert len(e.value.one_line()) < 250


def test_bomb_in_a_campaign_set_names_its_key_path(tmp_path):
    text = yaml.safe_dump({"studies": [{"name": "s", "set": {"acquisition.runs":
                                                             shared_bomb()}}]})
    with pytest.raises(InputError) as e:
        parse_yaml_file(write(tmp_path / "c.yaml", text))
    assert e.value.key.startswith("studies[0].set.acquisition.runs")


def test_text_echoed_by_aliases_is_refused_by_characters(tmp_path):
    text = "long: &t " + "x" * 2 ** 20 + "\necho: [" + ", ".join(["*t"] * 20) + "]\n"
    with pytest.raises(InputError, match="16 Mi characters") as e:
        parse_yaml_file(write(tmp_path / "t.yaml", text))
    assert e.value.key.startswith("echo[")


def test_a_wide_list_is_counted_without_aliases_and_a_smaller_one_loads(tmp_path):
    with pytest.raises(InputError, match="100,000 values") as e:
        parse_yaml_file(write(tmp_path / "w.yaml", "wide: [" + "0, " * MAX_NODES + "0]\n"))
    assert e.value.key.startswith("wide[")
    ok = parse_yaml_file(write(tmp_path / "ok.yaml", "wide: [" + "0, " * 20_000 + "0]\n"))
    assert len(ok["wide"]) == 20_001


def test_ordinary_anchors_still_load_shared(tmp_path):
    data = parse_yaml_file(write(tmp_path / "a.yaml", "base: &b {x: 1 mm, y: 2 mm}\n"
                                 "one: *b\ntwo: {<<: *b, z: 3 mm}\n"))
    assert data["one"] == {"x": "1 mm", "y": "2 mm"} and data["two"]["z"] == "3 mm"
    assert data["two"]["x"] == "1 mm"


def test_a_unit_list_text_holding_a_bomb_is_not_expanded():
    body = "[&a [1, 1, 1, 1, 1, 1, 1, 1, 1]" + "".join(
        f", &a{i} [" + ", ".join([f"*{'a' if i == 1 else f'a{i - 1}'}"] * 9) + "]"
        for i in range(1, 9)) + "]"
    assert keypath.split_unit_list(body + " mm") is None
    assert keypath.split_unit_list("[[1, 2], [3, 4]] mm") == ([[1, 2], [3, 4]], "mm")


# ----------------------------------------------------------------------- echoes
class Loud:
    """An object whose repr must never be asked for."""

    def __repr__(self):
        raise AssertionError("repr of an unknown object was called")


def test_error_lines_never_expand_or_call_a_foreign_repr():
    tree = Tree({"lol": shared_bomb(), "obj": Loud(), "sub": Tree({"k": Loud()})})
    for value in (tree, [Loud()], {"a": Loud()}, Loud()):
        text = short_repr(value)
        assert len(text) <= 64 and "Loud" in text or "..." in text
    assert len(repr(tree)) < 250 and repr(tree).startswith("Tree(")
    line = InputError("unknown key", file="t.yaml", key="lol", value=tree).one_line()
    assert len(line) < 250 and "instance at" not in line


# ----------------------------------------------------------------------- files
@pytest.mark.parametrize("make, what", [
    (lambda p: os.mkfifo(p), "named pipe"),
    (lambda p: p.mkdir(), "folder"),
    (lambda p: os.symlink("/dev/zero", p), "character device"),
])
def test_special_files_are_refused_by_what_they_are(tmp_path, make, what):
    special = tmp_path / "special.yaml"
    make(special)
    with pytest.raises(InputError, match=what) as e:
        parse_yaml_file(special)
    assert e.value.file == str(special)
    write(tmp_path / "t.yaml", "extends: special.yaml\nx: 1\n")
    with pytest.raises(InputError, match=what) as e:
        load_tree(tmp_path / "t.yaml", "test")
    assert (e.value.file, e.value.key) == (str(tmp_path / "t.yaml"), "extends")


def test_files_above_the_size_cap_are_refused_before_they_are_read(tmp_path):
    sparse = tmp_path / "big.yaml"
    with open(sparse, "wb") as fh:
        fh.truncate(3 * 1024 ** 3)
    with pytest.raises(InputError, match="3 GiB: a config file may be at most 8 MiB"):
        parse_yaml_file(sparse)
    real = write(tmp_path / "real.yaml", "# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    with pytest.raises(InputError, match="at most 8 MiB"):
        parse_yaml_file(real)
    write(tmp_path / "t.yaml", "extends: big.yaml\n")
    with pytest.raises(InputError, match="8 MiB") as e:
        load_tree(tmp_path / "t.yaml", "test")
    assert e.value.key == "extends"
    assert stat.S_ISREG(sparse.stat().st_mode) and sparse.stat().st_blocks < 64


# ----------------------------------------------------------------------- extends chains
def chain(folder, n: int, last_text: str = "z: 0\n"):
    """f00.yaml extends f01.yaml ... f{n-1}; each sets its own key; n files in all."""
    for i in range(n - 1):
        write(folder / f"f{i:02d}.yaml", f"extends: f{i + 1:02d}.yaml\nk{i}: {i}\n")
    write(folder / f"f{n - 1:02d}.yaml", last_text)
    return folder / "f00.yaml"


@pytest.mark.parametrize("n", [8, 12, MAX_EXTENDS])
def test_chains_of_distinct_files_load(tmp_path, n):
    data = load_tree(chain(tmp_path, n), "test")
    assert set(data) == {f"k{i}" for i in range(n - 1)} | {"z"}
    assert data.source("z") == str(tmp_path / f"f{n - 1:02d}.yaml")
    assert len(extends_bases(tmp_path / "f00.yaml", "test")) == n - 1


def test_a_chain_longer_than_the_cap_is_refused_saying_the_cap(tmp_path):
    with pytest.raises(InputError, match=f"more than {MAX_EXTENDS} files") as e:
        load_tree(chain(tmp_path, MAX_EXTENDS + 1), "test")
    assert e.value.key == "extends"


def test_a_loop_through_a_link_is_a_loop(tmp_path):
    first = chain(tmp_path, 4, "extends: again.yaml\n")
    os.symlink(first, tmp_path / "again.yaml")
    with pytest.raises(InputError, match="loops back") as e:
        load_tree(first, "test")
    assert e.value.file == str(tmp_path / "f03.yaml")
    assert len(extends_bases(first, "test")) == 4       # and the walk ends


# ----------------------------------------------------------------------- names
@pytest.mark.parametrize("name, ok", [
    ("\u00e9" * 100, True),                 # 100 characters, 200 bytes
    ("x" * 100, True),
    ("\u65e5" * 67, False),                 # 67 characters, 201 bytes
    ("\U00020000" * 60, False),             # 60 characters, 240 bytes
])
def test_names_fit_a_folder_name_in_utf8_bytes(name, ok):
    sec = Section(Tree({"name": name}), "t.yaml")
    if ok:
        assert sec.name("name") == name
        assert len(f".{name}_identify.tmp-4194304-abcdefgh".encode()) <= 255
    else:
        with pytest.raises(InputError, match=f"at most {MAX_NAME_BYTES} bytes") as e:
            sec.name("name")
        assert e.value.key == "name" and "bytes" in e.value.one_line()
