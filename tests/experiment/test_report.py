"""``bfc report``: the comparison table, relative numbers, CIs and plots, on hand-written fake runs."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bfc.experiment.report import (
    binned_curve,
    bootstrap_ratio,
    build_summary,
    compare_command_line,
    format_seeds,
    render_report_markdown,
    summary_json,
    write_report,
)

REPO = Path(__file__).resolve().parents[2]
BUDGET = 1000
PLOTS = ("curve_velocity.png", "terms.png", "violations.png")

# Walker-style fixture: velocity curve of each run = c * (k + 1) / 20 in bin k; eval actuation coefficient.
CURVE_C = {"vanilla": [1.0, 2.5, 3.5], "quadratic": [5.0, 7.0, 100.0], "exponential": [0.5, 0.6, 0.7]}
EVAL_AC = {"vanilla": [10.0, 12.0, 14.0], "quadratic": [6.0, 9.0, 1000.0], "exponential": [8.0, 10.0, 1.0]}
RUNNING = ("quadratic", 2)
MISSING = ("exponential", 2)


def _episode(t: int, velocity: float | None, ret: float) -> dict[str, Any]:
    return {
        "timesteps": t, "env": 0, "length": 50, "return_shaped": ret - 1.0, "return_vanilla": ret,
        "return_barrier": -1.0, "return_barrier/joints": -1.0, "energy": 100.0, "energy_abs": 120.0,
        "mean_velocity": velocity, "actuation_coefficient": None if velocity is None else 100.0 / velocity**2,
        "action_change": 0.1, "action_max": 1.0, "violation_fraction": 0.2, "max_excess": 0.01,
    }  # fmt: skip


def write_run(
    root: Path,
    variant: str,
    seed: int,
    curve: list[float],
    eval_mean: dict[str, float | None] | None,
    status: str = "finished",
    stabilise: dict[str, list] | None = None,
    velocity: bool = True,
    tracking: dict[str, Any] | None = None,
) -> None:
    """A run directory with 20 training episodes, one per curve bin (at its middle), and an eval summary."""
    root.mkdir(parents=True)
    done = BUDGET if status == "finished" else BUDGET // 2
    info = {
        "run_id": f"seed_{seed}", "env_id": "Fake-v0" if velocity else "CartPole-v1", "variant": variant,
        "seed": seed, "timesteps": BUDGET, "timesteps_done": done, "status": status, "wall_time_s": 12.0,
        "trainer": {"algo": "sb3.td3", "eval_episodes": 2}, "versions": {"bfc": "0.1.0", "numpy": np.__version__},
    }  # fmt: skip
    (root / "run.json").write_text(json.dumps(info))
    rows = [_episode(50 * k + 25, v if velocity else None, v) for k, v in enumerate(curve)]
    (root / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    if eval_mean is not None:
        mean = _episode(0, 1.0 if velocity else None, 10.0) | eval_mean
        summary: dict[str, Any] = {"episodes": 2, "seed": 10_000, "mean": mean, "std": {}, "per_episode": [mean]}
        if stabilise is not None:
            summary["stabilise"] = stabilise
        if tracking is not None:
            summary["tracking"] = tracking
        (root / "eval").mkdir()
        (root / "eval" / "summary.json").write_text(json.dumps(summary))


def write_compare(out: Path, variants: list[str], seeds: list[int]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    data = {"spec": "/specs/fake.yaml", "variants": variants, "seeds": seeds, "timesteps": BUDGET, "jobs": 2}
    (out / "compare.json").write_text(json.dumps(data))


def ramp(c: float) -> list[float]:
    return [c * (k + 1) / 20 for k in range(20)]


def make_walker_dir(out: Path) -> Path:
    """3 variants x 3 seeds; quadratic/seed_2 running (with numbers that would skew), exponential/seed_2 missing."""
    write_compare(out, list(CURVE_C), [0, 1, 2])
    for variant, cs in CURVE_C.items():
        for seed, c in enumerate(cs):
            if (variant, seed) == MISSING:
                continue
            status = "running" if (variant, seed) == RUNNING else "finished"
            ac = EVAL_AC[variant][seed]
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(c), {"actuation_coefficient": ac}, status)
    return out


@pytest.fixture
def walker_dir(tmp_path: Path) -> Path:
    return make_walker_dir(tmp_path / "cmp")


@pytest.fixture(scope="module")
def walker_report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """One report of the walker fixture, shared by the read-only tests (plots are the slow part)."""
    out = make_walker_dir(tmp_path_factory.mktemp("walker") / "cmp")
    write_report(out, evaluate=False)
    return out, json.loads((out / "summary.json").read_text())


def test_report_marks_unfinished_and_missing_seeds(walker_report: tuple[Path, dict[str, Any]]) -> None:
    out, summary = walker_report
    md = (out / "report.md").read_text()
    assert "# bfc comparison: Fake-v0, spec `fake.yaml`" in md
    assert "bfc compare /specs/fake.yaml --seeds 0-2 --variants vanilla,quadratic,exponential" in md
    assert f"--timesteps {BUDGET} --jobs 2 --out {out}" in md and f"bfc report {out}" in md
    quad_row = next(line for line in md.splitlines() if line.startswith("| quadratic | finished"))
    assert f"**running** {BUDGET // 2}/{BUDGET}" in quad_row and "| 2/3 |" in quad_row
    assert "**missing**" in next(line for line in md.splitlines() if line.startswith("| exponential | finished"))
    assert "| quadratic | 2 | **running** | 500/1,000 | – | – | run.json status running;" in md
    assert "| exponential | 2 | **missing** | 0/1,000 | – | – | never started |" in md
    assert "| numpy |" in md  # versions from run.json
    assert summary["runs"]["quadratic"]["2"]["state"] == "running"
    assert summary["runs"]["exponential"]["2"]["state"] == "missing"
    assert summary["table"]["quadratic"]["seeds_evaluated"] == [0, 1]
    assert summary["table"]["exponential"]["seeds_finished"] == [0, 1]


def test_relative_actuation_coefficient_is_ratio_of_seed_means(walker_report: tuple[Path, dict[str, Any]]) -> None:
    _, summary = walker_report
    assert summary["energy_metric"] == "actuation_coefficient"
    for variant, used in (("quadratic", [6.0, 9.0]), ("exponential", [8.0, 10.0])):
        rel = summary["table"][variant]["relative_actuation_coefficient"]
        assert rel["mean"] == pytest.approx(np.mean(used) / np.mean(EVAL_AC["vanilla"]))
        assert rel["ci_low"] <= rel["mean"] <= rel["ci_high"]
        assert rel["ci_low"] < rel["ci_high"]
        assert (rel["n"], rel["reference_n"]) == (2, 3)
    eval_ac = summary["table"]["vanilla"]["eval"]["actuation_coefficient"]
    assert eval_ac["per_seed"] == {"0": 10.0, "1": 12.0, "2": 14.0}
    assert eval_ac["mean"] == pytest.approx(12.0) and eval_ac["std"] == pytest.approx(2.0)


def test_report_is_reproducible(walker_report: tuple[Path, dict[str, Any]]) -> None:
    out, _ = walker_report
    again = build_summary(out, evaluate=False)  # same bootstrap seeds -> the same numbers, byte for byte
    assert summary_json(again) == (out / "summary.json").read_text()
    assert render_report_markdown(again) == (out / "report.md").read_text()


def test_the_barrier_return_stands_beside_the_task_return(tmp_path: Path) -> None:
    """The table shows how much the barrier weighs: its eval return per variant, next to the task's."""
    out = tmp_path / "cmp"
    write_compare(out, ["vanilla", "exponential"], [0, 1])
    barrier = {"vanilla": [30.0, 36.0], "exponential": [33.0, 35.0]}
    for variant, values in barrier.items():
        for seed, value in enumerate(values):
            mean = {"actuation_coefficient": 10.0, "return_vanilla": 6000.0, "return_barrier": value}
            if variant == "exponential" or seed == 1:  # vanilla seed 0's eval predates the field
                mean["barrier_share"] = value / 6000.0 * (1 + seed)
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(1.0), mean)
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["table"]["vanilla"]["eval"]["return_barrier"]["per_seed"] == {"0": 30.0, "1": 36.0}
    assert summary["table"]["exponential"]["eval"]["return_barrier"]["mean"] == pytest.approx(34.0)
    md = (out / "report.md").read_text()
    head = next(line for line in md.splitlines() if line.startswith("| variant | seeds (eval)"))
    cells = [c.strip() for c in head.strip("|").split("|")]
    column = cells.index("return (barrier)")
    assert cells[column - 1] == "return (vanilla)"
    row = next(line for line in md.splitlines() if line.startswith("| exponential | 2/2"))
    row_cells = [c.strip() for c in row.strip("|").split("|")]
    assert row_cells[column].startswith("34")
    assert "- Return (barrier): Σ r_BF over an eval episode" in md
    # Beside it, the per-step magnitude share; a run whose eval lacks the field is left out, and the cell says so.
    assert cells[column + 1] == "barrier share"
    assert row_cells[column + 1] == "0.0086 ± 0.0044"  # 33/6000 and 70/6000: mean 0.00858, std 0.00436
    vanilla_row = next(line for line in md.splitlines() if line.startswith("| vanilla | 2/2"))
    assert [c.strip() for c in vanilla_row.strip("|").split("|")][column + 1] == "0.012 (1 of 2 seeds)"  # 72/6000
    assert "- Barrier share: Σ |r_BF| / Σ |r_task| over an eval episode" in md


