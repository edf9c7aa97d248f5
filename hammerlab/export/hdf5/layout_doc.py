"""Generate ``docs/hdf5-layout.md`` from the layout table (`layout`): the prose below,
then one table per part of each file, with the columns of its tables.

Run ``python -m hammerlab.export.hdf5.layout_doc --markdown docs/hdf5-layout.md`` after
changing the table; ``tests/test_export_hdf5.py`` fails while the committed page differs.
"""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from .layout import IDENTIFICATION_FILE, IMPACT, STORE_MODES, SURVEY

__all__ = ["markdown", "main"]

#: the width the prose and the column lists are wrapped at
WIDTH = 92

HEAD = r"""# The result file: HDF5 layout `hammerlab-impact/1`, and its UFF export

Every `hammerlab run` leaves one HDF5 file per test (`results/test3/test3.h5`), written by
`hammerlab.export.hdf5.write_result`. A reviewer reads it with plain h5py, HDFView or
pandas, without hammerlab; `hammerlab inspect`, `hammerlab report` and
`hammerlab export --uff` work from the file alone.

This page is generated from the layout table `hammerlab.export.hdf5.layout` (the writer,
the reader and the checker work from the same table): `python -m
hammerlab.export.hdf5.layout_doc --markdown docs/hdf5-layout.md`. `tests/test_export_hdf5.py`
checks that the page is the generated one and that a written file holds exactly the
table's paths in each store mode.

## Conventions

- **Placeholders.** `<test>` is the test name (`test3`); `run_NN` is `run_01`, `run_02`, ...
  (Testlab's project -> section -> run: the file is the project, `/sections/<test>` the
  section, `runs/run_NN` a run of hits).
- **Units.** Every dataset has the attributes `unit` (SI; `1` for dimensionless; empty only
  for strings and booleans) and `quantity` (what it is, in words). Attribute names end in
  their unit: `_hz`, `_s`, `_n`, `_v`, `_kg`, `_m`, `_v_per_n`, `_v_per_ms2` (V per m/s^2),
  `_c_per_ms2` (C per m/s^2), `_v_per_c`.
- **Tables** are compound datasets (one field per column) that plain h5py and
  `pandas.DataFrame(ds[()])` read. Their `unit` is `per column, see column_units`;
  `column_units` lists one unit per field, in field order. Strings are UTF-8 variable
  length (h5py hands them back as UTF-8 `bytes`; `.str.decode("utf-8")` in pandas, see the
  snippet below). A column named in `nullable_columns` (comma-separated) holds NaN (numbers)
  or an empty string where the result had no value; an integer or yes/no column with gaps
  is stored as float64 (yes 1.0, no 0.0, no value NaN) and named in `integer_columns` or
  `tristate_bool_columns`, so pandas reads missing values as NaN, never as a number.
- **Channels** are named by Testlab point ids `<point>:<direction>` (`y_stator_top:+Z`); the
  force reference is the excitation point id (`y_slider_top:-Z`).
- **Matrices over DOFs** (`M`, `K`, `C`, `shapes`) use the order of `/model/dof_labels`
  (`<body>.x`, `.y`, `.z`, `.rx`, `.ry`, `.rz` per body): translations of the body reference point
  (its centre of mass) in m, small rotations about global axes through it in rad
  (`/model/dof_units`); so M is in kg, kg m, kg m^2 by DOF pair, K in N/m, N/rad, N m/rad,
  C in N s/m, N s/rad, N m s/rad.
- **Atomic writes.** The file is written under a hidden temporary name
  (`.<name>.h5.<random>.partial`) in the target folder, flushed to disk, then renamed over
  the final name with `os.replace`. An interrupted write leaves at most that temporary
  file; a previous file under the final name stays intact until the new one is complete.
- **Integrity.** The file starts with a 512-byte HDF5 user block (HDF5 ignores it) holding
  the SHA-256 of the rest of the file, so corruption is found before the HDF5 library
  parses a damaged structure. Every dataset also carries `sha256`, the digest of its
  content (numbers as stored; strings as UTF-8; table fields in order), numeric datasets
  carry HDF5's fletcher32 checksum (in reduced files, datasets of at most 4 kB are stored
  compact, inside their object header, which the 1.10 format checksums instead; see
  "Store modes"), and the root carries `attributes_sha256` over every
  attribute of the file. `hammerlab inspect`, `report` and `export` check all of it and
  name the damaged dataset (`corrupt file: ... (/sections/test3/runs/run_02/time/response)`,
  exit code 2). A file edited after it was written fails the check too.
- **Compression.** Float arrays above 65,536 values are chunked one hit (or one channel)
  per chunk and stored gzip level 1, with the byte shuffle except for the force records
  (chosen by measurement on one test3 run: the shuffle saves 12 % on the spectra and 17 %
  on the response records, but the force records, small quantised noise between the
  pulses whose whole 8-byte values repeat, take 1.28 MB with it and 0.51 MB without;
  levels above 1 save under 0.5 % more and take 1.5-3x longer). Any HDF5 reader decodes
  gzip.
- **Reproducible files.** With `SOURCE_DATE_EPOCH` set (seconds since 1970, the
  reproducible-builds convention), `/@created_utc` is that time and `/@elapsed_s` is 0, so
  two runs with the same config, seed and `SOURCE_DATE_EPOCH` write byte-identical files.
  `hammerlab run` compresses the time records while the test runs and writes HDF5's own
  chunk bytes (`export/hdf5/chunks.py`). A `full` file that a campaign writes for the same
  case holds the same datasets, chunk for chunk, but HDF5 may lay out its object
  headers in another order, so the two files need not be byte-identical.
- **Versioning.** `/@format` is `hammerlab-impact/<major>`; readers refuse other layouts.

## Reading it without hammerlab

An FRF and the summary table with h5py and pandas (`tests/test_export_hdf5.py` runs this):

```python
import h5py, pandas as pd
with h5py.File("results/test3/test3.h5") as f:
    avg = f["sections/test3/average"]
    f_hz, H1 = avg["frequency_hz"][()], avg["H1"][0]          # Hz, (m/s^2)/N, channel 0
    summary = pd.DataFrame(f["sections/test3/summary"][()])
summary = summary.apply(lambda c: c.str.decode("utf-8") if c.dtype == object else c)
```
"""

