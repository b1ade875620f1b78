"""``bfc report DIR``: the paper's comparison table, learning curves and plots of a ``bfc compare`` directory.

Writes, each atomically: ``report.md`` (the command, budget, seeds, run status, the table, the plots, the
versions), ``summary.json`` (every number, for tests and later tools) and the PNGs. The numbers come from
:mod:`bfc.experiment.comparison`, the text from :mod:`bfc.experiment.report_markdown`, the figures from
:mod:`bfc.experiment.report_plots`.
"""

from __future__ import annotations

from pathlib import Path

from bfc.experiment.comparison import EVAL_FIELDS, build_summary, summary_json
from bfc.experiment.labels import compare_command_line, format_seeds
from bfc.experiment.report_markdown import render_report_markdown
from bfc.experiment.report_plots import write_plots
from bfc.experiment.runs import RunRecord, collect_runs
from bfc.experiment.statistics import (
    BOOT_SEED,
    N_BINS,
    N_BOOT,
    binned_curve,
    bootstrap_mean,
    bootstrap_ratio,
    stabilise_energy,
)

__all__ = [
    "BOOT_SEED",
    "EVAL_FIELDS",
    "N_BINS",
    "N_BOOT",
    "RunRecord",
    "binned_curve",
    "bootstrap_mean",
    "bootstrap_ratio",
    "build_summary",
    "collect_runs",
    "compare_command_line",
    "format_seeds",
    "render_report_markdown",
    "stabilise_energy",
    "summary_json",
    "write_plots",
    "write_report",
]


def write_report(
    out_dir: Path, evaluate: bool = True, variants: list[str] | None = None, seeds: list[int] | None = None
) -> Path:
    """Write ``report.md``, ``summary.json`` and the plots of a ``bfc compare`` directory.

    Args:
        out_dir: The compare directory.
        evaluate: Evaluate finished runs that have no ``eval/summary.json`` yet (a failure is marked, per run).
        variants: Report these variants, not the ones compare.json lists (:mod:`bfc.experiment.selection`).
        seeds: Report these seeds, not the ones compare.json lists.

    Returns:
        The path of ``report.md``.

    Raises:
        BfcError: Not a compare directory, or a selected variant with no runs in it.
    """
    from bfc.store.atomic import atomic_write_text

    out_dir = Path(out_dir)
    summary = build_summary(out_dir, evaluate, variants, seeds)
    write_plots(summary, out_dir)
    atomic_write_text(out_dir / "summary.json", summary_json(summary))
    report = out_dir / "report.md"
    atomic_write_text(report, render_report_markdown(summary))
    return report
