"""Every command of ``results/queue.sh`` is one bfc accepts: a typo there would cost a session of training.

Each ``run NAME MINUTES ARGS...`` line is checked as far as it can be without training: the spec loads, the
variants exist, the seeds parse, and for ``sweep`` every grid point yields a valid spec. The script itself runs
against a stub Python to check what ``QUEUE_UNTIL`` starts and skips.
"""

import datetime
import math
import os
import re
import shlex
import shutil
import stat
import subprocess
from pathlib import Path

import pytest

from bfc.experiment.arms import check_arms
from bfc.experiment.compare import parse_seeds, plan_runs
from bfc.experiment.sweep_grid import grid_points, point_spec
from bfc.spec import load_spec
from bfc.train.config_check import parse_trainer
from bfc.train.variants import make_variant

REPO = Path(__file__).resolve().parents[1]
QUEUE = REPO / "results" / "queue.sh"


def _items() -> list[tuple[str, int, list[str]]]:
    """``(name, minutes, bfc args)`` of every queued item, in order."""
    text = QUEUE.read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if re.match(r"^run [a-z0-9.-]+ [0-9]+ (compare|sweep) ", line)]
    return [(words[1], int(words[2]), words[3:]) for words in (shlex.split(line) for line in lines)]


def _commands() -> list[tuple[str, list[str]]]:
    return [(name, args) for name, _, args in _items()]


def _options(args: list[str]) -> tuple[str, dict[str, list[str]]]:
    """The positional spec and the ``--option value`` pairs (repeated options keep every value)."""
    spec, options = args[1], {}
    for flag, value in zip(args[2::2], args[3::2], strict=True):
        options.setdefault(flag, []).append(value)
    return spec, options


def test_the_queue_has_commands_and_unique_names() -> None:
    names = [name for name, _ in _commands()]
    assert len(names) >= 5 and len(set(names)) == len(names)
    run_lines = [line for line in QUEUE.read_text(encoding="utf-8").splitlines() if line.startswith("run ")]
    assert len(run_lines) == len(names)  # no item escapes these checks by a name the pattern misses


@pytest.mark.parametrize(("name", "args"), _commands(), ids=[name for name, _ in _commands()])
def test_each_queued_command_is_valid(name: str, args: list[str], tmp_path: Path) -> None:
    spec, options = _options(args)
    loaded = load_spec(REPO / spec)
    parse_trainer(loaded.spec.trainer, str(loaded.path))
    seeds = parse_seeds(options["--seeds"][0])
    assert options["--jobs"] == ["2"] and options["--out"][0].startswith("$out/")  # into results/, two at a time
    if args[0] == "compare":
        variants = options["--variants"][0].split(",")
        arms = dict(arm.split("=", 1) for arm in options.get("--arm", []))
        arm_specs = check_arms(loaded, {kernel: REPO / path for kernel, path in arms.items()}, variants)
        plan_runs(tmp_path, variants, seeds, arm_specs)
        for variant in variants:
            make_variant(loaded, variant)
    else:
        for point in grid_points(options["--param"]):
            point_spec(loaded, point)


_THREE = ("vanilla", "quadratic", "exponential")
_GO1 = ("vanilla", "exponential")


@pytest.mark.parametrize(
    ("pattern", "done", "last_adds", "variants"),
    [
        (r"halfcheetah-ppo10m-", {("vanilla", 0)}, 2, _THREE),  # vanilla seed 0 is the recipe's probe, trained first
        (r"ant-ppo10m-", {("vanilla", 0)}, 2, _THREE),
        (r"halfcheetah-td3-150k-", set(), 1, _THREE),  # 15 runs: the last one trains alone
        (r"go1-velocity-cpu-seed\d$", {(v, s) for v in _GO1 for s in range(3)}, 2, _GO1),  # after the 3-seed item
        (r"go1-angle-seed\d$", set(), 2, _GO1),
        (r"go1-jump-seed\d$", set(), 2, _GO1),
    ],
)
def test_each_paired_item_adds_two_runs_and_the_last_is_the_whole_comparison(
    pattern: str, done: set[tuple[str, int]], last_adds: int, variants: tuple[str, ...]
) -> None:
    # Two new runs per item is what two cores finish together; the last item reports every run of the comparison.
    items = [(name, args) for name, args in _commands() if re.match(pattern, name)]
    assert items
    for i, (name, args) in enumerate(items):
        _, options = _options(args)
        runs = {(v, s) for v in options["--variants"][0].split(",") for s in parse_seeds(options["--seeds"][0])}
        assert len(runs - done) == (last_adds if i == len(items) - 1 else 2), name
        done = done | runs
    assert done == {(v, s) for v in variants for s in range(5)}
    _, last = _options(items[-1][1])
    assert last["--seeds"] == ["0-4"] and last["--variants"] == [",".join(variants)]