def test_the_barrier_share_over_training_is_reported_at_its_first_middle_and_last_bins(tmp_path: Path) -> None:
    """How far the barrier's weight drifts from what ``weight: auto`` set: its share of the task reward in training."""
    out = tmp_path / "cmp"
    write_compare(out, ["vanilla", "exponential"], [0, 1, 2])
    for variant in ("vanilla", "exponential"):
        for seed in range(3):
            root = out / variant / f"seed_{seed}"
            write_run(root, variant, seed, ramp(1.0), {"actuation_coefficient": 10.0})
            if variant == "vanilla" and seed == 2:
                continue  # trained before bfc recorded the share: its episodes lack it
            rows = [json.loads(line) for line in (root / "episodes.jsonl").read_text().splitlines()]
            for k, row in enumerate(rows):  # one episode per bin; the share falls as the policy learns
                row["barrier_share"] = (0.1 if variant == "exponential" else 0.2) * (1 + seed) / (k + 1)
            (root / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    curve = summary["curves"]["barrier_share"]["exponential"]
    assert curve["mean"][0] == pytest.approx(0.2) and curve["mean"][-1] == pytest.approx(0.2 / 20)  # 0.1, 0.2, 0.3
    assert summary["curves"]["barrier_share"]["vanilla"]["n"] == [2] * 20
    md = (out / "report.md").read_text().splitlines()
    assert "### Barrier share over training" in md
    assert "| variant | n | 0–50 steps | 450–500 steps | 950–1.0k steps |" in md
    rows = {line.split(" | ")[0]: line for line in md if line.startswith(("| vanilla | ", "| exponential | "))}
    cells = [c.strip() for c in rows["| exponential"].strip("|").split("|")]
    assert cells[:2] == ["exponential", "3"] and cells[2].startswith("0.20 [") and cells[4].startswith("0.01 [")
    cells = [c.strip() for c in rows["| vanilla"].strip("|").split("|")]
    assert cells[:3] == ["vanilla", "2", "0.30 [0.20, 0.40]"]  # 0.2 and 0.4; vanilla seed 2 left out, not a 0


def test_a_report_over_runs_that_predate_the_barrier_share_has_no_share_section(
    walker_report: tuple[Path, dict[str, Any]],
) -> None:
    out, summary = walker_report
    assert all(not any(math.isfinite(m) for m in c["mean"] if m is not None)
               for c in summary["curves"]["barrier_share"].values())  # fmt: skip
    assert "### Barrier share over training" not in (out / "report.md").read_text()


def test_time_to_fractions_of_vanillas_final_on_scripted_curves(walker_report: tuple[Path, dict[str, Any]]) -> None:
    out, summary = walker_report
    # Vanilla's final value = last bin of its mean curve = (1 + 2.5 + 3.5) / 3 = 7/3; targets 50% and 80% of it.
    # Run curves are c (k + 1) / 20 in bin k, which ends at 50 (k + 1) steps.
    assert summary["targets"]["0.5"] == pytest.approx(7 / 6) and summary["targets"]["0.8"] == pytest.approx(28 / 15)
    assert summary["curve_metric"] == "mean_velocity" and summary["curve_source"] == "training episodes"
    runs = summary["runs"]
    # vanilla: c=1 never reaches 7/6; c=2.5 first at k+1=10 (1.25); c=3.5 at k+1=7 (1.225). 80%: 15 and 11.
    assert [runs["vanilla"][k]["time_to_target"]["0.5"] for k in "012"] == [None, 500.0, 350.0]
    assert [runs["vanilla"][k]["time_to_target"]["0.8"] for k in "012"] == [None, 750.0, 550.0]
    # quadratic: c=5 at k+1=5, c=7 at k+1=4 (80%: 8 and 6); the running seed (c=100) does not count.
    assert [runs["quadratic"][k]["time_to_target"]["0.5"] for k in "01"] == [250.0, 200.0]
    half = summary["table"]["quadratic"]["time_to_target"]["0.5"]
    assert half["relative"]["mean"] == pytest.approx((250 + 200) / 2 / ((500 + 350) / 2))
    assert half["relative"]["ci_low"] <= half["relative"]["mean"] <= half["relative"]["ci_high"]
    assert (half["reached"], half["n"], half["relative"]["reference_reached"]) == (2, 2, 2)
    late = summary["table"]["quadratic"]["time_to_target"]["0.8"]
    assert late["relative"]["mean"] == pytest.approx((400 + 300) / 2 / ((750 + 550) / 2))
    never = summary["table"]["exponential"]["time_to_target"]["0.5"]
    assert never["reached"] == 0 and never["relative"]["mean"] is None
    md = (out / "report.md").read_text()
    exp_row = next(line for line in md.splitlines() if line.startswith("| exponential | 2/3"))
    assert "not reached (0/2; vanilla 2/3)" in exp_row


def test_the_report_lists_each_runs_time_to_target_against_the_same_seeds_vanilla(
    walker_report: tuple[Path, dict[str, Any]],
) -> None:
    out, _ = walker_report
    md = (out / "report.md").read_text()
    assert "### Time to target per seed (`mean_velocity`)" in md
    assert "| variant | target | seed 0 | seed 1 | seed 2 | before / same / after its seed's vanilla |" in md
    # Times as in the test above; a seed neither run reached counts as the same, one only vanilla reached as after.
    for row in ("| vanilla | 50% | not reached | 500 | 350 | – |",
                "| quadratic | 50% | 250 | 200 | – | 2 / 0 / 0 |",  # seed 2 is still running
                "| exponential | 50% | not reached | not reached | – | 0 / 1 / 1 |",
                "| vanilla | 80% | not reached | 750 | 550 | – |",
                "| quadratic | 80% | 400 | 300 | – | 2 / 0 / 0 |"):  # fmt: skip
        assert row in md.splitlines()


def test_plots_exist(walker_report: tuple[Path, dict[str, Any]]) -> None:
    out, _ = walker_report
    md = (out / "report.md").read_text()
    for name in (*PLOTS, "energy_vs_velocity.png"):
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 1000
        assert f"]({name})" in md
    assert not (out / "energy_to_stabilise.png").exists()
    assert not list(out.glob(".*.tmp"))


def test_cartpole_uses_energy_to_stabilise(tmp_path: Path) -> None:
    out = tmp_path / "cp"
    write_compare(out, ["vanilla", "quadratic"], [0, 1])
    angles = [-0.1, 0.0, 0.1]
    stabilise = {
        "vanilla": [([2.0, 4.0, 100.0], [True, True, False]), ([4.0, 6.0, 8.0], [True, True, True])],
        "quadratic": [([1.0, 2.0, 3.0], [True, True, True]), ([1.0, 1.0, 50.0], [True, True, False])],
    }
    for variant, runs in stabilise.items():
        for seed, (energy, ok) in enumerate(runs):
            st = {"angles": angles, "energy": energy, "energy_abs": energy, "steps": [10] * 3, "stabilised": ok}
            root = out / variant / f"seed_{seed}"
            write_run(root, variant, seed, ramp(400.0 + seed), {}, stabilise=st, velocity=False)
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    assert not summary["has_velocity"] and summary["curve_metric"] == "return_vanilla"
    assert summary["energy_metric"] == "energy_to_stabilise"
    assert "relative_actuation_coefficient" not in summary["table"]["quadratic"]
    rel = summary["table"]["quadratic"]["relative_energy_to_stabilise"]
    assert rel["mean"] == pytest.approx(((2.0 + 1.0) / 2) / ((3.0 + 6.0) / 2))  # mean over stabilised angles
    assert rel["ci_low"] <= rel["mean"] <= rel["ci_high"]
    assert summary["table"]["vanilla"]["eval"]["energy_to_stabilise"]["per_seed"] == {"0": 3.0, "1": 6.0}
    assert summary["stabilise"]["vanilla"]["stabilised"] == [2, 2, 1]
    assert summary["stabilise"]["vanilla"]["mean"] == pytest.approx([3.0, 5.0, 8.0])
    assert (out / "energy_to_stabilise.png").stat().st_size > 1000
    assert not (out / "energy_vs_velocity.png").exists()
    # New headline: only the starts every run of both variants stabilised (-0.1 and 0.0), every start counted.
    starts = summary["paper"]["stabilised_starts"]
    assert starts["vanilla"]["stabilised"] == 5 and starts["vanilla"]["starts"] == 6 and starts["vanilla"]["runs"] == 2
    assert starts["quadratic"]["common_angles"] == [-0.1, 0.0]
    head = summary["table"]["quadratic"]["headline"]
    assert head["mean"] == pytest.approx(((1.5 + 1.0) / 2) / ((3.0 + 5.0) / 2)) and head["common_starts"] == 2
    md = (out / "report.md").read_text()
    assert "rel. energy to stabilise, common starts" in md and "no forward velocity" in md
    assert "| 5/6 = 83% (2) |" in md


def test_a_run_that_stabilised_nothing_leaves_no_common_start_and_is_counted(tmp_path: Path) -> None:
    out = tmp_path / "cp"
    write_compare(out, ["vanilla", "quadratic"], [0, 1])
    angles = [-0.1, 0.0, 0.1]
    runs = {"vanilla": [[True] * 3, [True] * 3], "quadratic": [[True] * 3, [False] * 3]}
    for variant, oks in runs.items():
        for seed, ok in enumerate(oks):
            st = {"angles": angles, "energy": [1.0] * 3, "energy_abs": [1.0] * 3, "steps": [10] * 3, "stabilised": ok}
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(400.0), {}, stabilise=st, velocity=False)
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    quad = summary["paper"]["stabilised_starts"]["quadratic"]
    assert (quad["stabilised"], quad["starts"], quad["runs"], quad["common_angles"]) == (3, 6, 2, [])
    assert summary["table"]["quadratic"]["headline"]["mean"] is None
    # Labelled beside it: the same over the runs that stabilised something (quadratic seed 0, both vanilla runs).
    learned = quad["relative_energy_learned"]
    assert quad["common_angles_learned"] == angles and (learned["n"], learned["reference_n"]) == (1, 2)
    assert learned["mean"] == pytest.approx(1.0)
    assert quad["relative_window_energy_learned"] is None  # these evals carry no recovered flags
    md = (out / "report.md").read_text()
    assert "no start stabilised by every run of both" in md and "3/6 = 50% (2)" in md
    assert ("over only the runs that stabilised at least one start (quadratic 1, vanilla 2), energy to stabilise "
            "over the 3 start(s) every one of them stabilised, quadratic / vanilla: 1.00 [") in md  # fmt: skip


