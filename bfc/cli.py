"""The ``bfc`` command line. Thin: parse, call one library function per command, print.

Any :class:`bfc.errors.BfcError` (bad spec, missing file, unknown joint, ...) is printed as one
paragraph on stderr with exit code 2, never as a traceback.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from bfc.errors import BfcError

__all__ = ["app", "main"]

app = typer.Typer(
    name="bfc",
    help="Compile barrier-function reward shaping specs (Nilaksh et al., ICRA 2024) into env rewards.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
inspect_app = typer.Typer(help="Inspect robots and models.", no_args_is_help=True)
app.add_typer(inspect_app, name="inspect")
deploy_app = typer.Typer(help="Run an exported policy on a robot (simulated, replayed or real).", no_args_is_help=True)
app.add_typer(deploy_app, name="deploy")

F = TypeVar("F", bound=Callable[..., Any])


def _console(stderr: bool = False) -> Any:  # a rich.console.Console
    from rich.console import Console

    return Console(stderr=stderr, soft_wrap=False, width=160 if not sys.stdout.isatty() else None)


def _user_errors(fn: F) -> F:
    """Turn BfcError into a one-paragraph message and exit code 2."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except BfcError as e:
            typer.echo(f"error: {e.paragraph()}", err=True)
            raise typer.Exit(code=2) from None

    return wrapper  # type: ignore[return-value]


