"""`hammerlab report DIR`: one index page over several tests (a results folder) or a campaign.

For a results folder (``DIR/<test>/<test>.h5``, what ``hammerlab run`` writes) every test
gets its own review page (`report.write_report`, in ``OUT/<test>/``) and the index shows:

* every test with its settings, its FRF figure and a link to its page;
* the paper's Table 2 as the paper prints it (simulation and experiment columns) with the
  model's own modes (`hammerlab modes --compare` of each stage the tests ran on) and each
  virtual test's measured frequency and error as further columns: the virtual lab as a
  third column of the paper's table.

For a campaign folder (``DIR/cases/*.h5`` with ``DIR/index.csv``) the index gives Table 2
with the mean and spread of each test's measured frequency over the campaign's cases, the
case list, and the campaign report's plots where ``hammerlab campaign-report`` made them.
"""

from __future__ import annotations

import html
import shutil
from pathlib import Path

import h5py
import numpy as np

from ..errors import InputError
from .formatting import MISSING, column_decimals, fmt_fixed, plural
from .hdf5 import read_result
from .hdf5.codec import read_table
from ..outputs import staged
from .page_style import PAGE_STYLE

__all__ = ["find_results", "write_index"]

#: the shared page style (`page_style`)
STYLE = PAGE_STYLE


def find_results(folder: Path) -> tuple[list[Path], bool]:
    """The result files under ``folder``: ``(files, is_campaign)``."""
    folder = Path(folder)
    cases = sorted((folder / "cases").glob("*.h5"))
    if cases:
        return cases, True
    from .hdf5.survey import is_survey_file      # a survey's folder has its own report
    files = sorted(p for p in folder.glob("*/*.h5")
                   if p.stem == p.parent.name and not is_survey_file(p))
    return files, False


def find_surveys(folder: Path) -> list[Path]:
    """The modal-survey files under ``folder`` (``<survey>/<survey>.h5``)."""
    from .hdf5.survey import is_survey_file
    return sorted(p for p in Path(folder).glob("*/*.h5")
                  if p.stem == p.parent.name and is_survey_file(p))


def _survey_summary(path: Path) -> dict:
    """What the index shows of a survey: its settings, and per table row the identified
    mode the survey's own shapes matched to it (frequency, std over runs, shape agrees)."""
    with h5py.File(path, "r") as f:
        sv = f["survey"]
        modes = read_table(sv["modes"])
        rows = {}
        for r in modes:
            row = r.get("table_row")                     # None: no row matched
            if row is not None:
                rows.setdefault(int(row), (r["frequency_hz"], r["frequency_hz_std"],
                                           bool(r["shape_agrees"])))
        doubtful = tuple(r for r in modes if r.get("doubtful"))
        return {"file": path, "name": str(f.attrs["survey"]), "doubtful": doubtful,
                "description": str(f.attrs["description"]), "method": str(sv.attrs["method"]),
                "n_dofs": len(sv["dofs"]), "n_modes": len(modes),
                "references": ", ".join(str(x) for x in np.atleast_1d(sv.attrs["references"])),
                "paper": read_table(sv["paper_table"]), "rows": rows}


def _summary(path: Path, verify_content: bool = True):
    """What the index shows of a test file: as much as a summary file keeps (the
    section's attributes and tables, the stage's own rows; `hdf5.read_result`)."""
    return read_result(path, store="summary", verify_content=verify_content)


def _model_rows(s) -> dict:
    """Table row -> (model Hz, shape agrees) of the stage's own modes (no sensors), as
    ``hammerlab modes --compare`` matches them: the file's ``model_rows`` (a file written
    before it had them gives none)."""
    return {int(r["table_row"]): (r["model_hz"], r["shape_agrees"]) for r in s.model_rows}