def test_recovered_starts_compare_the_window_energy_where_few_starts_stabilise(tmp_path: Path) -> None:
    out = tmp_path / "cp"
    write_compare(out, ["vanilla", "quadratic"], [0, 1])
    angles = [-0.2, 0.0, 0.2]
    # vanilla keeps the pole up from every start of run 0 and from -0.2 and 0 of run 1, stabilising only 0;
    # quadratic recovers everything and stabilises everything.
    runs = {
        "vanilla": [([False, True, False], [True, True, True], [10.0, 2.0, 12.0]),
                    ([False, True, False], [True, True, False], [14.0, 2.0, 3.0])],
        "quadratic": [([True] * 3, [True] * 3, [5.0, 1.0, 6.0]), ([True] * 3, [True] * 3, [7.0, 1.0, 6.0])],
    }  # fmt: skip
    for variant, seeds in runs.items():
        for seed, (ok, up, window) in enumerate(seeds):
            st = {"angles": angles, "energy": [1.0] * 3, "energy_abs": [1.0] * 3, "steps": [10] * 3,
                  "stabilised": ok, "recovered": up, "energy_abs_window": window}  # fmt: skip
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(400.0), {}, stabilise=st, velocity=False)
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    starts = summary["paper"]["stabilised_starts"]
    assert starts["vanilla"]["recovered"] == 5 and starts["vanilla"]["recovered_angle"] == [0.2, 0.0]
    assert starts["vanilla"]["stabilised_angle"] == [0.0, 0.0]
    quad = starts["quadratic"]
    assert quad["common_angles"] == [0.0] and quad["common_recovered_angles"] == [-0.2, 0.0]
    # Over -0.2 and 0: quadratic's runs spend (5 + 1) / 2 and (7 + 1) / 2, vanilla's (10 + 2) / 2 and (14 + 2) / 2.
    window = quad["relative_window_energy"]
    assert window["mean"] == pytest.approx((3.0 + 4.0) / 2 / ((6.0 + 8.0) / 2))
    assert quad["relative_window_energy_learned"] is None and quad["relative_energy_learned"] is None  # none dropped
    assert window["ci_low"] <= window["mean"] <= window["ci_high"]
    md = (out / "report.md").read_text()
    assert "- vanilla: per run, the largest start angle up to which every start stabilised: 0°, 0°; recovered" in md
    assert "11°, 0°; starts recovered 5/6." in md
    assert "over the 2 start(s) every run of both recovered, quadratic / vanilla: 0.50 [" in md


