"""Re-evaluate committed runs in place to add eval fields bfc records now, keeping every other figure bit for bit.

For each run directory: copy ``eval/`` aside, run ``bfc evaluate RUN`` with one thread (as ``bfc compare``'s
processes run; the thread count changes the float sums of the policy), then compare every value of the old
``eval/summary.json`` with the new one, the fields in ``--new-fields`` and ``model_sha256`` excepted. If any
value moved, or the evaluation failed, the old ``eval/`` is put back. One line per run says which.

    python benchmarks/reevaluate.py results/walkers-ppo-10m/ant/*/seed_*
    python benchmarks/reevaluate.py --new-fields barrier_share RUN...

It writes only inside the given runs' ``eval/`` directories and a backup under ``--backup``; runs that already
have every new field are skipped. The results README says which committed runs it updated and which it could not.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any


def flatten(value: Any, path: str = "") -> dict[str, Any]:
    """Every leaf of a JSON value by its path (``/mean/energy``, ``/per_episode[3]/length``)."""
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in flatten(item, f"{path}/{key}").items()}
    if isinstance(value, list):
        return {k: v for i, item in enumerate(value) for k, v in flatten(item, f"{path}[{i}]").items()}
    return {path: value}


def moved_values(old: dict[str, Any], new: dict[str, Any], new_fields: tuple[str, ...]) -> list[str]:
    """Paths whose value differs between two eval summaries, ignoring the new fields and the policy hash."""
    a, b = flatten(old), flatten(new)
    ignored = (*new_fields, "model_sha256")
    return sorted(k for k in a.keys() | b.keys() if not any(f in k for f in ignored) and a.get(k) != b.get(k))


def reevaluate(run: Path, new_fields: tuple[str, ...], backup_root: Path, bfc: str) -> str:
    """Re-evaluate one run; keep the new eval only if nothing but the new fields changed. Returns the run's line."""
    eval_dir = run / "eval"
    old = json.loads((eval_dir / "summary.json").read_text())
    if all(f in old.get("mean", {}) for f in new_fields):
        return f"skip {run}: has {', '.join(new_fields)}"
    backup = backup_root / run.resolve().relative_to(Path("/"))
    if backup.exists():
        shutil.rmtree(backup)
    shutil.copytree(eval_dir, backup)
    one_thread = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run([bfc, "evaluate", str(run)], env=one_thread, capture_output=True, text=True)
    new = json.loads((eval_dir / "summary.json").read_text()) if done.returncode == 0 else {}
    moved = moved_values(old, new, new_fields) if new else ["(no summary)"]
    if moved:
        shutil.rmtree(eval_dir)
        shutil.copytree(backup, eval_dir)
        return f"RESTORED {run}: exit {done.returncode}, {len(moved)} values moved, e.g. {moved[:3]}"
    values = ", ".join(f"{f} {new['mean'][f]:.5g}" for f in new_fields)
    return f"ok {run}: {values}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="run directories with an eval/summary.json")
    parser.add_argument("--new-fields", default="barrier_share", help="comma-separated eval fields to add")
    parser.add_argument("--backup", type=Path, default=Path("/tmp/bfc-reevaluate-backup"), help="where eval/ is copied")
    parser.add_argument("--bfc", default=str(Path(sys.executable).with_name("bfc")), help="the bfc command")
    args = parser.parse_args()
    fields = tuple(f for f in args.new_fields.split(",") if f)
    for run in args.runs:
        print(reevaluate(run, fields, args.backup, args.bfc), flush=True)


if __name__ == "__main__":
    main()