def _reference(summaries) -> str:
    """The table column the tests' stages model (`Stage.table_column`): "simulation" when
    every stage says so, else "experiment"."""
    cols = {str((s.stage_config or {}).get("table_column", "experiment")) for s in summaries}
    return "simulation" if cols == {"simulation"} else "experiment"


def _finite_std(std):
    """``std``, or None where there is no spread to show (one run: NaN)."""
    return None if std is None or not np.isfinite(std) else std


def _cell_hz(hz, ref, std=None, shape=None, decimals: int = 1) -> str:
    """A Table 2 cell: the frequency (and its std) to the column's ``decimals``, its error
    against ``ref`` and whether the shape agrees."""
    if hz is None:
        return f"<td class=num>{MISSING}</td>"
    std = _finite_std(std)
    err = 100 * (hz - ref) / ref
    bad = abs(err) > 10 or shape is False
    shape_txt = "" if shape is None else (" &#10003;" if shape else " &#10007;")
    spread = "" if std is None else f" &plusmn; {fmt_fixed(std, decimals)}"
    return (f"<td class='num{' bad' if bad else ''}'>{fmt_fixed(hz, decimals)}"
            f"{spread} ({err:+.1f} %){shape_txt}</td>")


def _table2(paper, columns, reference: str = "experiment") -> str:
    """Table 2 with further columns: ``columns`` = [(header, {row: (hz, std, shape)})];
    errors against the ``reference`` column (the one the stage models)."""
    head = ("<tr><th>row</th><th>mode shape (paper)</th><th>paper simulation [Hz]</th>"
            "<th>paper experiment [Hz]</th>"
            + "".join(f"<th>{html.escape(h)} [Hz] (error vs {reference})</th>"
                      for h, _ in columns) + "</tr>")
    # one number of decimals per column: the most any of its rows' std supports
    decimals = [column_decimals([_finite_std(v[1]) for v in values.values()
                                 if v[0] is not None], default=1)
                for _, values in columns]
    body = []
    for t in paper:
        cells = [f"<td>{t['row']}</td>", f"<td>{html.escape(str(t['shape_text']))}</td>",
                 f"<td class=num>{t['simulation_hz']:g}</td>",
                 f"<td class=num>{t['experiment_hz']:g}</td>"]
        for (_, values), d in zip(columns, decimals):
            hz, std, shape = values.get(t["row"], (None, None, None))
            cells.append(_cell_hz(hz, t[f"{reference}_hz"], std, shape, d))
        body.append("<tr>" + "".join(cells) + "</tr>")
    note = (f"<p>Cells give the frequency and its error against the paper's {reference} "
            "(the column the stage models); "
            "&#10003;/&#10007;: the mode's shape agrees / disagrees with the table's; red: "
            "beyond the paper's 10 % or the wrong shape; - : no mode matched.</p>")
    return f'<div class="table"><table>{head}\n' + "\n".join(body) + "</table></div>" + note


def _doubtful_table(summaries, surveys) -> str:
    """The doubtful modes of every test and survey (`identification.doubt`): where they
    are, their model partner and why; none of them has a row in Table 2 above."""
    rows = []
    for s in summaries:
        for r in s.summary:
            if r.get("doubtful"):
                rows.append((s.test, str(r["channel"]), float(r["peak_hz_mean"]),
                             r.get("model_mode"), str(r.get("doubt") or "")))
    for s in surveys:
        for r in s.get("doubtful", ()):
            rows.append((survey_label(s["name"]), f"mode {int(r['mode'])}",
                         float(r["frequency_hz"]), r.get("model_mode"),
                         str(r.get("doubt") or "")))
    if not rows:
        return ""
    body = "\n".join(
        f"<tr class='doubtful' title='{html.escape(why, quote=True)}'><td>{html.escape(t)}"
        f"</td><td>{html.escape(ch)}</td><td class=num>{hz:.2f}</td><td class=num>"
        f"{MISSING if mm is None else int(mm)}</td><td>{html.escape(why)}</td></tr>"
        for t, ch, hz, mm, why in rows)
    return ("<h2>Doubtful modes (no row in Table 2)</h2><p>&#9888; Modes doubtful as one "
            "mode (MPC below 0.9, a MAC above 0.5 with two model modes, or another "
            "candidate pole in the half-power band; docs/modal-labels.md): measured, "
            "shown, and given no row of the table above.</p><div class='table'><table>"
            "<tr><th>test</th><th>channel</th><th>frequency [Hz]</th><th>model mode</th>"
            "<th>doubt (why)</th></tr>" + body + "</table></div>")


