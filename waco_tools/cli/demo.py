"""`waco demo [--out DIR] [--quick] [--full]`: the paper's experiment end to end."""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

import click


def _f(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.1f}"


def _table(title: str, summary: dict[str, Any]) -> list[str]:
    from waco_tools.evaluation.table import PAPER_TABLE_I

    header = (
        "| location | mean abs [mm] | paper | mean rel [mm] | paper | max abs [mm] | n "
        "| true abs [mm] | true rel [mm] |"
    )
    lines = [title, "", header, "|---|---|---|---|---|---|---|---|---|"]
    exact = summary.get("locations_true", {})
    for loc in sorted(summary["locations"]):
        s = summary["locations"][loc]
        paper = PAPER_TABLE_I.get(loc)
        p_abs = None if paper is None else paper.mean_abs_mm
        p_rel = None if paper is None else paper.mean_rel_mm
        t = exact.get(loc, {})
        lines.append(
            f"| {loc} | {_f(s['mean_abs_mm'])} | {_f(p_abs)} | {_f(s['mean_rel_mm'])} | "
            f"{_f(p_rel)} | {_f(s['max_abs_mm'])} | {s['n']} | {_f(t.get('mean_abs_mm'))} | "
            f"{_f(t.get('mean_rel_mm'))} |"
        )
    ape = summary.get("ape_rmse_m")
    lines += [
        "",
        f"APE RMSE (replayed localization): {'n/a' if ape is None else f'{ape * 1e3:.1f} mm'}",
    ]
    if summary.get("failed_dots"):
        lines.append(f"failed dots: {len(summary['failed_dots'])}")
    return lines


@click.command("demo")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path),
    default=Path("out/demo"),
    show_default=True,
    help="Folder for logs, calibration, reports and demo.json.",
)
@click.option(
    "--quick",
    is_flag=True,
    help="Reduced version for CI: the centre dot per location, 16 calibration poses, no loop.",
)
@click.option(
    "--full",
    is_flag=True,
    help="The paper's 30 experiments: 27 dots and 3 A->B->C loops; 40 calibration poses.",
)
@click.option(
    "--hal-routine",
    type=click.Choice(["both", "paper", "planned", "all"]),
    default="both",
    show_default=True,
    help="The experiments' HAL routines: 'both' measures the paper's (the task's head roll) "
    "for the uncalibrated head and waco's planned one (the head roll with the smallest "
    "predicted error) for the calibrated head, from each approach; 'paper' or 'planned' put "
    "both heads on one routine; 'all' adds the calibrated head through the paper's routine.",
)
@click.option("--workers", type=int, default=2, show_default=True, help="Simulation processes.")
@click.option("--seed", type=int, default=2019, show_default=True)
@click.option(
    "--json",
    "json_path",
    type=click.Path(path_type=Path),
    default=None,
    help="Write the machine-readable summary here.",
)
def demo(
    out_dir: Path,
    quick: bool,
    full: bool,
    hal_routine: str,
    workers: int,
    seed: int,
    json_path: Path | None,
) -> None:
    """Reproduce the paper's experiment: Table I with the uncalibrated and the calibrated head."""
    from waco_tools.cli.common import write_json_atomic
    from waco_tools.demo import PAPER_HEAD, HalRoutine, Mode, demo_heads, run_demo
    from waco_tools.errors import WacoError

    if quick and full:
        raise WacoError("--quick and --full exclude each other")
    if workers < 1:
        raise WacoError(f"--workers must be >= 1, got {workers}")
    mode: Mode = "quick" if quick else "full" if full else "default"
    routine = cast(HalRoutine, hal_routine)  # one of click's choices
    result = run_demo(out_dir, mode, workers=workers, seed=seed, hal_routine=routine,
                      progress=lambda msg: click.echo(f"demo: {msg}", err=True))  # fmt: skip
    which = {"paper": "the paper's HAL routine", "planned": "waco's planned HAL routine"}
    titles = {
        "uncalibrated": "Uncalibrated sensor head (the injected extrinsic error)",
        "calibrated": "After the calibration workflow",
        PAPER_HEAD: "After the calibration workflow",
    }
    lines: list[str] = []
    for head in demo_heads(routine):
        via = which[result["head_routines"][head]]
        if lines:
            lines.append("")
        lines += _table(f"{titles[head]}, {via}", result[head])
    floor = result.get("total_station_floor_mm")
    if floor is not None:
        lines += [
            "",
            f"Measurement floor (total station sigma {floor['sigma_mm']:.2f} mm per axis): a "
            f"perfect robot would score {floor['abs']:.2f} mm absolute, {floor['rel']:.2f} mm "
            "relative. true: the same dots against the simulator's exact marker tip (the "
            "robot's own error).",
        ]
    loop = result.get("loop")
    if loop is not None:
        lines += [
            "",
            f"A->B->C loop: {loop['placed']} dots placed, {len(loop['failed'])} failed, "
            f"{loop['replans']} replans around the dropped obstacle",
        ]
    click.echo("\n".join(lines))
    reports = ", ".join(f"{out_dir}/{h}/report" for h in demo_heads(routine))
    click.echo(f"\n{out_dir}: reports in {reports} ({result['wall_s']:.0f} s)")
    if json_path is not None:
        write_json_atomic(json_path, result)
