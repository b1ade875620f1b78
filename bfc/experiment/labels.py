"""How a comparison names things in its report: plot names, seed lists, paths relative to the repo, the command."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any

__all__ = ["compare_command_line", "display_path", "format_seeds", "second_plot_name"]


def second_plot_name(s: dict[str, Any]) -> str:
    """The report's energy plot: against velocity (walkers), by initial angle (CartPole), against return."""
    mode = s.get("mode", "velocity" if s["has_velocity"] else "stabilise")
    return {"velocity": "energy_vs_velocity.png", "stabilise": "energy_to_stabilise.png",
            "energy": "energy_vs_return.png"}[mode]  # fmt: skip


def format_seeds(seeds: list[int]) -> str:
    """Seeds as ``--seeds`` text, runs of consecutive seeds as ranges.

    >>> format_seeds([0, 1, 2, 3, 4]), format_seeds([0, 1, 2, 9]), format_seeds([3, 1])
    ('0-4', '0-2,9', '3,1')
    """
    parts: list[str] = []
    i = 0
    while i < len(seeds):
        j = i
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        parts.append(f"{seeds[i]}-{seeds[j]}" if j > i + 1 else ",".join(str(s) for s in seeds[i : j + 1]))
        i = j + 1
    return ",".join(parts)


def display_path(path: str | Path, cwd: Path | None = None) -> str:
    """``path`` as a report shows it: relative to the working directory when inside it, else as given.

    A report is read (and its commands rerun) from the repository, not from the machine it was written on,
    so ``/home/me/bfc/specs/x.yaml`` shows as ``specs/x.yaml`` when run from ``/home/me/bfc``.

    Args:
        path: An absolute or relative path.
        cwd: The directory to be relative to (default: the working directory).

    Returns:
        The relative path (``"."`` for the directory itself), or ``str(path)`` unchanged.

    Example:
        >>> display_path("/repo/specs/x.yaml", cwd=Path("/repo")), display_path("/elsewhere/x.yaml", cwd=Path("/repo"))
        ('specs/x.yaml', '/elsewhere/x.yaml')
        >>> display_path("results/cartpole", cwd=Path("/repo"))
        'results/cartpole'
    """
    given = Path(path)
    if not given.is_absolute():
        return str(path)
    base = Path.cwd() if cwd is None else cwd
    # Compare as written first, then with symlinks resolved (a cwd under a symlinked home, /tmp on macOS).
    for candidate, root in ((given, base), (given.resolve(), base.resolve())):
        try:
            return str(candidate.relative_to(root))
        except ValueError:
            continue
    return str(path)


def compare_command_line(compare: dict[str, Any], out_dir: Path) -> str:
    """The ``bfc compare`` command line that produced ``compare.json``, paths shown by :func:`display_path`."""
    spec = display_path(compare["spec"]) if compare.get("spec") else str(compare.get("spec"))
    cmd = ["bfc", "compare", spec, "--seeds", format_seeds([int(s) for s in compare["seeds"]])]
    cmd += ["--variants", ",".join(compare["variants"])]
    for kernel, arm in (compare.get("arms") or {}).items():
        cmd += ["--arm", f"{kernel}={display_path(arm)}"]
    if compare.get("report_variants"):
        cmd += ["--report-variants", ",".join(str(v) for v in compare["report_variants"])]
    cmd += ["--timesteps", str(compare["timesteps"])] if compare.get("timesteps") else []
    if compare.get("backend", "local") == "ray":
        ray = compare.get("executor") or {}
        cmd += ["--backend", "ray"] + (["--address", str(ray["address"])] if ray.get("address") else [])
        cmd += ["--cpus-per-run", f"{float(ray.get('cpus_per_run', 1)):g}"]
        cmd += ["--gpus-per-run", f"{float(ray['gpus_per_run']):g}"] if ray.get("gpus_per_run") else []
    else:
        cmd += ["--jobs", str(compare.get("jobs") or 1)]
    return shlex.join([*cmd, "--out", display_path(out_dir)])
