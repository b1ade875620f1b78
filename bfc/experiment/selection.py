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

__all__ = ["select", "variants_on_disk"]


def variants_on_disk(out_dir: Path) -> list[str]:
    """The subdirectories of ``out_dir`` that hold at least one ``seed_<k>`` run directory, sorted."""
    return sorted(p.name for p in out_dir.iterdir() if p.is_dir() and any(c.is_dir() for c in p.glob("seed_[0-9]*")))


def select(
    compare: dict[str, Any], out_dir: Path, variants: list[str] | None = None, seeds: list[int] | None = None
) -> dict[str, Any]:
    """``compare`` with its ``variants``/``seeds`` replaced by the given ones, and a ``selection`` entry.

    Args:
        compare: ``compare.json`` as read by :func:`bfc.experiment.runs.read_compare` (not modified).
        out_dir: The compare directory.
        variants: Variant names (aliases such as ``quad`` allowed); each must have runs in ``out_dir``.
            ``None``: the listed ones.
        seeds: Seeds; a seed some variant lacks is reported as missing for it. ``None``: the listed ones.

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
                field="--variants",
                fix=f"choose among the variants with runs here: {', '.join(present) or 'none'}",
            )
        chosen["variants"] = names
    if seeds is not None:
        if not seeds:
            raise BfcError("no seeds selected", file=out_dir, field="--seeds", fix="write e.g. 0-4")
        chosen["seeds"] = list(seeds)
    chosen["selection"] = {"listed_variants": list(compare["variants"]), "listed_seeds": list(compare["seeds"])}
    return chosen