def test_older_evals_without_recovered_flags_leave_the_window_comparison_out(tmp_path: Path) -> None:
    out = tmp_path / "cp"
    write_compare(out, ["vanilla", "quadratic"], [0])
    for variant in ("vanilla", "quadratic"):
        st = {"angles": [0.0], "energy": [1.0], "energy_abs": [1.0], "steps": [10], "stabilised": [True]}
        write_run(out / variant / "seed_0", variant, 0, ramp(400.0), {}, stabilise=st, velocity=False)
    write_report(out, evaluate=False)
    quad = json.loads((out / "summary.json").read_text())["paper"]["stabilised_starts"]["quadratic"]
    assert quad["recovered"] is None and quad["recovered_angle"] is None and quad["common_recovered_angles"] == []
    assert quad["relative_window_energy"]["mean"] is None and quad["relative_energy"]["mean"] == pytest.approx(1.0)
    assert "recovered" not in (out / "report.md").read_text().split("## Plots")[0].split("## Results")[1]


def test_failed_and_unevaluated_runs_are_marked(walker_dir: Path) -> None:
    (walker_dir / "vanilla" / "seed_0" / "eval" / "summary.json").unlink()  # finished, no model: evaluation fails
    failed = walker_dir / "exponential" / "seed_2"
    failed.mkdir(parents=True)
    (failed / "train.log").write_text("--- 2026 bfc train ...\nerror: spec.yaml: something broke. Fix: fix it\n")
    write_report(walker_dir, evaluate=True)
    summary = json.loads((walker_dir / "summary.json").read_text())
    vanilla0 = summary["runs"]["vanilla"]["0"]
    assert vanilla0["state"] == "finished" and not vanilla0["evaluated"]
    assert vanilla0["eval_note"].startswith("evaluation failed")
    assert summary["runs"]["exponential"]["2"]["state"] == "failed"
    rel = summary["table"]["quadratic"]["relative_actuation_coefficient"]
    assert rel["mean"] == pytest.approx(7.5 / 13.0) and rel["reference_n"] == 2  # vanilla seeds 1, 2 only
    md = (walker_dir / "report.md").read_text()
    assert "`vanilla/seed_0`: finished, evaluation failed" in md
    assert "| exponential | 2 | **failed** | 0/1,000 | – | – | spec.yaml: something broke" in md
    assert "finished, **not evaluated**" in md and "**failed**" in md