AFTER_ROOT = r"""To rerun exactly: write `stage_yaml` to `stage.yaml`, write `config_yaml` to `test.yaml`
with its `stage:` key pointing at that file (and `table:` at the modal table), then
`hammerlab run test.yaml`.
"""

AFTER_TEST = r"""- `/sections/<test>/summary` and `/sections/<test>/comparison` have the columns of
  `summary.csv` (`hammerlab.virtual_test.chain.summarise`): `test`, `channel`, `reference`,
  peak frequency and damping mean and std over the runs, the table partner and its errors
  (`table_row`, `error_pct`, ...), the nearest model mode (`model_mode`, `model_mode_hz`,
  `model_mode_label`, ...), the MPC, the synthesis correlation and error of the row's FRF
  (`synthesis_correlation`, `synthesis_error_pct`, those of `average/H1_synthesis`; empty
  with peak picking), and `doubtful` (yes/no) and `doubt` (why, empty when
  not doubtful): a mode doubtful as one mode (docs/doubt.md), which has no `table_row`.
  The comparison is `TestResult.comparison`, or, where the chain leaves that empty, the
  summary rows whose `table_row` is set.
"""

IDENT_INTRO = r"""The wide-band identification of the test (`processing.method: polymax`,
docs/identification.md): the stabilization diagram of the pooled FRF and its selected
modes, each run's modes, and the modes paired over the runs (the summary's). With
`method: peaks` the group holds only its attributes.
"""

