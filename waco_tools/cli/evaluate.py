"""`waco evaluate RUN.mcap [RESULT.mcap ...] --out REPORT_DIR`: score runs against ground truth."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("evaluate")
@click.argument("run_log", type=click.Path(path_type=Path))
@click.argument("results", nargs=-1, type=click.Path(path_type=Path))
@click.option(
    "--out",
    "out_dir",
    required=True,
    type=click.Path(path_type=Path),
    help="Report folder (report.md, table_i.md/.csv, dots.csv, figures).",
)
@click.option(
    "--json",
    "json_path",
    type=click.Path(path_type=Path),
    default=None,
    help="Write the machine-readable summary here.",
)
@click.option(
    "--tolerance-mm",
    type=float,
    default=5.0,
    show_default=True,
    help="Placement tolerance for the 'within tolerance' share.",
)
@click.option(
    "--max-time-diff-ms",
    type=float,
    default=10.0,
    show_default=True,
    help="Trajectory association: largest stamp difference.",
)
@click.option(
    "--align",
    type=click.Choice(["none", "se3", "sim3", "origin"]),
    default="none",
    show_default=True,
    help="Trajectory alignment before APE (evo's -a / -as).",
)
@click.option(
    "--head",
    default=None,
    help="Paired experiments (one dot per head calibration): score this head's placements.",
)
@click.option(
    "--truth",
    type=click.Choice(["total-station", "simulator"]),
    default="total-station",
    show_default=True,
    help="What the placed dots are: the total station's measurement (the paper's ground "
    "truth, with its noise) or the simulator's exact marker tip (simulated runs only).",
)
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
def evaluate(
    run_log: Path,
    results: tuple[Path, ...],
    out_dir: Path,
    json_path: Path | None,
    tolerance_mm: float,
    max_time_diff_ms: float,
    align: str,
    head: str | None,
    truth: str,
    no_figures: bool,
) -> None:
    """Score RUN_LOG (a simulated or recorded run) and replay RESULTS against ground truth."""
    from waco_tools.cli.common import write_json_atomic
    from waco_tools.errors import EvaluationError
    from waco_tools.evaluation.logs import Truth, read_estimate, read_run
    from waco_tools.evaluation.placement import evaluate_placements
    from waco_tools.evaluation.report import TABLE_I_MD, build_report, summary_dict, write_report
    from waco_tools.evaluation.trajectory import Alignment, evaluate_trajectory

    placement_truth: Truth = "simulator" if truth == "simulator" else "total_station"
    run = read_run(run_log, head=head, truth=placement_truth)
    placements = (
        evaluate_placements(run.placements, tolerance_m=tolerance_mm * 1e-3)
        if run.placements
        else None
    )
    trajectory = None
    for result in results:
        if run.ground_truth is None:
            raise EvaluationError(
                f"{run_log}: no /ground_truth/base_pose to score {result} against"
            )
        trajectory = evaluate_trajectory(
            run.ground_truth,
            read_estimate(result),
            max_diff_ns=round(max_time_diff_ms * 1e6),
            alignment=Alignment[align.upper()],
        )
    if placements is None and trajectory is None:
        raise EvaluationError(
            f"{run_log}: nothing to score (no placed dots; pass a replay result for the trajectory)"
        )
    against = "the simulator's exact dots" if truth == "simulator" else "the total station"
    title = f"waco evaluation of {run_log.name}"
    if placements is not None:
        title += f" (placements against {against})"
    report = build_report(placements, trajectory, title=title, figures=not no_figures)
    written = write_report(report, out_dir)
    summary = dict(summary_dict(placements, trajectory))
    summary["failed_dots"] = [{"dot": d, "reason": r} for d, r in run.failed]
    summary["truth"] = placement_truth
    if head is not None:
        summary["head"] = head
    if json_path is not None:
        write_json_atomic(json_path, summary)
    if placements is not None:
        click.echo(report.texts[TABLE_I_MD].strip())
    click.echo(f"{out_dir}: {len(written)} files")