def test_recorded_exit_codes_mark_runs_failed(walker_dir: Path) -> None:
    """A run killed for good (non-zero exit after its retries) still says running in run.json: failed, not running."""
    data = json.loads((walker_dir / "compare.json").read_text())
    data["results"] = {"quadratic/seed_2": {"exit_code": -9, "attempts": 2, "error": None},
                       "vanilla/seed_1": {"exit_code": 0, "attempts": 1, "error": None}}  # fmt: skip
    (walker_dir / "compare.json").write_text(json.dumps(data))
    write_report(walker_dir, evaluate=False)
    summary = json.loads((walker_dir / "summary.json").read_text())
    quad2 = summary["runs"]["quadratic"]["2"]
    assert quad2["state"] == "failed" and quad2["exit_code"] == -9 and quad2["attempts"] == 2
    assert summary["runs"]["vanilla"]["1"]["state"] == "finished"
    assert summary["table"]["quadratic"]["seeds_finished"] == [0, 1]
    md = (walker_dir / "report.md").read_text()
    row = "| quadratic | 2 | **failed** | 500/1,000 | -9 | 2 | exit -9 after 2 attempt(s): run.json status running"
    assert row in md


def test_binned_curve_forward_fills_and_clips() -> None:
    curve = binned_curve(np.array([5, 6, 95, 120]), np.array([1.0, 3.0, np.nan, 7.0]), budget=100, n_bins=4)
    assert curve.tolist() == [2.0, 2.0, 2.0, 7.0]  # bin 1-3 empty/NaN -> filled; 120 > budget -> last bin
    assert math.isnan(binned_curve(np.array([80]), np.array([1.0]), budget=100, n_bins=4)[0])


