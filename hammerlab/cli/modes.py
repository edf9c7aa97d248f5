"""`hammerlab modes`: the stage model's modes at a pose, and the comparison with Table 2."""

from __future__ import annotations

import click

from .options import CONFIG, FORMAT, POSE
from .render import emit


def model_mode_rows(m) -> list[dict]:
    rows = []
    for i in range(m.n_modes):
        lab = m.labels[i]
        rows.append({"index": i + 1, "frequency_hz": float(m.frequency_hz[i]),
                     "damping_ratio": float(m.damping_ratio[i]), "label": lab.text(),
                     "body": lab.body, "motion": lab.motion, "mixed": lab.mixed,
                     "rigid_body": bool(m.rigid[i])})
    return rows


MODE_COLUMNS = [("index", "mode"), ("frequency_hz", "frequency [Hz]"),
                ("damping_ratio", "damping [%]"), ("label", "dominant body and motion (KE)")]
COMPARE_COLUMNS = [("table_row", "row"), ("table_shape", "table shape"),
                   ("table_simulation_hz", "paper sim [Hz]"),
                   ("table_experiment_hz", "paper exp [Hz]"), ("model_mode", "mode"),
                   ("model_hz", "model [Hz]"), ("error_sim_pct", "error vs sim [%]"),
                   ("error_pct", "error vs exp [%]"),
                   ("shape_agrees", "shape ok"), ("model_label", "model label")]


@click.command()
@CONFIG
@POSE
@FORMAT
@click.option("--motors", type=click.Choice(["servo", "free"]), default=None,
              help="Override the config: servo loops closed, or motor directions free.")
@click.option("--compare", is_flag=True,
              help="Match the modes one-to-one to the paper's Table 2 (configs/modal_table.yaml).")
@click.option("--table", "table_path", type=click.Path(dir_okay=False), default=None,
              help="Modal table YAML [default: configs/modal_table.yaml].")
def modes(config_path, pose, fmt, motors, compare, table_path):
    """Modes of the stage model: frequency, damping and the dominant body and motion."""
    from ..structure.config import load_stage, parse_pose
    from ..structure.modal import modes as solve
    from ..structure.model import assemble

    from ..configio import resolve_config
    if config_path:
        config_path = resolve_config(config_path, "stage", key="--config")
    if table_path:
        table_path = resolve_config(table_path, "table", key="--table")
    stage = load_stage(config_path, pose_override=parse_pose(pose), motors_override=motors)
    m = solve(assemble(stage))
    pose_txt = ", ".join(f"{k}={v * 1e3:g} mm" for k, v in stage.pose_m.items())
    if compare:
        from ..comparison.matching import comparison_rows
        from ..comparison.table import load_table
        rows = comparison_rows(m, load_table(table_path))
        if fmt == "table":
            click.echo(f"{stage.name} at pose {pose_txt} (motors: {stage.motors}) vs Table 2")
        click.echo(emit(rows, COMPARE_COLUMNS, fmt))
        if fmt == "table":
            errs = [abs(r["error_pct"]) for r in rows if r["error_pct"] is not None]
            sims = [abs(r["error_sim_pct"]) for r in rows if r["error_sim_pct"] is not None]
            if errs:
                click.echo(f"matched {len(errs)}/{len(rows)} rows, each with an agreeing shape "
                           f"(body and >= 50 % share); |error| vs the paper's simulation "
                           f"mean {sum(sims) / len(sims):.1f} %, max {max(sims):.1f} %; "
                           f"vs its experiment mean {sum(errs) / len(errs):.1f} %, max "
                           f"{max(errs):.1f} %")
            else:
                click.echo(f"matched 0/{len(rows)} rows")
        return
    rows = model_mode_rows(m)
    if fmt == "table":
        click.echo(f"{stage.name} at pose {pose_txt} (motors: {stage.motors})")
    click.echo(emit(rows, MODE_COLUMNS, fmt))