STORE = r"""### Store modes (`/@store`): what a campaign's reduced files leave out

`hammerlab run` writes `full` files. A campaign (docs/campaigns.md, key `store:`) writes
`frf` files by default, or `summary` files; the layout is the same, with groups and
datasets left out: the column "kept in" of the tables above says which modes keep a
path. The checker (`check_file`, hence `inspect`, `report`, `export`, `identify`) reads
`/@store` and requires what that mode keeps; a reduced file that still holds time
records is reported as inconsistent.

* **H2 in a `frf` file** is not stored where it is, bit for bit, `Gyy / conj(Gfy)` of the
  stored spectra (`hammerlab.frf.estimators.estimate_from_spectra`, which is how H2 is
  formed): the writer checks that, then leaves H2 out and gives the group the attribute
  `H2_derived`; `read_result` recomputes it, bit-identical to the `full` file of the same
  case (`tests/test_campaign_store.py` checks every FRF array against the full file).
* A run's `frf/frequency_hz` in a reduced file is an HDF5 hard link to
  `average/frequency_hz` (the same lines, stored once); h5py reads it as usual.
* Reduced files use the HDF5 1.10 file format (readable by HDF5 >= 1.10, h5py >= 2.7;
  full files stay at the oldest format) and gzip level 1 + shuffle on every numeric
  array above 256 values. Their datasets of at most 4 kB use HDF5's compact layout: the
  values sit in the dataset's object header, whose checksum HDF5 verifies on every read,
  so a flipped byte fails the read (and `hammerlab inspect`) as fletcher32 would.
* `hammerlab report` draws what the file holds: no force figure without time records;
  a `summary` file gets the hit-acceptance figure and the tables. `hammerlab export
  --uff` of a `summary` file has the geometry and the model modes, no functions.
  `hammerlab identify` refuses a `summary` file (exit 2).
"""

RECIPE = r"""### Recomputing H1 from `time/` (the `frf@recipe` attribute)

With `a = time/accepted`, `fs = time@sample_rate_hz`, `n` samples, `dt = 1/fs`, `T = n dt`:

```
F   = dt * rfft(frf/window_force    * time/force[a],    axis=-1)   # hits x lines, N s
Y   = dt * rfft(frf/window_response * time/response[a], axis=-1)   # hits x ch x lines
Gff = k/T * mean(|F|^2)        Gfy = k/T * mean(conj(F)[:, None] * Y)    (mean over hits)
Gyy = k/T * mean(|Y|^2)        k = 2, but 1 at DC and (n even) at Nyquist
H1  = Gfy / Gff     H2 = Gyy / conj(Gfy)     coherence = |Gfy|^2 / (Gff Gyy)
```

then keep the first `len(frf/frequency_hz)` lines (0 .. bandwidth). This is
`hammerlab.frf.estimators.h1_h2` (Bendat & Piersol 2010, ch. 9); a test recomputes H1 this
way with h5py and numpy alone and matches `frf/H1` to 1e-9.
"""