def test_bootstrap_ratio_is_seeded() -> None:
    a, b = np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.0, np.nan])
    first = bootstrap_ratio(a, b, np.random.default_rng(0))
    assert first == bootstrap_ratio(a, b, np.random.default_rng(0))
    assert first[0] == pytest.approx(2.0 / 3.0) and first[1] <= first[0] <= first[2]
    assert all(math.isnan(x) for x in bootstrap_ratio(a, np.array([]), np.random.default_rng(0)))


def test_command_reconstruction() -> None:
    assert format_seeds([0, 1, 2, 9]) == "0-2,9" and format_seeds([4]) == "4"
    cmd = compare_command_line({"spec": "/a b/s.yaml", "variants": ["vanilla", "exponential"], "seeds": [0, 1],
                           "timesteps": None, "jobs": 1}, Path("out"))  # fmt: skip
    assert cmd == "bfc compare '/a b/s.yaml' --seeds 0,1 --variants vanilla,exponential --jobs 1 --out out"
    ray = {
        "spec": "s.yaml",
        "variants": ["vanilla"],
        "seeds": [0],
        "timesteps": 64,
        "jobs": None,
        "backend": "ray",
        "executor": {"backend": "ray", "address": "10.0.0.5:6379", "cpus_per_run": 2.0, "gpus_per_run": 0.5},
    }
    assert compare_command_line(ray, Path("out")) == ("bfc compare s.yaml --seeds 0 --variants vanilla --timesteps 64 "
                                                 "--backend ray --address 10.0.0.5:6379 --cpus-per-run 2 "
                                                 "--gpus-per-run 0.5 --out out")  # fmt: skip


def _finished_per_variant(root: Path) -> bool:
    try:
        variants = json.loads((root / "compare.json").read_text())["variants"]
    except (OSError, ValueError, KeyError):
        return False
    for variant in variants:
        infos = [json.loads(p.read_text()) for p in (root / variant).glob("seed_*/run.json")]
        if not any(info.get("status") == "finished" for info in infos):
            return False
    return True


def test_report_on_copy_of_real_cartpole_results(tmp_path: Path) -> None:
    source = REPO / "results" / "cartpole"
    if not source.is_dir() or not _finished_per_variant(source):
        pytest.skip("results/cartpole has no finished run for every variant")
    out = tmp_path / "cartpole"
    # final/ is copied: a "finished" run.json without its final policy now reads as interrupted.
    shutil.copytree(source, out, ignore=shutil.ignore_patterns("checkpoints", "tb", "*.tmp"))
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_id"] == "CartPole-v1" and not summary["has_velocity"]
    for variant in summary["variants"]:
        assert summary["table"][variant]["seeds_finished"], variant
        assert any(s is not None for s in summary["curves"]["return_vanilla"][variant]["mean"])
    md = (out / "report.md").read_text()
    assert "energy_to_stabilise.png" in md
    for name in (*PLOTS, "energy_to_stabilise.png"):
        assert (out / name).stat().st_size > 1000


def test_env_without_velocity_or_stabilise_compares_energy_per_step(tmp_path: Path) -> None:
    """Go1-style: no velocity, no stabilise; a vanilla that falls early spends less per episode, more per step."""
    out = tmp_path / "go1"
    write_compare(out, ["vanilla", "exponential"], [0, 1])
    lengths = {"vanilla": [200, 400], "exponential": [1000, 1000]}
    energies = {"vanilla": [60.0, 80.0], "exponential": [80.0, 100.0]}
    for variant in lengths:
        for seed in (0, 1):
            mean = {"energy_abs": energies[variant][seed], "length": lengths[variant][seed]}
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(1.0), mean, velocity=False)
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "energy" and summary["energy_metric"] == "energy_abs_per_step"
    per_step = {v: np.mean([e / n for e, n in zip(energies[v], lengths[v], strict=True)]) for v in lengths}
    relative = summary["table"]["exponential"]["relative_energy_per_step"]
    assert relative["mean"] == pytest.approx(per_step["exponential"] / per_step["vanilla"])
    assert (out / "energy_vs_return.png").stat().st_size > 0
    assert "rel. energy per step (abs)" in (out / "report.md").read_text()