@app.command("compile")
@_user_errors
def compile_command(
    spec: Annotated[Path, typer.Argument(help="Spec YAML file.")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Lock file to write (default: SPEC.lock.json beside it).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the resolved spec as JSON on stdout.")] = False,
    no_lock: Annotated[bool, typer.Option("--no-lock", help="Validate and print only; write no lock file.")] = False,
) -> None:
    """Validate, resolve and compile SPEC; print a summary and write its lock file."""
    from bfc.compiler import compile_spec, default_lock_path, write_lock
    from bfc.compiler.calibrate import calibration_probe_bounds
    from bfc.compiler.summary import render_summary

    compiled = compile_spec(spec)
    lock_path = None
    if not no_lock:
        lock_path = write_lock(compiled.resolved, output or default_lock_path(spec))
    if as_json:
        typer.echo(json.dumps(compiled.resolved.lock(), indent=2))
    else:
        probe = calibration_probe_bounds(compiled.resolved)  # the calibration's own probe: no new simulation
        _console().print(render_summary(compiled.resolved, str(lock_path) if lock_path else None, probe))


@app.command("rollout")
@_user_errors
def rollout_command(
    spec: Annotated[Path, typer.Argument(help="Spec YAML file.")],
    steps: Annotated[
        int, typer.Option("--steps", min=2, help="Env steps per probe (random, then zero actions).")
    ] = 300,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the env and the random actions.")] = 0,
) -> None:
    """Probe SPEC's env with random and zero actions: barrier parts against the task reward, dh/dt bias per mode."""
    from rich.table import Table

    from bfc.inject.rollout import PARTS, diagnose

    results = diagnose(spec, steps=steps, seed=seed)
    console = _console()
    labels = {"task": "task reward", "gamma_h": "gamma * h", "hdot": "dh/dt term", "barrier": "barrier total r_BF"}
    table = Table(title=f"{spec}: per-step reward parts (seed {seed})", title_justify="left")
    table.add_column("part")
    for d in results:
        table.add_column(f"{d.actions}: mean", justify="right")
        table.add_column(f"{d.actions}: mean |.|", justify="right")
    for part in PARTS:
        cells = [f"{v:.4g}" for d in results for v in (d.parts[part].mean, d.parts[part].mean_abs)]
        table.add_row(labels[part], *cells)
    console.print(table)
    for d in results:
        console.print(
            f"{d.actions} actions: {d.steps} steps, {d.episodes} episode(s), min h = {d.h_min:.4g}, "
            f"steps outside the bounds: {d.steps_outside}"
        )
    outside = Table(title="bounds per entry: share of steps outside, how far (physical units)", title_justify="left")
    outside.add_column("entry")
    for d in results:
        for what in ("outside", "largest", "mean when outside"):
            outside.add_column(f"{d.actions}: {what}", justify="right")
    for name in results[0].by_entry:
        cells = []
        for d in results:
            e = d.by_entry[name]
            cells += [f"{e.outside:.1%}", f"{e.largest:.4g}", f"{e.mean_outside:.4g}"]
        outside.add_row(name, *cells)
    console.print(outside)
    bias = Table(
        title="telescoping: sum_t (dh/dt) dt against sum over episodes of h(s_T) - h(s_0) (unweighted)",
        title_justify="left",
    )
    for column in ("actions", "hdot", "sum (dh/dt) dt", "h_T - h_0", "error"):
        bias.add_column(column, justify="left" if column in {"actions", "hdot"} else "right")
    for d in results:
        for t in d.telescoping:
            bias.add_row(d.actions, t.mode, f"{t.sum_hdot_dt:.6g}", f"{t.delta_h:.6g}", f"{t.error:.3g}")
    console.print(bias)
    for d in results:
        if d.barrier_dominates:
            console.print(
                f"[bold yellow]WARNING[/]: under {d.actions} actions the barrier's mean |r_BF| "
                f"({d.parts['barrier'].mean_abs:.4g}) exceeds the task reward's ({d.parts['task'].mean_abs:.4g}); "
                "the agent may be paid more for staying inside the bounds than for the task. Lower the weight or "
                "delta.a, or set weight: auto."
            )


@app.command("train")
@_user_errors
def train_command(
    spec: Annotated[Path, typer.Argument(help="Spec YAML file with a trainer: section.")],
    shaping: Annotated[
        bool | None, typer.Option("--shaping/--no-shaping", help="Add the barrier or train vanilla (default: spec's).")
    ] = None,
    variant: Annotated[
        str | None, typer.Option("--variant", help="vanilla | quadratic | exponential | spec (overrides --shaping).")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed (default: the trainer section's).")] = None,
    timesteps: Annotated[int | None, typer.Option("--timesteps", min=1, help="Budget in env steps.")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Run directory (default: runs/<identity>).")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue the run in --out from its checkpoint.")] = False,
    gpus: Annotated[
        int, typer.Option("--gpus", min=1, help="rsl-rl ranks (torchrun; one GPU each, or CPU processes with gloo).")
    ] = 1,
    backend: Annotated[
        str | None,
        typer.Option("--backend", help="Physics backend of a Go1 env: mujoco (CPU) or warp (on --device)."),
    ] = None,
    device: Annotated[
        str | None, typer.Option("--device", help="Torch device of the policy: cpu, cuda, cuda:1 (default: spec's).")
    ] = None,
    stop_at: _StopAtOption = None,
) -> None:
    """Train SPEC's trainer on SPEC's env into a run directory (metrics, checkpoints, final policy)."""
    from bfc.train.deadline import EXIT_DEADLINE, DeadlineReached, parse_stop_at
    from bfc.train.distributed import LaunchFailedError, reports_run
    from bfc.train.run import train

    at = parse_stop_at(stop_at) if stop_at is not None else None
    try:
        run = train(
            spec,
            shaping=shaping,
            variant=variant,
            seed=seed,
            timesteps=timesteps,
            out=out,
            resume=resume,
            gpus=gpus,
            backend=backend,
            device=device,
            stop_at=at,
        )
    except DeadlineReached as e:
        if reports_run():
            typer.echo(f"{out or 'the run'}: {e} (--stop-at {stop_at}); rerun with --resume to go on", err=True)
        raise typer.Exit(code=EXIT_DEADLINE) from None
    except LaunchFailedError as e:
        typer.echo(f"error: {e}", err=True)
        raise typer.Exit(code=e.returncode) from None
    if not reports_run():
        return  # one summary line per run, not one per rank
    info = run.read_info()
    typer.echo(f"{run.root}: {info['status']}, {info['timesteps_done']} steps, {info.get('wall_time_s', 0):.0f} s")


@app.command("evaluate")
@_user_errors
def evaluate_command(
    run: Annotated[Path, typer.Argument(help="Run directory written by bfc train.")],
    episodes: Annotated[int | None, typer.Option("--episodes", min=1, help="Episodes (default: trainer's).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the first evaluation episode.")] = 10_000,
    backend: Annotated[
        str | None,
        typer.Option("--backend", help="Physics backend replacing the run's (Go1 runs): mujoco or warp."),
    ] = None,
) -> None:
    """Deterministic rollouts of RUN's policy: energy, actuation coefficient, smoothness, violations."""
    from rich.table import Table

    from bfc.evaluate.batched import EVAL_LOG
    from bfc.evaluate.evaluate import evaluate_run

    summary = evaluate_run(run, episodes=episodes, seed=seed, backend=backend)
    table = Table(title=f"{run}: {summary['episodes']} deterministic episodes ({summary['model']})")
    table.add_column("metric")
    table.add_column("mean", justify="right")
    table.add_column("std", justify="right")
    for key, value in summary["mean"].items():
        if key in {"episode", "seed", "timesteps", "env", "wall_time"}:
            continue
        std = summary["std"][key]
        table.add_row(key, "-" if value is None else f"{value:.4g}", "-" if std is None else f"{std:.3g}")
    console = _console()
    console.print(table)
    if "stabilise" in summary:
        s = summary["stabilise"]
        console.print("energy to stabilise (sum |F xdot' tau|) by initial angle:")
        recovered = s.get("recovered") or [None] * len(s["angles"])  # older evals: not recorded
        for angle, energy, ok, up in zip(s["angles"], s["energy_abs"], s["stabilised"], recovered, strict=True):
            if up is False:
                note = "  (fell)"
            elif ok:
                note = ""
            else:
                note = "  (not stabilised; still up at the end)" if up else "  (not stabilised)"
            console.print(f"  {angle:+.3f} rad: {energy:8.3f} J{note}")
    if "tracking" in summary:
        t = summary["tracking"]
        quantity, unit = t.get("quantity", "forward_velocity"), t.get("unit", "m/s")
        console.print(
            f"tracking of {quantity.replace('_', ' ')} at fixed commands ({t['settle_s']:g} s to settle, "
            f"{t['duration_s']:g} s measured, tracks within {t['tolerance']:g} {unit}):"
        )
        for r in t["rows"]:
            verdict = "fell" if r["fell"] else "tracks" if r["tracks"] else "does not track"
            tracked = ", ".join(f"{x:.3f}" for x in r["tracked"])
            drift = "" if quantity == "forward_velocity" else f", v_x {r['mean_forward_velocity']:.3f} m/s"
            console.print(
                f"  command {','.join(f'{c:g}' for c in r['command'])}: {quantity.replace('_', ' ')} {tracked} "
                f"{unit}, error {r['matched_error']:.3f}{drift}, {r['energy_abs_per_step']:.3f} J per step ({verdict})"
            )
    console.print(f"written to {Path(run) / 'eval'}")
    log = Path(run) / EVAL_LOG
    if log.is_file():  # rsl-rl runs: what rsl-rl printed while the policy was rebuilt
        console.print(f"rsl-rl's messages: {log}")


def _parse_command(text: str) -> tuple[float, float, float]:
    """``--command vx,vy,yaw_rate`` as three floats.

    Raises:
        BfcError: Not three numbers.
    """
    try:
        parsed = tuple(float(x) for x in text.split(","))
    except ValueError:
        parsed = ()
    if len(parsed) != 3:
        raise BfcError(f"cannot read --command {text!r}", field="--command", fix="write vx,vy,yaw_rate, e.g. 0.5,0,0")
    return parsed  # type: ignore[return-value]


@app.command("render")
@_user_errors
def render_command(
    run_or_bundle: Annotated[Path, typer.Argument(help="Run directory (bfc train) or deploy bundle (bfc export).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The .mp4 file to write.")],
    command: Annotated[
        str | None, typer.Option("--command", help="vx,vy,yaw_rate of a Go1 velocity env (default 0.5,0,0).")
    ] = None,
    duration: Annotated[float, typer.Option("--duration", help="Seconds of video.")] = 10.0,
    fps: Annotated[float, typer.Option("--fps", help="Frames per second.")] = 30.0,
    width: Annotated[int, typer.Option("--width", help="Pixels (even).")] = 640,
    height: Annotated[int, typer.Option("--height", help="Pixels (even).")] = 360,
    force: Annotated[bool, typer.Option("--force", help="Replace -o if it exists.")] = False,
    seed: Annotated[int, typer.Option("--seed", help="Seed of a run's env (as bfc evaluate's).")] = 10_000,
) -> None:
    """Film RUN_OR_BUNDLE's policy (a bundle: on the deploy sim) with MuJoCo's offscreen renderer, as an H.264 MP4."""
    from bfc.render.render import render_video

    parsed = _parse_command(command) if command is not None else None
    result = render_video(
        run_or_bundle,
        output,
        command=parsed,
        duration_s=duration,
        fps=fps,
        width=width,
        height=height,
        force=force,
        seed=seed,
        echo=lambda line: typer.echo(line, err=True),
    )
    for line in result.lines():
        typer.echo(line)


_JobsOption = Annotated[
    int | None, typer.Option("--jobs", min=1, help="Local backend: runs trained in parallel (default 1).")
]
_BackendOption = Annotated[
    str, typer.Option("--backend", help="local (subprocesses here) | ray (Ray tasks, local instance or --address).")
]
_AddressOption = Annotated[
    str | None,
    typer.Option("--address", help="Ray: cluster address HOST:PORT, ray://HOST:PORT or auto (default: a local Ray)."),
]
_CpusOption = Annotated[
    float | None, typer.Option("--cpus-per-run", min=0.0, help="Ray: CPUs reserved per run (default 1).")
]
_GpusOption = Annotated[
    float | None, typer.Option("--gpus-per-run", min=0.0, help="Ray: GPUs reserved per run (default 0).")
]

_StopAtOption = Annotated[
    str | None,
    typer.Option(
        "--stop-at",
        help="ISO 8601 date and time (e.g. 2026-12-18T18:58, local time unless it has an offset) by which every "
        "training writes a checkpoint and stops, resumable: exit code 75, and rerunning the command goes on.",
    ),
]

_PendingOption = Annotated[
    bool,
    typer.Option(
        "--pending",
        help="Only print the runs still to train (one per line: run, status, steps done of asked) and exit 0 "
        "without training or writing anything; no output means a rerun only rewrites the report.",
    ),
]


def _comma_list(text: str) -> list[str]:
    """Split a comma-separated option ("a, b,,c") into its non-empty, stripped items."""
    return [item.strip() for item in text.split(",") if item.strip()]


def _echo_lines(lines: list[str]) -> None:
    for line in lines:
        typer.echo(line)


@app.command("compare")
@_user_errors
def compare_command(
    spec: Annotated[Path, typer.Argument(help="Spec YAML file with a trainer: section.")],
    seeds: Annotated[str, typer.Option("--seeds", help="Seeds, e.g. 0-4 or 0,2,5.")] = "0-4",
    variants: Annotated[
        str, typer.Option("--variants", help="Comma list of vanilla, quadratic (quad), exponential (exp), spec.")
    ] = "vanilla,quadratic,exponential",
    arm: Annotated[
        list[str] | None,
        typer.Option(
            "--arm",
            help="KERNEL=SPEC: train that kernel's variant from SPEC as written, at its own delta (a kernel "
            "variant of the compared spec keeps its delta.a); SPEC must differ from it only in the barriers' "
            "delta, gamma, weight and hdot. Repeatable.",
        ),
    ] = None,
    timesteps: Annotated[int | None, typer.Option("--timesteps", min=1, help="Budget per run.")] = None,
    jobs: _JobsOption = None,
    out: Annotated[Path | None, typer.Option("--out", help="Output directory (default: runs/compare-<spec>).")] = None,
    retries: Annotated[int, typer.Option("--retries", min=0, help="Retries of a failed run (it resumes).")] = 1,
    backend: _BackendOption = "local",
    address: _AddressOption = None,
    cpus_per_run: _CpusOption = None,
    gpus_per_run: _GpusOption = None,
    pending: _PendingOption = False,
    stop_at: _StopAtOption = None,
    report_variants: Annotated[
        str | None,
        typer.Option(
            "--report-variants",
            help="Draw the report over these variants (comma list) instead of --variants: each trained here or "
            "with runs in --out already, e.g. the vanilla runs of an earlier compare when this one trains only "
            "quadratic. Recorded in compare.json, so `bfc report` redraws the same.",
        ),
    ] = None,
) -> None:
    """Train vanilla and shaped variants of SPEC over seeds, then write report.md and plots."""
    from bfc.experiment.arms import parse_arms
    from bfc.experiment.compare import compare, parse_seeds
    from bfc.train.deadline import EXIT_DEADLINE, parse_stop_at

    out = out or Path("runs") / f"compare-{spec.stem}"
    variant_names = _comma_list(variants)
    arms = parse_arms(arm or [])
    if pending:
        from bfc.experiment.pending import compare_pending

        _echo_lines(compare_pending(spec, out, parse_seeds(seeds), variant_names, timesteps, arms))
        return
    results = compare(
        spec,
        out,
        seeds=parse_seeds(seeds),
        variants=variant_names,
        arms=arms,
        timesteps=timesteps,
        jobs=jobs,
        retries=retries,
        backend=backend,
        address=address,
        cpus_per_run=cpus_per_run,
        gpus_per_run=gpus_per_run,
        stop_at=parse_stop_at(stop_at) if stop_at is not None else None,
        progress=typer.echo,
        report_variants=_comma_list(report_variants) if report_variants is not None else None,
    )
    stopped = [k for k, code in results.items() if code == EXIT_DEADLINE]
    failed = [k for k, code in results.items() if code not in (0, EXIT_DEADLINE)]
    if failed:
        where = "see their train.log" if stopped else "marked in the report"
        typer.echo(f"{len(failed)} run(s) failed: {', '.join(failed)} ({where})", err=True)
    if stopped:
        typer.echo(f"{len(stopped)} run(s) stopped for the deadline: {', '.join(stopped)}; no report yet, rerun "
                   "the same command to resume them", err=True)  # fmt: skip
    if failed or stopped:
        raise typer.Exit(code=1 if failed else EXIT_DEADLINE)


@app.command("sweep")
@_user_errors
def sweep_command(
    spec: Annotated[Path, typer.Argument(help="Spec YAML file with a trainer: section.")],
    param: Annotated[
        list[str],
        typer.Option(
            "--param",
            help="KEY=V1,V2,... e.g. delta.a=0.01,0.1,1, hdot=analytic,difference or weight=0.1,auto (repeat for a "
            "grid).",
        ),
    ],
    seeds: Annotated[str, typer.Option("--seeds", help="Seeds of every point, e.g. 0 or 0-2.")] = "0",
    timesteps: Annotated[int | None, typer.Option("--timesteps", min=1, help="Budget per run.")] = None,
    jobs: _JobsOption = None,
    out: Annotated[Path | None, typer.Option("--out", help="Output directory (default: runs/sweep-<spec>).")] = None,
    metric: Annotated[
        str | None, typer.Option("--metric", help="Eval metric to rank by (default: return_vanilla, the task reward).")
    ] = None,
    minimize: Annotated[bool, typer.Option("--minimize", help="Lower metric is better (energy_abs, ...).")] = False,
    retries: Annotated[int, typer.Option("--retries", min=0, help="Retries of a failed run (it resumes).")] = 0,
    backend: _BackendOption = "local",
    address: _AddressOption = None,
    cpus_per_run: _CpusOption = None,
    gpus_per_run: _GpusOption = None,
    pending: _PendingOption = False,
    stop_at: _StopAtOption = None,
) -> None:
    """Grid search over barrier parameters: short trainings in parallel, a ranked table and a heat map."""
    from bfc.experiment.compare import parse_seeds
    from bfc.experiment.sweep import sweep
    from bfc.train.deadline import EXIT_DEADLINE, parse_stop_at

    out = out or Path("runs") / f"sweep-{spec.stem}"
    if pending:
        from bfc.experiment.pending import sweep_pending

        _echo_lines(sweep_pending(spec, out, param, parse_seeds(seeds), timesteps))
        return
    ranked = sweep(
        spec,
        out,
        params=param,
        seeds=parse_seeds(seeds),
        timesteps=timesteps,
        jobs=jobs,
        metric=metric,
        retries=retries,
        minimize=minimize,
        backend=backend,
        address=address,
        cpus_per_run=cpus_per_run,
        gpus_per_run=gpus_per_run,
        stop_at=parse_stop_at(stop_at) if stop_at is not None else None,
        progress=typer.echo,
    )
    stopped = [p["name"] for p in ranked if p.get("status") == "stopped"]
    if stopped:
        typer.echo(f"{len(stopped)} point(s) stopped for the deadline: {', '.join(stopped)}; no ranking yet, rerun "
                   "the same command to resume them", err=True)  # fmt: skip
        raise typer.Exit(code=EXIT_DEADLINE)
    best = next((p for p in ranked if p.get("rank") == 1), None)
    typer.echo(f"{len(ranked)} points; ranking in {out / 'ranking.md'}")
    if best is not None:
        typer.echo(f"best: {best.get('name', best)}")


@app.command("report")
@_user_errors
def report_command(
    directory: Annotated[Path, typer.Argument(help="Output directory of bfc compare.")],
    evaluate: Annotated[
        bool, typer.Option("--evaluate/--no-evaluate", help="Evaluate finished runs that have no evaluation yet.")
    ] = True,
    variants: Annotated[
        str | None,
        typer.Option(
            "--variants",
            help="Report these variants (comma list; each must have runs in DIRECTORY) instead of the ones the "
            "last bfc compare listed.",
        ),
    ] = None,
    seeds: Annotated[
        str | None, typer.Option("--seeds", help="Report these seeds (e.g. 0-4) instead of the listed ones.")
    ] = None,
) -> None:
    """Re-render report.md and the plots of a comparison from its runs, without training."""
    from bfc.experiment.compare import parse_seeds
    from bfc.experiment.report import write_report

    variant_names = _comma_list(variants) if variants is not None else None
    seed_list = parse_seeds(seeds) if seeds is not None else None
    typer.echo(f"written {write_report(directory, evaluate=evaluate, variants=variant_names, seeds=seed_list)}")


@app.command("export")
@_user_errors
def export_command(
    run: Annotated[Path, typer.Argument(help="Run directory of an rsl-rl Go1 training.")],
    formats: Annotated[str, typer.Option("--format", help="Comma list: torchscript, onnx.")] = "torchscript,onnx",
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Bundle directory (default RUN/deploy).")
    ] = None,
) -> None:
    """Export RUN's policy (normalizer folded in) as TorchScript and ONNX, with a manifest.json for deploy."""
    from bfc.deploy.export import export_run

    bundle = export_run(run, out_dir=output, formats=tuple(_comma_list(formats)))
    typer.echo(f"bundle written to {bundle}")


@deploy_app.command("go1")
@_user_errors
def deploy_go1_command(
    bundle: Annotated[Path, typer.Argument(help="Bundle directory from bfc export (or a run directory).")],
    backend: Annotated[str, typer.Option("--backend", help="sim | unitree | replay.")] = "sim",
    duration: Annotated[float, typer.Option("--duration", min=0.0, help="Seconds, start-up ramp included.")] = 10.0,
    command: Annotated[str, typer.Option("--command", help="vx,vy,yaw_rate command.")] = "0.5,0,0",
    yes_real_robot: Annotated[
        bool, typer.Option("--yes-real-robot", help="Confirm that commands go to a real Go1 (unitree backend).")
    ] = False,
    log: Annotated[
        Path | None,
        typer.Option("--log", help="Per-step log (.npz or .jsonl), or a directory: DIR/log.npz and DIR/summary.json."),
    ] = None,
    runtime: Annotated[str, typer.Option("--runtime", help="onnx | torchscript.")] = "onnx",
    allow_outside_training_range: Annotated[
        bool,
        typer.Option(
            "--allow-outside-training-range", help="Run a --command outside the range the policy was trained on."
        ),
    ] = False,
) -> None:
    """Run the bundle's policy on a Go1 at 50 Hz with barrier-based runtime safety."""
    from bfc.deploy.go1 import deploy_go1

    report = deploy_go1(
        bundle,
        backend=backend,
        duration_s=duration,
        command=_parse_command(command),
        yes_real_robot=yes_real_robot,
        log_path=log,
        runtime=runtime,
        allow_outside_training_range=allow_outside_training_range,
    )
    for line in report.lines():
        typer.echo(line)
    if report.trip is not None:
        raise typer.Exit(code=1)


@app.command("schema")
@_user_errors
def schema_command() -> None:
    """Print the JSON Schema of a spec file (for editor completion)."""
    from bfc.spec import spec_json_schema

    typer.echo(json.dumps(spec_json_schema(), indent=2))


@inspect_app.command("bounds")
@_user_errors
def inspect_bounds_command(
    model: Annotated[str, typer.Argument(help="A URDF path, an MJCF path, or a Gymnasium env id.")],
    compare: Annotated[
        str | None, typer.Option("--compare", help="A second source to show side by side, differences marked.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list, one object per joint.")] = False,
    keyframe: Annotated[str | None, typer.Option("--keyframe", help="MJCF keyframe for the nominal pose.")] = None,
    tol: Annotated[
        float,
        typer.Option(
            "--tol",
            help="--compare: values closer than this (rad or m) are equal; smaller deltas are shown, not counted.",
        ),
    ] = 1e-4,
) -> None:
    """Show the joint limits, nominal pose and observation indices of MODEL."""
    from bfc.robot import (
        compare_descriptions,
        descriptions_to_json,
        load_robot,
        render_bounds_table,
        render_comparison_table,
    )
    from bfc.robot.compare import check_tolerance

    check_tolerance(tol)  # before loading anything: a bad option is the cheapest error
    first = load_robot(model, keyframe=keyframe)
    if compare is None:
        if as_json:
            typer.echo(json.dumps(descriptions_to_json(first), indent=2))
        else:
            _console().print(render_bounds_table(first))
        return
    second = load_robot(compare)
    if as_json:
        rows = [row.to_dict() for row in compare_descriptions(first, second, tol)]
        typer.echo(json.dumps(rows, indent=2))
    else:
        _console().print(render_comparison_table(first, second, tol))


def _print_version(value: bool) -> None:
    if value:
        from bfc import __version__

        typer.echo(f"bfc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", help="Print the bfc version and exit.", callback=_print_version, is_eager=True),
    ] = False,
    allow_imports: Annotated[
        bool,
        typer.Option(
            "--allow-imports",
            help="Let files (specs, locks, trainer configs, deploy manifests) name Python code to import "
            "('module:function' kernels, rsl-rl class_name); only for files you trust.",
        ),
    ] = False,
) -> None:
    """Compile barrier-function reward shaping specs into env rewards."""
    if allow_imports:
        import os

        from bfc.trust import ENV_VAR

        os.environ[ENV_VAR] = "1"  # this process and the trainings it starts


def main() -> None:
    """Entry point of the ``bfc`` script."""
    app()


if __name__ == "__main__":
    main()