UFF = r"""## UFF export (`hammerlab export FILE.h5 --uff OUT.uff [--runs] [--binary]`)

`hammerlab.export.uff.write_uff` writes a universal file from the HDF5 file alone (it
reads it with `read_result`), in the order of a Simcenter Testlab export (151, 164, 18, 15,
82, then the data):

| dataset | content |
|---|---|
| 151 | header: model file name (the HDF5 file's name), `test, format, seed`, `hammerlab <version>`, date of the test (`/@created_utc`) and of writing (`SOURCE_DATE_EPOCH` if set) |
| 164 | units: SI (m, N, K), code 1 |
| 18 | coordinate systems: one per node, numbered like the node, cartesian, at the node, axes parallel to the global axes (Testlab writes one system per node too) |
| 15 | nodes: bodies 1..4 (body number, at the centre of mass at the pose), points 101, 102, ... (`/model/points` order, column `uff_node`); coordinates in m in the global system 0; displacement system = the node's own (dataset 18); colour = body number |
| 2420, 2411 | the same systems and nodes in the form SDynPy reads (it skips 18 and 15): 2420 system 1 = the global system (identity, origin 0), then each node's system; 2411 every node's position in system 1, displacement system = its own, values 1P3E25.16 |
| 82 | trace lines: per body a closed loop through its points in `/model/points` order (2 points: one segment, fewer: none), so a geometry shows wireframes; `write_uff(..., trace_lines=[TraceLine(...)])` takes any node sequences (0 = move without drawing) |
| 55 | one record per model mode: normal mode, 6 DOF per node (x, y, z, rx, ry, rz), mass-normalised shapes (modal mass 1), the model's viscous damping ratio; at body nodes the body coordinates, at point nodes the point translation `u + theta x (p - c)` and the body rotation |
| 55 | then (wide-band method) one record per identified mode and reference, the pooled FRF's modes (`identification/diagram/modes`): complex eigenvalue (analysis type 3, the first-order form of modal A and B; the complex type SDynPy reads), displacement, 3 complex translations per response node; eigenvalue `lambda` (rad/s, window removed), modal A `a = 2i Im(lambda)`, modal B `-lambda a`; at each response node, along the response's direction, `u = a R` (the residue `R`, m/(N s), times modal A: 1/kg, `phi_o phi_i` for a mass-normalised real mode); the reference in ID line 5 (I-DEAS Test's `4I10`: node, direction, 8 displacement, 13 excitation force) and as the load case's number. The modes' accelerance is `H(w) = (iw)^2 sum_r [u/(a (iw - lambda)) + conj(u)/(conj(a) (iw - conj(lambda)))]` (`hammerlab.export.uff`, "Identified modes"; without residual terms and background poles, which the HDF5 file keeps) |
| 58 | the run average (and with `--runs` every run): the force's Gff, then per response channel H1, H2, coherence, Gyy, Gfy; abscissa even, 0 .. bandwidth in Hz; complex double (H1, H2, Gfy) or real double |

The functions, their data characteristics (records 8-11: specific data type, length and
force exponents, units label) and where they come from:

| function | type | ordinate | denominator | source |
|---|---|---|---|---|
| H1 = Gfy/Gff | 4 | 12 acceleration, m/s^2 | 13 force, N | `frf/H1`; average: `/sections/<test>/average/H1` |
| H2 = Gyy/Gyf | 4 | 12 acceleration, m/s^2 | 13 force, N | `frf/H2`; average: `/sections/<test>/average/H2` |
| coherence | 6 | 1 general, 1 | - | `frf/coherence`; average: `/sections/<test>/average/coherence` |
| Gff | 2 | 1 general (force exp. 2), N^2/Hz | - | `frf/Gff`; average: pooled |
| Gyy | 2 | 1 general (length exp. 2), (m/s^2)^2/Hz | - | `frf/Gyy`; average: pooled |
| Gfy = <conj(F) Y> | 3 | 1 general (length 1, force 1), N (m/s^2)/Hz | - | `frf/Gfy`; average: pooled |

All spectra are one-sided densities (the recipe above). The file does not store the
average's Gff, Gyy and Gfy: the export pools the runs' densities weighted by their
`n_averages` with `hammerlab.frf.estimators.pool` (the function that formed the stored
average H1, so Gfy/Gff of the exported spectra is the exported H1), and ID line 4 says
"runs pooled by n_averages". Densities have no specific data type of their own, so they
are "general" with their unit exponents given (the format's Addendum A); the units label
carries the unit for display.

How the functions are told apart (dataset 58 record 6 and the ID lines):

- **function identification number** (record 6 field 2): unique in the file, 1, 2, ...;
- **version number** (field 3): the run number, 0 for the run average;
- **load case** (field 4): 0 for all: the format reads the reference node and direction
  only at load case 0 ("single point excitation"), so a run number there would cut every
  FRF off its reference;
- **ID line 1**, shown on plots: the estimator and the DOF pair,
  `H2 y_stator_top:+Z / y_slider_top:-Z` (dataset 58 has no estimator field: H1 and H2
  are both type 4); **ID line 2**, the run: `test3/run_02 (20 averages)` or
  `test3/average (runs 1-4 pooled, 80 averages)`; **ID line 3**, the test's date
  (`DD-MMM-YY HH:MM:SS`, UTC); **ID line 4**, the definition with its unit
  (`H1 = Gfy/Gff in (m/s^2)/N`); **ID line 5**, the test's description;
- **entity names** (10 characters): node and direction, `101+Z`, `104-Z`, as Testlab
  writes them (point names are longer than 10 characters; ID line 1 has them in full).

Directions: `+X` 1, `+Y` 2, `+Z` 3, `-X` -1, `-Y` -2, `-Z` -3 (column `uff_dir` of the
channel table). Response node and direction are those of the channel, reference node and
direction those of the hammer: test 3's H1 is response 101 +3 over reference 104 -3; an
auto spectrum has its own DOF as response and reference.

Fixed widths follow the SDRC/Siemens descriptions (58 record 6 2(I5,I10),2(1X,10A1,I10,I4),
record 7 3I10,3E13.5, records 8-11 I10,3I5,2(1X,20A1), data 4E20.12; 164 3D25.17; 15
4I10,1P3E13.5; 18 5I10, 20A2, 1P6E13.5; 82 3I10, 80A1, 8I10). An E field keeps a two-digit
exponent: magnitudes below 1e-99 are written as 0, 1e100 and more are refused.

**Binary 58b** (`--binary`): identifier line `    58b     1     2          11   <bytes>
0     0           0           0` (little endian, IEEE 754, 11 ASCII lines, the number
of data bytes: 8 per real value, 16 per complex value), the same 11 ASCII header lines,
the values as little-endian doubles (real, imaginary, ...), and the closing `-1`
directly after the last byte. About 2.4 times smaller than ASCII.

`tests/test_export_uff.py` reads every dataset back with pyuff (values to 1e-11, binary bit
for bit; nodes, directions, function types, units), walks the 58b file byte by byte
without pyuff, checks the width of every fixed-width field, and fails if two functions
agree in type, DOF pair, load case, version and ID lines 1-2.
"""