def survey_label(name: str) -> str:
    """A survey's column and row label: ``survey NAME``, or the name alone where it says
    "survey" already (no "survey survey")."""
    return name if "survey" in name.lower() else f"survey {name}"


def _contents(summaries, surveys) -> str:
    """``2 tests and 1 modal survey``: what an index covers, in words."""
    parts = [plural(len(summaries), "test")] if summaries else []
    if surveys:
        parts.append(plural(len(surveys), "modal survey"))
    return " and ".join(parts)


def _test_rows(s: dict) -> dict:
    out = {}
    for r in s.comparison:
        out.setdefault(r["table_row"], (r["peak_hz_mean"], r["peak_hz_std"], r["shape_agrees"]))
    return out


def write_index(folder, out_dir=None) -> list[Path]:
    """Write the index page over the results in ``folder`` (module docstring)."""
    folder = Path(folder)
    files, campaign = find_results(folder)
    surveys = [] if campaign else find_surveys(folder)
    if not files and not surveys:
        raise InputError("no hammerlab result files here (expected <test>/<test>.h5 "
                         "folders or a campaign's cases/)", file=str(folder))
    final = Path(out_dir) if out_dir else folder / "report"
    with staged(final) as tmp:
        written = (_campaign_index(folder, files, tmp) if campaign
                   else _tests_index(folder, files, tmp, surveys))
    return [final / p.relative_to(tmp) for p in written]


