"""The seal policy of result files (docs/limits.md, `hammerlab inspect --help`).

A file hammerlab writes carries the SHA-256 of its content in its 512-byte user block.
A file without a valid seal (no user block, a zeroed one, one overwritten with other
bytes) is reported as unsealed by `inspect` and, by default, still read: opened and
checked in a child process first, each dataset's and attribute's checksum verified.
``inspect --strict`` refuses it with one line, exit 2. A seal that does not match is
damage and always refused.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hammerlab.errors import InputError
from hammerlab.export.hdf5 import check_file
from hammerlab.export.hdf5.checker import unsealed
from hammerlab.export.hdf5.inspect import describe

ROOT = Path(__file__).resolve().parents[1]


def hl(args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "hammerlab", *map(str, args)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def sealed(tmp_path_factory):
    """A real result file (test3, 1 run of 3 hits), made by the CLI."""
    d = tmp_path_factory.mktemp("sealed")
    r = hl(["run", "test3", "--runs", 1, "--hits", 3, "--no-plots", "--out", d / "out"], d)
    assert r.returncode == 0, r.stderr[-2000:]
    return d / "out" / "test3" / "test3.h5"


def copy_with_block(src: Path, dst: Path, block: bytes) -> Path:
    shutil.copyfile(src, dst)
    with open(dst, "r+b") as fh:
        fh.write(block)
    return dst


def test_the_state_of_the_user_block_is_named(sealed, tmp_path):
    assert unsealed(sealed) is None
    zeroed = copy_with_block(sealed, tmp_path / "zeroed.h5", bytes(512))
    assert "zeroed" in unsealed(zeroed)
    garbled = copy_with_block(sealed, tmp_path / "garbled.h5",
                              np.random.default_rng(1).bytes(512))
    assert "no hammerlab seal" in unsealed(garbled)
    with h5py.File(tmp_path / "plain.h5", "w") as f:     # no user block at all
        f["x"] = [1.0]
    assert "no user block" in unsealed(tmp_path / "plain.h5")


def test_an_unsealed_file_is_read_and_said_to_be_unsealed(sealed, tmp_path):
    zeroed = copy_with_block(sealed, tmp_path / "zeroed.h5", bytes(512))
    lines = [ln.strip() for ln in describe(zeroed)]
    assert any(ln.startswith("unsealed: its 512-byte user block is zeroed")
               for ln in lines), lines[:12]
    assert not any(ln.startswith("sealed:") for ln in lines)
    assert any(ln.strip().startswith("sealed:") for ln in describe(sealed))
    assert describe(sealed, strict=True)[-1] == describe(sealed)[-1]


def test_strict_refuses_an_unsealed_file_in_one_line(sealed, tmp_path):
    garbled = copy_with_block(sealed, tmp_path / "garbled.h5", b"\xff" * 512)
    r = hl(["inspect", "--strict", garbled], tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"hammerlab: error: {garbled}: not sealed"), lines[0]


def _flip_a_dataset_byte(path: Path) -> None:
    name = "sections/test3/runs/run_01/frf/frequency_hz"
    with h5py.File(path, "r") as f:
        ds = f[name]
        off = ds.id.get_offset()
        if off is None:
            off = ds.id.get_chunk_info(0).byte_offset
        off += 10 * ds.dtype.itemsize
    data = bytearray(path.read_bytes())
    data[off] ^= 0x01
    path.write_bytes(bytes(data))


def test_without_a_seal_a_changed_dataset_is_still_found(sealed, tmp_path):
    zeroed = copy_with_block(sealed, tmp_path / "zeroed.h5", bytes(512))
    _flip_a_dataset_byte(zeroed)
    with pytest.raises(InputError, match="frequency_hz"):
        check_file(zeroed)


def test_a_seal_that_does_not_match_is_refused_even_without_strict(sealed, tmp_path):
    changed = tmp_path / "changed.h5"
    shutil.copyfile(sealed, changed)
    _flip_a_dataset_byte(changed)
    with pytest.raises(InputError, match="corrupt file"):
        check_file(changed)


def forge_bomb(src: Path, dst: Path) -> Path:
    """A copy of ``src``, unsealed, whose config_yaml is an alias bomb (9 levels of 9
    aliases: 387 M values once walked) and whose attribute checksum is forged to match."""
    from hammerlab.export.hdf5 import codec
    forged = copy_with_block(src, dst, bytes(512))
    levels = ["a: &a [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev, name = chr(96 + i), chr(97 + i)
        levels.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    with h5py.File(forged, "r+") as f:
        f.attrs["config_yaml"] = "\n".join(levels) + "\n"
        f.attrs[codec.ATTRS_DIGEST_ATTR] = codec.attributes_digest(f)
    return forged


def test_a_forged_file_with_an_alias_bomb_in_its_stored_config_is_refused(sealed, tmp_path):
    """A forged test file (`forge_bomb`): `inspect` and `report` refuse it in one line
    naming the attribute and the cap, before anything walks it."""
    forged = forge_bomb(sealed, tmp_path / "forged.h5")
    for command in ("inspect", "report"):
        r = hl([command, forged], tmp_path)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1, (command, r.stderr[-1000:])
        assert "/@config_yaml" in lines[0] and "100,000 values" in lines[0], lines[0]
    assert not (tmp_path / "forged_report").exists()


def test_a_forged_survey_file_with_an_alias_bomb_is_refused(small_survey, tmp_path):
    """The same forgery of a survey file: refused by the survey file's check."""
    from hammerlab.export.hdf5.survey import check_survey_file
    forged = forge_bomb(small_survey[1], tmp_path / "survey.h5")
    with pytest.raises(InputError) as exc:
        check_survey_file(forged)
    assert exc.value.key == "/@config_yaml" and "100,000 values" in exc.value.message