# The stub python: `... --pending` prints a pending run unless the command line holds a line of $QUEUE_DONE (then
# nothing: every run finished), or fails when $QUEUE_DONE is "fail"; where it holds a line of $QUEUE_PART, two runs
# stopped part-way (the slower with a quarter of its steps left); any other call is recorded in $QUEUE_CALLS, and
# exits 75 (bfc's code for trainings stopped by --stop-at) where the command line holds a line of $QUEUE_STOP. The
# first recorded call runs the shell script $QUEUE_HOOK, if given (e.g. a commit made while an item trains).
_STUB = """#!/bin/sh
case " $* " in
  *" --pending "*)
    [ "$QUEUE_DONE" = fail ] && exit 2
    [ -n "$QUEUE_DONE" ] && echo "$*" | grep -qF -f "$QUEUE_DONE" && exit 0
    if [ -n "$QUEUE_PART" ] && echo "$*" | grep -qF -f "$QUEUE_PART"; then
      echo "vanilla/seed_4: interrupted, resumes at 3686400 of 4915200 steps"
      echo "exponential/seed_4: running, resumes at 4423680 of 4915200 steps"
      exit 0
    fi
    echo "vanilla/seed_0: missing"; exit 0;;
esac
echo "$@" >> "$QUEUE_CALLS"
[ -n "$QUEUE_HOOK" ] && [ ! -e "$QUEUE_HOOK.ran" ] && { : > "$QUEUE_HOOK.ran"; sh "$QUEUE_HOOK" || exit 3; }
[ -n "$QUEUE_STOP" ] && echo "$*" | grep -qF -f "$QUEUE_STOP" && exit 75
exit 0
"""