def _tracking(energy_at: dict[float, float | None]) -> dict[str, Any]:
    """A tracking section: ``None`` energy marks a command the run falls at."""
    rows = [{"command": [vx, 0.0, 0.0], "tracks": e is not None, "fell": e is None, "steps": 500,
             "energy_abs_per_step": 9.0 if e is None else e, "mean_forward_velocity": vx, "tracking_error_vx": 0.05,
             "energy_per_meter": 1.0, "action_change": 0.1, "action_max": 2.0, "violation_fraction": 0.0}
            for vx, e in energy_at.items()]  # fmt: skip
    return {"settle_s": 2.0, "duration_s": 10.0, "tolerance": 0.15, "rows": rows}


def test_go1_runs_with_a_tracking_section_lead_with_energy_at_matched_tracking(tmp_path: Path) -> None:
    out = tmp_path / "go1"
    write_compare(out, ["vanilla", "exponential"], [0, 1])
    energy = {"vanilla": [{0.5: 1.0, 1.0: 2.0}, {0.5: 1.0, 1.0: 2.0}],
              "exponential": [{0.5: 0.7, 1.0: 1.6}, {0.5: 0.9, 1.0: None}]}  # fmt: skip
    for variant, runs in energy.items():
        for seed, at in enumerate(runs):
            mean = {"energy_abs": 100.0, "length": 1000}
            write_run(out / variant / f"seed_{seed}", variant, seed, ramp(1.0), mean, velocity=False,
                      tracking=_tracking(at))  # fmt: skip
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    headline = summary["table"]["exponential"]["headline"]
    assert headline["mean"] == pytest.approx(np.mean([0.8 / 1.0, 1.6 / 2.0]))  # the fallen run is left out at 1.0
    assert "matched tracking" in headline["what"]
    cell = summary["paper"]["matched_tracking"]["variants"]["exponential"]["commands"]["1,0,0"]
    assert cell["tracking"] == 1 and cell["fell"] == 1
    report = (out / "report.md").read_text()
    assert "rel. energy per step at matched tracking" in report and "| exponential | 1,0,0 | 1/2 (1) |" in report