SURVEY_INTRO = r"""## The survey file `hammerlab-survey/1` (`results/survey/survey.h5`)

`hammerlab run survey` writes one file per survey, `hammerlab.export.hdf5.survey.write_survey`
(docs/survey.md). It keeps the conventions above (units and quantities on every dataset,
tables with `column_units`, `nullable_columns`, `integer_columns`,
`tristate_bool_columns`, checksums, the user-block seal, atomic writes, `SOURCE_DATE_EPOCH`)
and the same `/model` group, written by the same code: the structure as tested (the
fixed reference accelerometers and the hitting blocks for a roving hammer; for a roving
accelerometer the stage with its blocks and without the roving sensors, whose mass differs
from set to set), with the geometry's points first in `/model/points`. It holds no time
records: each point's hits are reduced to its runs' spectra as they are made.
`hammerlab report survey.h5` and `hammerlab export survey.h5 --uff OUT.uff` read it alone;
`tests/test_survey.py` keeps this section and the writer in step, as the test file's test
does above.
"""

SURVEY_UFF = r"""### The survey's UFF (`survey.uff`, or `hammerlab export survey.h5 --uff OUT.uff`)

`hammerlab.export.survey_uff.write_survey_uff` writes, from the survey file alone: 151, 164;
18 with one system per geometry point at the point, its axes the point's local frame (so a
direction code is a local axis); 15, the geometry points as nodes 101, 102, ...
(`/geometry/points` order, `uff_node`), global coordinates, displacement system the node's
own, colour the body number; 2420 and 2411, the same systems and nodes as SDynPy reads
them (system 1 the global system, every position in it); 82, the geometry's trace lines;
55, one complex mode per identified mode (analysis type 3, 3 translations per node in the
node's local frame, complex single; the measured shape, largest component 1, unscaled:
modal A and B 0), at the nodes with a measured DOF only (a node without one is absent, not
still), a local axis not measured at such a node 0 (ID line 4 names those nodes); 58, per
measured DOF and reference the pooled set of a test's UFF (version 0): H1 and H2 (type 4,
told apart by ID line 1), coherence (6), Gyy (2), Gfy (3) and the measurement's force Gff
(2); with `--runs` each run's H1 and coherence (version = run number; a run keeps no
more), `--binary` as 58b; response the accelerometer's DOF and reference the hammer's
(what was measured: a roving hammer's rows are its references by reciprocity).
pyuff and SDynPy read every dataset back (`tests/test_survey.py`, `tests/test_uff_complete.py`).
"""