def _run_queue(
    tmp_path: Path,
    until: str,
    slowdown: str | None = None,
    done: str | None = None,
    skip_finished: str | None = None,
    bin_dir: Path | None = None,
    part: str | None = None,
    extra_env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """queue.sh with a stub ``.venv/bin/python`` that records its arguments instead of training.

    ``done``: the file of command-line fragments whose items the stub's ``--pending`` calls finished, or "fail".
    ``skip_finished``: the value of ``QUEUE_SKIP_FINISHED`` (unset when None).
    ``bin_dir``: a directory put first on ``PATH`` (stub commands).
    ``part``: the file of command-line fragments whose items the stub's ``--pending`` calls stopped part-way.
    ``extra_env``: more variables (``QUEUE_CARRY``, ``QUEUE_STOP``: the fragments of items the stub stops with 3).
    ``repo`` (``tmp_path / "repo"``) may exist already, e.g. as a git checkout (see ``_git_checkout``).
    """
    repo = tmp_path / "repo"
    (repo / "results").mkdir(parents=True, exist_ok=True)
    stub = repo / ".venv" / "bin" / "python"
    stub.parent.mkdir(parents=True)
    stub.write_text(_STUB)
    stub.chmod(stub.stat().st_mode | stat.S_IEXEC)
    snapshot = tmp_path / "snapshot"
    (snapshot / "bfc").mkdir(parents=True)  # an existing snapshot: nothing is archived
    env = os.environ | {"BFC_REPO": str(repo), "QUEUE_UNTIL": until, "QUEUE_CALLS": str(tmp_path / "calls"),
                        "QUEUE_DONE": done or "", "QUEUE_PART": part or ""}  # fmt: skip
    for name in ("QUEUE_SLOWDOWN", "QUEUE_SKIP_FINISHED", "QUEUE_CARRY", "QUEUE_CARRY_MIN", "QUEUE_STOP",
                 "QUEUE_FOLLOW", "QUEUE_HOOK"):  # fmt: skip
        env.pop(name, None)
    env |= extra_env or {}
    if skip_finished is not None:
        env["QUEUE_SKIP_FINISHED"] = skip_finished
    if slowdown is not None:
        env["QUEUE_SLOWDOWN"] = slowdown
    if bin_dir is not None:
        env["PATH"] = f"{bin_dir}{os.pathsep}{env['PATH']}"
    return subprocess.run(["bash", str(QUEUE), str(snapshot)], env=env, capture_output=True, text=True, timeout=60)


def _expected_starts(deadline_min: int, slowdown: float) -> list[str]:
    """The items a deadline ``deadline_min`` away starts, each estimate times ``slowdown``, in order."""
    expected, skipped_outs = [], set()
    for name, minutes, args in _items():
        out = args[args.index("--out") + 1]
        if out in skipped_outs or math.ceil(minutes * slowdown) > deadline_min:
            skipped_outs.add(out)
            continue
        expected.append(name)
    return expected


def test_a_deadline_skips_what_would_not_finish_and_what_builds_on_it(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "+60 min")
    assert done.returncode == 0, done.stderr
    expected = _expected_starts(60, 1.0)
    started = re.findall(r"start ([a-z0-9.-]+) ", done.stdout)
    assert started == expected and 0 < len(started) < len(_items())
    calls = (tmp_path / "calls").read_text().splitlines()
    assert len(calls) == len(expected) and all(call.startswith("-m bfc.cli ") for call in calls)
    assert "skip go1-angle-seed1: it builds on a skipped item" in done.stdout


def test_an_unreadable_deadline_is_refused(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "half past never")
    assert done.returncode == 2 and "QUEUE_UNTIL" in done.stderr and not (tmp_path / "calls").exists()


def test_a_clock_time_already_past_means_tomorrow(tmp_path: Path) -> None:
    # "01:05" given at 22:15 is 01:05 tomorrow, so the deadline is about a day away and every item fits.
    past = (datetime.datetime.now() - datetime.timedelta(minutes=2)).strftime("%H:%M")
    done = _run_queue(tmp_path, past)
    assert done.returncode == 0, done.stderr
    started = re.findall(r"start ([a-z0-9.-]+) ", done.stdout)
    assert started == [name for name, _, _ in _items()] and "skip " not in done.stdout


def test_a_deadline_in_the_past_is_refused(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "2020-01-01 10:00")
    assert done.returncode == 2 and "in the past" in done.stderr and not (tmp_path / "calls").exists()


def test_outputs_go_through_the_snapshots_link_to_results(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "+60 min")
    assert done.returncode == 0, done.stderr
    link = tmp_path / "snapshot" / "results"
    assert link.is_symlink() and link.resolve() == (tmp_path / "repo" / "results").resolve()
    calls = (tmp_path / "calls").read_text().splitlines()
    assert calls and all(" --out results/" in call for call in calls)  # as typed at the repository root


def test_a_snapshot_with_its_own_results_is_refused(tmp_path: Path) -> None:
    (tmp_path / "snapshot" / "results").mkdir(parents=True)
    done = _run_queue(tmp_path, "+60 min")
    assert done.returncode == 2 and "is not a link" in done.stderr and not (tmp_path / "calls").exists()


def test_a_slowdown_scales_every_estimate(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "+100 min", slowdown="1.8")
    assert done.returncode == 0, done.stderr
    started = re.findall(r"start ([a-z0-9.-]+) ", done.stdout)
    assert started == _expected_starts(100, 1.8)
    assert started != _expected_starts(100, 1.0)  # the factor changed what runs
    assert "start halfcheetah-screen-vanilla (about 45 min)" in done.stdout  # 25 min x 1.8, shown as scaled


def test_each_end_says_how_long_the_item_took_against_its_estimate(tmp_path: Path) -> None:
    # A stub `date` whose `+%s` clock moves 10 minutes a call (every other form is the real date): an item reads it
    # once when it starts and once when it ends, so each takes 10 minutes by it.
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    real_date = shutil.which("date")
    (bin_dir / "date").write_text(
        "#!/bin/sh\n"
        f'[ "$*" = "+%s" ] || exec {real_date} "$@"\n'
        f"clock={tmp_path / 'clock'}\n"
        f'[ -f "$clock" ] || {real_date} +%s > "$clock"\n'
        'now=$(( $(cat "$clock") + 600 )); echo "$now" > "$clock"; echo "$now"\n'
    )
    (bin_dir / "date").chmod(0o755)
    done = _run_queue(tmp_path, "+100000 min", slowdown="1.8", bin_dir=bin_dir)
    assert done.returncode == 0, done.stderr
    ends = re.findall(
        r"end ([a-z0-9.-]+) \(exit 0\) after 10 min, ([0-9.]+) x its quiet-machine estimate of (\d+) min", done.stdout
    )
    assert [name for name, _, _ in ends] == [name for name, _, _ in _items()]
    for (_, ratio, estimate), (_, minutes, _) in zip(ends, _items(), strict=True):
        assert int(estimate) == minutes and float(ratio) == pytest.approx(10 / minutes, abs=0.005)  # not the 1.8x


@pytest.mark.parametrize("slowdown", ["0", "-1", "fast", "1.5x"])
def test_an_unreadable_slowdown_is_refused(tmp_path: Path, slowdown: str) -> None:
    done = _run_queue(tmp_path, "+60 min", slowdown=slowdown)
    assert done.returncode == 2 and "QUEUE_SLOWDOWN" in done.stderr and not (tmp_path / "calls").exists()


def _fragment(name: str) -> str:
    """The part of item ``name``'s bfc command line that tells it from every other item."""
    args = next(args for item, _, args in _items() if item == name)
    return " ".join(args[1 : args.index("--out")])  # the stub sees $out expanded; what comes before is verbatim


def test_a_finished_item_runs_past_the_deadline_and_does_not_skip_what_builds_on_it(tmp_path: Path) -> None:
    # go1-jump-seed0 (120 min) is finished; go1-jump-seed1 builds on it (same --out) and fits a 125-min deadline.
    names = [name for name, _, _ in _items()]
    minutes = dict((name, m) for name, m, _ in _items())
    assert names.index("go1-jump-seed0") < names.index("go1-jump-seed1") and minutes["go1-jump-seed0"] > 100
    done = tmp_path / "done"
    done.write_text(_fragment("go1-jump-seed0") + "\n", encoding="utf-8")
    ran = _run_queue(tmp_path, "+100 min", done=str(done))
    assert ran.returncode == 0, ran.stderr
    assert "go1-jump-seed0: every run has finished, so it runs despite the deadline" in ran.stdout
    started = re.findall(r"start ([a-z0-9.-]+) ", ran.stdout)
    assert "go1-jump-seed0" in started
    # go1-jump-seed1 still has runs to train, so the deadline decides it (120 > 100 min): skipped for its own
    # estimate, not because it "builds on a skipped item".
    assert "skip go1-jump-seed1: about 120 min" in ran.stdout

    failing = _run_queue(tmp_path / "failing", "+100 min", done="fail")  # e.g. a snapshot without --pending
    assert failing.returncode == 0, failing.stderr
    assert re.findall(r"start ([a-z0-9.-]+) ", failing.stdout) == _expected_starts(100, 1.0)


def test_an_item_stopped_part_way_is_estimated_for_the_steps_it_has_left(tmp_path: Path) -> None:
    # go1-velocity-cpu-seeds (95 min whole) has runs stopped at 75% and 90% of their steps: resumed side by side,
    # the slower sets the time, a quarter of 95 min = 24 min, which a 60-min deadline lets start. The next item
    # with its --out, go1-velocity-cpu-seed3, has runs missing (the stub's default) and still does not fit.
    minutes = dict((name, m) for name, m, _ in _items())
    assert minutes["go1-velocity-cpu-seeds"] == 95 and minutes["go1-velocity-cpu-seed3"] > 60
    part = tmp_path / "part"
    part.write_text(_fragment("go1-velocity-cpu-seeds") + "\n", encoding="utf-8")
    ran = _run_queue(tmp_path / "deadline", "+60 min", part=str(part))
    assert ran.returncode == 0, ran.stderr
    assert "start go1-velocity-cpu-seeds (about 24 min, 25% of its steps left)" in ran.stdout
    assert re.search(
        r"end go1-velocity-cpu-seeds \(exit 0\) after 0 min, 0.00 x its quiet-machine estimate of 24 min", ran.stdout
    )
    assert "skip go1-velocity-cpu-seed3: about 95 min, and the deadline" in ran.stdout
    assert "skip go1-velocity-cpu-seed4: it builds on a skipped item" in ran.stdout

    # Without a deadline --pending is asked only under QUEUE_SKIP_FINISHED=1, whose start line then says so too.
    far = (datetime.datetime.now() - datetime.timedelta(minutes=2)).strftime("%H:%M")
    skip = _run_queue(tmp_path / "skip", far, part=str(part), skip_finished="1")
    assert "start go1-velocity-cpu-seeds (about 24 min, 25% of its steps left)" in skip.stdout
    plain = _run_queue(tmp_path / "plain", far, part=str(part))
    assert "start go1-velocity-cpu-seeds (about 95 min)" in plain.stdout


def test_skip_finished_leaves_out_finished_items_and_runs_what_builds_on_them(tmp_path: Path) -> None:
    # go1-jump-seed0 is finished: with QUEUE_SKIP_FINISHED=1 it is not run at all (no report rewrite), and
    # go1-jump-seed1, with the same --out and runs left, still starts. Without a deadline every other item starts.
    done = tmp_path / "done"
    done.write_text(_fragment("go1-jump-seed0") + "\n", encoding="utf-8")
    far = (datetime.datetime.now() - datetime.timedelta(minutes=2)).strftime("%H:%M")  # about a day away
    ran = _run_queue(tmp_path / "skip", far, done=str(done), skip_finished="1")
    assert ran.returncode == 0, ran.stderr
    assert "skip go1-jump-seed0: every run has finished" in ran.stdout
    started = re.findall(r"start ([a-z0-9.-]+) ", ran.stdout)
    assert started == [name for name, _, _ in _items() if name != "go1-jump-seed0"]

    default = _run_queue(tmp_path / "default", far, done=str(done))  # unset: the finished item redraws its report
    assert re.findall(r"start ([a-z0-9.-]+) ", default.stdout) == [name for name, _, _ in _items()]

    failing = _run_queue(tmp_path / "failing", far, done="fail", skip_finished="1")  # a failed check: not finished
    assert re.findall(r"start ([a-z0-9.-]+) ", failing.stdout) == [name for name, _, _ in _items()]


@pytest.mark.parametrize("value", ["yes", "2", "true"])
def test_an_unreadable_skip_finished_is_refused(tmp_path: Path, value: str) -> None:
    done = _run_queue(tmp_path, "+60 min", skip_finished=value)
    assert done.returncode == 2 and "QUEUE_SKIP_FINISHED" in done.stderr and not (tmp_path / "calls").exists()


def test_carry_starts_what_would_not_end_gives_the_deadline_as_stop_at_and_ends_at_a_stop(tmp_path: Path) -> None:
    # QUEUE_CARRY=1: no item is skipped for its estimate; every command gets --stop-at the deadline; the first one
    # that exits 75 (its trainings stopped for it) ends the queue.
    stop = tmp_path / "stop"
    stop.write_text(_fragment("go1-jump-seed0") + "\n", encoding="utf-8")
    names = [name for name, _, _ in _items()]
    ran = _run_queue(tmp_path / "carry", "+100 min", extra_env={"QUEUE_CARRY": "1", "QUEUE_STOP": str(stop)})
    assert ran.returncode == 0, ran.stderr
    started = re.findall(r"start ([a-z0-9.-]+) ", ran.stdout)
    assert started == names[: names.index("go1-jump-seed0") + 1]
    assert started != _expected_starts(100, 1.0)  # the 120-min items started too
    calls = (tmp_path / "carry" / "calls").read_text().splitlines()
    stop_at = [re.search(r" --stop-at (\S+)$", call) for call in calls]
    assert len(calls) == len(started) and all(stop_at)
    deadline = datetime.datetime.fromisoformat(stop_at[0].group(1))
    left = (deadline - datetime.datetime.now().astimezone()).total_seconds()
    assert 95 * 60 < left <= 100 * 60
    assert re.search(r"carry go1-jump-seed0 after 0 min: its trainings stopped for the deadline", ran.stdout)
    assert f"skip {names[names.index('go1-jump-seed0') + 1]}: go1-jump-seed0 stopped for the deadline" in ran.stdout
    assert "end go1-jump-seed0" not in ran.stdout

    close = _run_queue(tmp_path / "close", "+5 min", extra_env={"QUEUE_CARRY": "1"})  # under QUEUE_CARRY_MIN
    assert re.findall(r"start ([a-z0-9.-]+) ", close.stdout) == _expected_starts(5, 1.0)
    assert "the deadline is 4 min away, under QUEUE_CARRY_MIN=10" in close.stdout


@pytest.mark.parametrize(
    ("until", "env", "message"),
    [
        ("", {"QUEUE_CARRY": "1"}, "QUEUE_CARRY=1 needs QUEUE_UNTIL"),
        ("+60 min", {"QUEUE_CARRY": "yes"}, "QUEUE_CARRY='yes'"),
        ("+60 min", {"QUEUE_CARRY": "1", "QUEUE_CARRY_MIN": "ten"}, "QUEUE_CARRY_MIN='ten'"),
    ],
)
def test_an_unreadable_carry_is_refused(tmp_path: Path, until: str, env: dict[str, str], message: str) -> None:
    done = _run_queue(tmp_path, until, extra_env=env)
    assert done.returncode == 2 and message in done.stderr and not (tmp_path / "calls").exists()


def _git(repo: Path, *args: str) -> str:
    env = os.environ | {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
                        "GIT_COMMITTER_EMAIL": "t@t"}  # fmt: skip
    return subprocess.run(["git", "-C", str(repo), *args], env=env, check=True, capture_output=True, text=True).stdout


def _git_checkout(tmp_path: Path) -> Path:
    """``tmp_path / "repo"``: a git checkout with the real queue.sh and what a snapshot archives, one commit."""
    repo = tmp_path / "repo"
    for path in ("bfc/__init__.py", "specs/x.yaml", "robots/x.xml", "pyproject.toml"):
        (repo / path).parent.mkdir(parents=True, exist_ok=True)
        (repo / path).write_text("", encoding="utf-8")
    (repo / "results").mkdir()
    shutil.copy(QUEUE, repo / "results" / "queue.sh")
    (repo / ".gitignore").write_text(".venv/\n", encoding="utf-8")
    _git(repo, "init", "-q")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-qm", "start")
    return repo


def _hook_committing(tmp_path: Path, queue_text: str) -> Path:
    """A ``QUEUE_HOOK`` script that commits ``queue_text`` as the checkout's results/queue.sh."""
    (tmp_path / "next-queue.sh").write_text(queue_text, encoding="utf-8")
    hook = tmp_path / "hook.sh"
    hook.write_text(
        f"set -e\ncp {tmp_path / 'next-queue.sh'} {tmp_path / 'repo' / 'results' / 'queue.sh'}\n"
        f"cd {tmp_path / 'repo'} && git -c user.name=t -c user.email=t@t commit -qam 'queue: one more item'\n",
        encoding="utf-8",
    )
    return hook


def test_follow_takes_up_a_commit_made_while_an_item_runs(tmp_path: Path) -> None:
    # QUEUE_FOLLOW=1: the first item's training commits a queue.sh with another item; before the next item the queue
    # makes a snapshot of the new HEAD and starts over from its queue.sh, with the same deadline.
    repo = _git_checkout(tmp_path)
    header = QUEUE.read_text(encoding="utf-8").split('\nout="results"\n')[0]
    item = 'run followed-item 1 compare specs/x.yaml --seeds 0 --variants vanilla --jobs 2 --out "$out/followed"'
    followed = f'{header}\nout="results"\n{item}\n'
    hook = _hook_committing(tmp_path, followed)
    ran = _run_queue(tmp_path, "+600 min", extra_env={"QUEUE_FOLLOW": "1", "QUEUE_HOOK": str(hook)})
    assert ran.returncode == 0, ran.stderr
    head = _git(repo, "rev-parse", "HEAD").strip()
    first = _items()[0][0]
    assert re.findall(r"start ([a-z0-9.-]+) ", ran.stdout) == [first, "followed-item"]
    assert f"follow {head}: the checkout moved on from " in ran.stdout
    calls = (tmp_path / "calls").read_text().splitlines()
    assert len(calls) == 2 and " --out results/followed" in calls[1]
    deadlines = re.findall(r"== items must end by (\S+)", ran.stdout)
    assert len(deadlines) == 2 and deadlines[0] == deadlines[1]
    snapshot = tmp_path / f"snapshot-{head[:12]}"
    assert (snapshot / "COMMIT").read_text().strip() == head and (snapshot / "bfc" / "__init__.py").is_file()
    assert (snapshot / "results").resolve() == (repo / "results").resolve()
    assert (tmp_path / "snapshot" / "bfc").is_dir()  # made by hand (no COMMIT), so not the queue's to remove


def test_follow_does_not_take_up_a_queue_that_does_not_parse(tmp_path: Path) -> None:
    _git_checkout(tmp_path)
    hook = _hook_committing(tmp_path, "run (\n")
    ran = _run_queue(tmp_path, "+600000 min", extra_env={"QUEUE_FOLLOW": "1", "QUEUE_HOOK": str(hook)})
    assert ran.returncode == 0, ran.stderr
    assert re.findall(r"start ([a-z0-9.-]+) ", ran.stdout) == [name for name, _, _ in _items()]
    assert ran.stdout.count("not following ") == 1 and "does not parse" in ran.stdout


def test_an_unreadable_follow_is_refused(tmp_path: Path) -> None:
    done = _run_queue(tmp_path, "+60 min", extra_env={"QUEUE_FOLLOW": "yes"})
    assert done.returncode == 2 and "QUEUE_FOLLOW='yes'" in done.stderr and not (tmp_path / "calls").exists()