def test_an_attitude_tracking_report_names_its_quantity_and_unit(tmp_path: Path) -> None:
    out = tmp_path / "angle"
    write_compare(out, ["vanilla", "exponential"], [0])
    for variant, energy in (("vanilla", 2.0), ("exponential", 1.5)):
        rows = [{"command": [0.2, 0.0, 0.0], "tracks": True, "fell": False, "steps": 500, "matched_error": 0.04,
                 "tracked": [0.17, 0.01], "energy_abs_per_step": energy, "mean_forward_velocity": 0.01,
                 "energy_per_meter": None, "action_change": 0.1, "action_max": 2.0,
                 "violation_fraction": 0.0}]  # fmt: skip
        tracking = {"quantity": "attitude", "unit": "rad", "settle_s": 2.0, "duration_s": 10.0, "tolerance": 0.1,
                    "rows": rows}  # fmt: skip
        write_run(out / variant / "seed_0", variant, 0, ramp(1.0), {"energy_abs": 100.0, "length": 1000},
                  velocity=False, tracking=tracking)  # fmt: skip
    write_report(out, evaluate=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["table"]["exponential"]["headline"]["mean"] == pytest.approx(0.75)
    report = (out / "report.md").read_text()
    assert "(roll, pitch) (rad)" in report and "≤ 0.10 rad" in report and "| 0.17, 0.01 | 0.04 |" in report


def test_committed_runs_evaluated_before_their_policy_was_dropped_still_count(tmp_path: Path) -> None:
    source = REPO / "results" / "halfcheetah"
    if not source.is_dir():
        pytest.skip("no results/halfcheetah")
    out = tmp_path / "hc"
    shutil.copytree(source, out, ignore=shutil.ignore_patterns("tb", "*.png"))
    assert not (out / "vanilla" / "seed_0" / "final").exists()  # the committed results keep evaluations only
    (out / "vanilla" / "seed_1" / "eval" / "summary.json").unlink()  # this one has nothing to show for it
    summary = build_summary(out, evaluate=False)
    runs = summary["runs"]["vanilla"]
    assert runs["0"]["state"] == "finished" and "final policy not kept" in runs["0"]["detail"]
    assert runs["1"]["state"] != "finished"
    assert summary["table"]["vanilla"]["seeds_finished"] == [0, 2, 3, 4]


def test_recovered_angle_stops_at_the_first_failed_start_outwards() -> None:
    from bfc.experiment.paper_metrics import recovered_angle

    angles = [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
    assert recovered_angle(angles, [True] * 7) == pytest.approx(0.3)
    assert recovered_angle(angles, [True, True, True, True, True, False, True]) == pytest.approx(0.1)  # 0.3 ignored
    assert recovered_angle(angles, [True, True, True, False, True, True, True]) == 0.0


def test_a_report_can_be_drawn_over_runs_the_last_compare_did_not_list(walker_dir: Path) -> None:
    """A comparison grown in steps: the last compare listed vanilla seeds 0-1; quadratic runs are on disk too."""
    write_compare(walker_dir, ["vanilla"], [0, 1])
    listed = (walker_dir / "compare.json").read_text()
    run_json = walker_dir / "quadratic" / "seed_0" / "run.json"
    run_json.write_text(json.dumps(json.loads(run_json.read_text()) | {"spec_file": "/elsewhere/fake-quad.yaml"}))
    s = build_summary(walker_dir, evaluate=False, variants=["vanilla", "quad"], seeds=[0, 1, 2])
    assert s["variants"] == ["vanilla", "quadratic"] and s["seeds"] == [0, 1, 2]
    # The quadratic numbers are those of the full fixture's report: seed 2 is still running, so seeds 0-1 count.
    rel = s["table"]["quadratic"]["relative_actuation_coefficient"]
    assert rel["mean"] == pytest.approx(np.mean(EVAL_AC["quadratic"][:2]) / np.mean(EVAL_AC["vanilla"]))
    # The command shown is the compare that was run, and the report command carries the selection.
    assert "--seeds 0,1 --variants vanilla " in s["command"]
    text = render_report_markdown(s)
    assert f"bfc report {s['dir']} --variants vanilla,quadratic --seeds 0-2" in text
    assert "listed variants vanilla, seeds 0,1; the quadratic runs trained from `fake-quad.yaml`" in text
    assert (walker_dir / "compare.json").read_text() == listed


def test_a_report_without_a_selection_says_nothing_about_one(walker_report: tuple[Path, dict[str, Any]]) -> None:
    out, summary = walker_report
    text = (out / "report.md").read_text()
    assert "Selection:" not in text and "selection" not in summary["compare"]
    assert f"\nbfc report {summary['dir']}\n" in text


@pytest.mark.parametrize("variant", ["nope", "..", "../cmp", "seed_0"])
def test_a_selected_variant_must_have_runs_in_the_directory(walker_dir: Path, variant: str) -> None:
    from bfc.errors import BfcError

    with pytest.raises(BfcError) as e:
        build_summary(walker_dir, evaluate=False, variants=["vanilla", variant])
    assert e.value.field == "--variants" and "exponential, quadratic, vanilla" in (e.value.fix or "")


def test_the_report_lists_each_runs_pooled_coefficient_and_its_ratio_to_the_same_seeds_vanilla(
    walker_dir: Path,
) -> None:
    # Two eval episodes per run, (E, v) = (e1, 1) and (e2, 2): its own pooled coefficient is mean E / mean v² =
    # (e1 + e2) / 2 / 2.5. Exponential seed 1 spends more than vanilla seed 1, seed 0 less; seed 2 is missing.
    energies = {("vanilla", 0): (100, 400), ("vanilla", 1): (200, 300), ("exponential", 0): (50, 200),
                ("exponential", 1): (400, 600)}  # fmt: skip
    for (variant, seed), (e1, e2) in energies.items():
        path = walker_dir / variant / f"seed_{seed}" / "eval" / "summary.json"
        summary = json.loads(path.read_text())
        summary["per_episode"] = [summary["mean"] | {"energy": e1, "mean_velocity": 1.0},
                                  summary["mean"] | {"energy": e2, "mean_velocity": 2.0}]  # fmt: skip
        path.write_text(json.dumps(summary))
    write_report(walker_dir, evaluate=False)
    per_seed = json.loads((walker_dir / "summary.json").read_text())["paper"]["pooled_actuation"]
    assert per_seed["vanilla"]["per_seed"] == {"0": 100.0, "1": 100.0, "2": 100.0}  # seed 2: the fixture's 100 J, v 1
    assert per_seed["exponential"]["per_seed"] == {"0": 50.0, "1": 200.0}
    md = (walker_dir / "report.md").read_text()
    assert "### Actuation coefficient per seed (eval episodes)" in md
    assert "| variant | seed 0 | seed 1 | seed 2 | below its seed's vanilla |" in md
    assert "| vanilla | 100.00 | 100.00 | 100.00 | – |" in md
    row = next(line for line in md.splitlines() if line.startswith("| exponential | 50"))
    assert row == "| exponential | 50.00 (0.50) | 200.00 (2.00) | – | 1 of 2 |"


@pytest.mark.parametrize("entry", ["vanilla", [1, 2], {"a": "b"}])
def test_a_compare_json_whose_report_variants_are_not_names_is_refused(walker_dir: Path, entry: Any) -> None:
    from bfc.errors import BfcError

    data = json.loads((walker_dir / "compare.json").read_text())
    (walker_dir / "compare.json").write_text(json.dumps(data | {"report_variants": entry}))
    with pytest.raises(BfcError) as e:
        build_summary(walker_dir, evaluate=False)
    assert e.value.field == "report_variants" and "compare.json" in str(e.value.file)


def test_recorded_report_variants_must_still_have_runs_and_an_explicit_selection_wins(walker_dir: Path) -> None:
    from bfc.errors import BfcError

    data = json.loads((walker_dir / "compare.json").read_text())
    (walker_dir / "compare.json").write_text(json.dumps(data | {"report_variants": ["vanilla", "../elsewhere"]}))
    with pytest.raises(BfcError) as e:  # looked up among this directory's variants only
        build_summary(walker_dir, evaluate=False)
    assert e.value.field == "report_variants" and "exponential, quadratic, vanilla" in (e.value.fix or "")
    s = build_summary(walker_dir, evaluate=False, variants=["vanilla", "exponential"])
    assert s["variants"] == ["vanilla", "exponential"]
