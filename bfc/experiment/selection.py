"""``bfc report DIR --variants ... --seeds ...``: draw a report over runs other than the last compare listed.

``compare.json`` lists the variants and seeds of the *last* ``bfc compare`` into a directory. A comparison
grown in steps (one seed, or one variant, per command, as ``results/queue.sh`` does) leaves runs on disk
that the last command did not name, and a report drawn from its ``compare.json`` alone leaves them out.
A selection replaces the two lists for one report; ``compare.json`` itself is never rewritten, and the
report says what was selected and what the last compare had listed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bfc.errors import BfcError
from bfc.train.variants import ALIASES

__all__ = ["check_report_variants", "listed_report_variants", "select", "variants_on_disk"]


def variants_on_disk(out_dir: Path) -> list[str]:
    """The subdirectories of ``out_dir`` that hold at least one ``seed_<k>`` run directory, sorted."""
    return sorted(p.name for p in out_dir.iterdir() if p.is_dir() and any(c.is_dir() for c in p.glob("seed_[0-9]*")))


def check_report_variants(out_dir: Path, trained: list[str], names: list[str]) -> list[str]:
    """``bfc compare --report-variants``: the names (aliases resolved), checked before any training starts.

    Each must be trained by this compare or already have runs in ``out_dir`` (an earlier compare's), so that the
    report at the end can be drawn; a name with neither would fail only after hours of training.

    Raises:
        BfcError: An empty list, or a name that is neither trained nor on disk.
    """
    chosen = list(dict.fromkeys(ALIASES.get(v, v) for v in names))
    present = variants_on_disk(out_dir) if out_dir.is_dir() else []
    unknown = [v for v in chosen if v not in trained and v not in present]
    if not chosen or unknown:
        raise BfcError(
            f"cannot report over variant(s) {', '.join(unknown) or '(none given)'}: this compare does not train "
            "them and the directory holds no runs of them",
            file=out_dir,
            field="--report-variants",
            fix=f"choose among {', '.join(dict.fromkeys(trained + present))}, or train them first",
        )
    return chosen


def listed_report_variants(compare: dict[str, Any], path: Path) -> list[str] | None:
    """The ``report_variants`` a ``bfc compare --report-variants`` recorded in ``compare.json`` (None: none).

    Raises:
        BfcError: The entry is not a list of names (``compare.json`` is a file from others: checked, not trusted).
    """
    names = compare.get("report_variants")
    if names is None:
        return None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise BfcError(
            "compare.json's report_variants is not a list of variant names",
            file=path,
            field="report_variants",
            fix="delete the entry (the report is then drawn over the variants listed) or rerun `bfc compare`",
        )
    return names


def select(
    compare: dict[str, Any],
    out_dir: Path,
    variants: list[str] | None = None,
    seeds: list[int] | None = None,
    variants_field: str = "--variants",
) -> dict[str, Any]:
    """``compare`` with its ``variants``/``seeds`` replaced by the given ones, and a ``selection`` entry.

    Args:
        compare: ``compare.json`` as read by :func:`bfc.experiment.runs.read_compare` (not modified).
        out_dir: The compare directory.
        variants: Variant names (aliases such as ``quad`` allowed); each must have runs in ``out_dir``.
            ``None``: the listed ones.
        seeds: Seeds; a seed some variant lacks is reported as missing for it. ``None``: the listed ones.
        variants_field: Where ``variants`` came from, for the error (``report_variants``: compare.json's record).

    Returns:
        A new dict; unchanged (a copy) when both are ``None``. ``selection`` holds the listed lists
        (``listed_variants``, ``listed_seeds``) so the report can say what it departed from.

    Raises:
        BfcError: A variant with no run directory in ``out_dir`` (a name is only looked up among the
            directories there, so no path outside ``out_dir`` is ever read), or an empty list.
    """
    if variants is None and seeds is None:
        return dict(compare)
    chosen = dict(compare)
    if variants is not None:
        names = list(dict.fromkeys(ALIASES.get(v, v) for v in variants))
        present = variants_on_disk(out_dir)
        unknown = [v for v in names if v not in present]
        if not names or unknown:
            raise BfcError(
                f"no runs of variant(s) {', '.join(unknown) or '(none given)'} in this directory",
                file=out_dir,
                field=variants_field,
                fix=f"choose among the variants with runs here: {', '.join(present) or 'none'}",
            )
        chosen["variants"] = names
    if seeds is not None:
        if not seeds:
            raise BfcError("no seeds selected", file=out_dir, field="--seeds", fix="write e.g. 0-4")
        chosen["seeds"] = list(seeds)
    chosen["selection"] = {"listed_variants": list(compare["variants"]), "listed_seeds": list(compare["seeds"])}
    return chosen