def _tests_index(folder: Path, files, out: Path, surveys=()) -> list[Path]:
    from .hdf5.survey import check_survey_file
    from .report import write_report
    from .survey_report import write_survey_report
    written, summaries, survey_rows = [], [], []
    for f in files:
        s = _summary(f)
        summaries.append(s)
        written += write_report(f, out / s.test)
    for f in surveys:
        check_survey_file(f)
        s = _survey_summary(f)
        survey_rows.append(s)
        written += write_survey_report(f, out / s["name"])
    paper = summaries[0].paper_table if summaries else survey_rows[0]["paper"]
    reference = _reference(summaries)
    stages: dict = {}
    for s in summaries:       # the tests of one stage config share its model's rows
        rows = stages.setdefault((s.attrs["stage_yaml"], s.attrs["stage_file"]), {})
        for r, v in _model_rows(s).items():
            rows.setdefault(r, v)
    columns = []
    for (_, ref), rows in stages.items():
        name = Path(ref).stem or ref
        label = f"model {name}" if len(stages) > 1 else "this model"
        columns.append((label, {r: (hz, None, ok) for r, (hz, ok) in rows.items()}))
    for s in summaries:
        columns.append((s.test, _test_rows(s)))
    for s in survey_rows:
        columns.append((survey_label(s["name"]), s["rows"]))
    rows = []
    for s in summaries:
        a = s.section_attrs
        rows.append(
            f"<tr><td><a href='{html.escape(s.test)}/index.html'>{html.escape(s.test)}"
            f"</a></td><td>{html.escape(str(a['description']))}</td>"
            f"<td>{html.escape(str(a['excitation_dof_id']))}</td>"
            f"<td>{html.escape(', '.join(str(x) for x in np.atleast_1d(a['response_dof_ids'])))}"
            f"</td><td>{html.escape(str(a['sensor_model']))}</td>"
            f"<td class=num>{int(a['runs'])} x {int(a['hits_per_run'])}</td></tr>")
    tests_table = ("<div class='table'><table><tr><th>test</th><th>what</th><th>excitation"
                   "</th><th>responses</th><th>sensor</th><th>runs x hits</th></tr>"
                   + "\n".join(rows) + "</table></div>")
    figs = "\n".join(
        f"<figure><a href='{html.escape(s.test)}/index.html'><img "
        f"src='{html.escape(s.test)}/frf_ch01.png' alt='FRF of {html.escape(s.test)}'>"
        f"</a><figcaption>{html.escape(s.test)}: "
        f"{html.escape(str(s.section_attrs['description']))}</figcaption></figure>"
        for s in summaries)
    if survey_rows:
        srows = "\n".join(
            f"<tr><td><a href='{html.escape(s['name'])}/index.html'>{html.escape(s['name'])}"
            f"</a></td><td>{html.escape(s['description'])}</td>"
            f"<td>{html.escape(s['method'])}</td><td class=num>{s['n_dofs']}</td>"
            f"<td>{html.escape(s['references'])}</td><td class=num>{s['n_modes']}</td></tr>"
            for s in survey_rows)
        surveys_html = ("<h2>Modal surveys</h2><div class='table'><table><tr><th>survey</th>"
                        "<th>what</th><th>method</th><th>measured DOFs [-]</th>"
                        "<th>references</th><th>modes identified [-]</th></tr>"
                        + srows + "</table></div>")
    else:
        surveys_html = ""
    if not summaries:
        tests_table = figs = ""
    page = out / "index.html"
    page.write_text(f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>hammerlab: {html.escape(_contents(summaries, survey_rows))}</title>
<style>{STYLE}</style></head><body>
<h1>Virtual impact tests in {html.escape(folder.name)}/: {html.escape(_contents(summaries, survey_rows))}</h1>
<h2>Bao &amp; Mao (2016) Table 2, with this model and the virtual tests</h2>
{_table2(paper, columns, reference)}
{_doubtful_table(summaries, survey_rows)}
{"<h2>Tests</h2>" if summaries else ""}
{tests_table}
<div class="figures">
{figs}
</div>
{surveys_html}
</body></html>
""", encoding="utf-8")
    return written + [page]


def _campaign_index(folder: Path, files, out: Path) -> list[Path]:
    by_test: dict = {}
    paper = None
    for f in files:
        try:
            s = _summary(f, verify_content=False)
        except InputError:
            continue
        paper = paper or s.paper_table
        for row, (hz, _, _) in _test_rows(s).items():
            by_test.setdefault(s.test, {}).setdefault(row, []).append(hz)
    columns = [(f"{t} (mean over {max(len(v) for v in rows.values())} cases)",
                {r: (float(np.mean(v)), float(np.std(v)) if len(v) > 1 else None, None)
                 for r, v in rows.items()}) for t, rows in sorted(by_test.items())]
    plots = sorted((folder / "report").glob("*.png"))
    figs = []
    for p in plots:
        shutil.copy2(p, out / p.name)
        figs.append(f"<figure><img src='{html.escape(p.name)}' alt='{html.escape(p.stem)}'>"
                    f"<figcaption>{html.escape(p.stem.replace('_', ' '))}</figcaption></figure>")
    page = out / "index.html"
    page.write_text(f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>hammerlab campaign {html.escape(folder.name)}</title>
<style>{STYLE}</style></head><body>
<h1>Campaign {html.escape(folder.name)}: {len(files)} cases</h1>
<h2>Bao &amp; Mao (2016) Table 2, with the campaign's virtual tests</h2>
{_table2(paper or (), columns)}
<div class="figures">{''.join(figs) or '<p>Run <code>hammerlab campaign-report</code> for the plots.</p>'}</div>
</body></html>
""", encoding="utf-8")
    return [out / p.name for p in plots] + [page]