IDF_INTRO = r"""## The identification file `hammerlab-identification/1` (`FILE_identify/identification.h5`)

`hammerlab identify FILE.h5` (wide-band method) writes its result beside modes.csv and
stabilization.png, `hammerlab.export.hdf5.identification.write_identification_file`,
atomically; the input file is only read. It keeps the conventions above (units and
quantities on every dataset, tables with `column_units`, `SOURCE_DATE_EPOCH`; no user-block
seal). Its `/identification` group is a test file's `/sections/<test>/identification`,
written by the same code (`writer.write_identification_group`; every path below it
documented there is here too, `/identification/diagram/...`, `/identification/modes/...`,
`/identification/runs/run_NN/...`), with what the selection adds.
`hammerlab.export.hdf5.identification.read_identification_file` reads it back;
`tests/test_identify_manual.py` keeps this section and the writer in step.
"""

def _kept(e) -> str:
    if tuple(e.stores) == STORE_MODES:
        return "all"
    return ", ".join(e.stores)


def _shape(e) -> str:
    return "group" if e.kind == "group" else (e.shape or e.kind if e.kind == "table"
                                               else e.shape)


def _table(entries, stores: bool = False) -> str:
    """One markdown table of ``entries`` (``stores``: with the store modes keeping each),
    then the columns of its tables."""
    head = "| path | shape | unit | kept in | meaning |" if stores else \
        "| path | shape | unit | meaning |"
    out = [head, "|---" * head.count(" | ") + "|---|"]
    for e in entries:
        if not e.listed:
            continue
        cells = [f"`{e.path}`", _shape(e), e.unit] + ([_kept(e)] if stores else []) + \
            [e.text()]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    bullets = [textwrap.fill(f"- columns of `{e.path}`: "
                             + ", ".join(f"`{c}`" for c in e.columns.split())
                             + (f" {e.columns_note}" if e.columns_note else ""),
                             WIDTH, subsequent_indent="  ", break_long_words=False,
                             break_on_hyphens=False)
               for e in entries if e.listed and e.columns]
    return "\n".join(out) + ("\n\n" + "\n".join(bullets) if bullets else "")


def _part(entries, test) -> list:
    return [e for e in entries if test(e.path)]


def _impact_parts():
    def root(p):
        return p == "/" or p.startswith("/@")

    def model(p):
        return p.startswith("/model")

    def runs(p):
        return p.startswith("/sections/<test>/runs")

    def ident(p):
        return p.startswith("/sections/<test>/identification")

    def section(p):
        return p.startswith("/sections") and not runs(p) and not ident(p)
    return (("## Root `/`", root, "AFTER_ROOT"),
            ("## The model `/model` (at the test pose, sensor masses included)", model, None),
            ("## The test `/sections/<test>`", section, "AFTER_TEST"),
            ("## A run `/sections/<test>/runs/run_NN`", runs, None),
            ("## The identification `/sections/<test>/identification`", ident, None))


def markdown() -> str:
    """The whole page, ``docs/hdf5-layout.md``."""
    text = [HEAD]
    for heading, test, after in _impact_parts():
        text.append(heading)
        if heading.startswith("## The identification"):
            text.append(IDENT_INTRO)
        text.append(_table(_part(IMPACT, test), stores=True))
        if after:
            text.append(globals()[after])
    text += [STORE, RECIPE, UFF, SURVEY_INTRO, _table(SURVEY), SURVEY_UFF, IDF_INTRO,
             _table(IDENTIFICATION_FILE)]
    return "\n\n".join(t.strip("\n") for t in text) + "\n"


def main(argv=None) -> int:
    """``--markdown PATH``: write the page there (atomically); without, print it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", type=Path, default=None)
    args = parser.parse_args(argv)
    page = markdown()
    if args.markdown is None:
        print(page, end="")
        return 0
    from ...atomic import atomic_path
    with atomic_path(args.markdown) as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
