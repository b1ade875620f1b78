"""bfc sweep: parameter parsing, grid, point specs, and one tiny real sweep on CartPole."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml

from bfc.errors import BfcError
from bfc.experiment.jobs import Executor, JobResult
from bfc.experiment.sweep import sweep
from bfc.experiment.sweep_grid import grid_points, parse_param, point_name, point_spec
from bfc.spec.load import LoadedSpec, load_spec, parse_spec

REPO = Path(__file__).resolve().parents[2]
TINY_TRAINER = {
    "algo": "sb3.ppo",
    "timesteps": 256,
    "num_envs": 1,
    "checkpoint_every": 128,
    "eval_episodes": 1,
    "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
}


def _write_spec(path: Path, raw: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def _cartpole(tmp_path: Path, trainer: dict | None = None) -> Path:
    raw = yaml.safe_load((REPO / "specs/cartpole/exponential.yaml").read_text(encoding="utf-8"))
    if trainer is not None:
        raw["trainer"] = trainer
    return _write_spec(tmp_path / "specs" / "cartpole.yaml", raw)


def _two_barriers(tmp_path: Path, aliased: bool = False) -> Path:
    raw = yaml.safe_load((REPO / "specs/cartpole/exponential.yaml").read_text(encoding="utf-8"))
    first = raw["barriers"][0] if aliased else copy.deepcopy(raw["barriers"][0])  # shared: dumped as YAML aliases
    second = dict(first, name="cart_position", indices=[0], velocity_indices=[1], bounds=[[-2.4, 2.4]])
    raw["barriers"].append(second)
    return _write_spec(tmp_path / "two.yaml", raw)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("delta.a=0.01,0.1,1", ("delta.a", [0.01, 0.1, 1.0])),
        ("delta.b = 1, 5 ,10", ("delta.b", [1.0, 5.0, 10.0])),
        ("gamma=2", ("gamma", [2.0])),
        ("bounds.margin=-0.05,0", ("bounds.margin", [-0.05, 0.0])),
        ("barriers.1.weight=0,1e-3", ("barriers.1.weight", [0.0, 0.001])),
        ("max_exponent=20,30", ("max_exponent", [20.0, 30.0])),
        ("hdot=analytic,difference", ("hdot", ["analytic", "difference"])),
        ("weight=0.1,auto", ("weight", [0.1, "auto"])),
        ("barriers.0.hdot=none", ("barriers.0.hdot", ["none"])),
    ],
)
def test_parse_param_valid(text: str, expected: tuple[str, list[float]]) -> None:
    assert parse_param(text) == expected


@pytest.mark.parametrize(
    "text",
    ["delta.a", "delta.a=", "=1,2", "delta.c=1", "alpha=1", "delta.a=1,x", "delta.a=1,,2", "delta.a=1,1",
     "delta.a=nan", "barriers.x.gamma=1", "barriers.0.=1", "env.id=1", "hdot=1", "hdot=exact",
     "delta.a=auto", "weight=heavy", "hdot=difference,difference"],
)  # fmt: skip
def test_parse_param_invalid(text: str) -> None:
    with pytest.raises(BfcError) as info:
        parse_param(text)
    assert info.value.field == "--param"
    assert info.value.fix


def test_grid_order_first_param_slowest() -> None:
    points = grid_points([parse_param("delta.a=0.1,1"), parse_param("delta.b=5,20,40")])
    assert [tuple(p.values()) for p in points] == [
        (0.1, 5.0), (0.1, 20.0), (0.1, 40.0), (1.0, 5.0), (1.0, 20.0), (1.0, 40.0),
    ]  # fmt: skip
    assert all(list(p) == ["delta.a", "delta.b"] for p in points)
    assert grid_points({"gamma": [1, 2]}) == [{"gamma": 1.0}, {"gamma": 2.0}]
    with pytest.raises(BfcError, match="twice"):
        grid_points([("gamma", [1.0]), ("gamma", [2.0])])


def test_point_name_is_filesystem_safe() -> None:
    assert point_name({"delta.a": 0.1, "delta.b": 5.0}) == "delta.a=0.1,delta.b=5"
    assert point_name({"barriers.1.gamma": 1e-5}) == "barriers.1.gamma=1e-05"
    assert "/" not in point_name({"delta.a": 1.0}) and len(point_name({f"params.p{i}": 1.0 for i in range(40)})) <= 120


def test_point_spec_sets_every_barrier(tmp_path: Path) -> None:
    loaded = load_spec(_two_barriers(tmp_path))
    point = point_spec(loaded, {"delta.a": 0.1, "delta.b": 5.0, "gamma": 2.0})
    for barrier in point.spec.barriers:
        assert (barrier.delta.a, barrier.delta.b, barrier.gamma) == (0.1, 5.0, 2.0)
    assert point.text.startswith("# sweep point delta.a=0.1,delta.b=5,gamma=2")
    assert yaml.safe_load(point.text)["barriers"][1]["delta"] == {"a": 0.1, "b": 5.0}
    assert loaded.spec.barriers[0].delta.a == 1.0  # the original is untouched


def test_point_spec_targets_one_barrier(tmp_path: Path) -> None:
    loaded = load_spec(_two_barriers(tmp_path))
    point = point_spec(loaded, {"barriers.1.weight": 0.5, "delta.a": 0.3, "barriers.0.delta.a": 0.7})
    first, second = point.spec.barriers
    assert (first.weight, second.weight) == (1.0, 0.5)
    assert (first.delta.a, second.delta.a) == (0.7, 0.3)  # a targeted key wins over an untargeted one
    with pytest.raises(BfcError, match="no barrier 2") as info:
        point_spec(loaded, {"barriers.2.gamma": 1.0})
    assert info.value.field == "--param"


def test_point_spec_rejects_invalid_values(tmp_path: Path) -> None:
    quadratic = load_spec(REPO / "specs/cartpole/quadratic.yaml")
    with pytest.raises(BfcError, match="delta.b") as info:
        point_spec(quadratic, {"delta.b": 5.0})
    assert info.value.field == "--param"
    with pytest.raises(BfcError, match=r"gamma=0") as info:
        point_spec(quadratic, {"delta.a": 1.0, "gamma": 0.0})
    assert info.value.field == "--param" and "delta.a" not in info.value.message
    with pytest.raises(BfcError, match="max_exponent=100"):
        point_spec(load_spec(_cartpole(tmp_path)), {"max_exponent": 100.0})
    with pytest.raises(BfcError, match="explicit bounds"):
        point_spec(quadratic, {"bounds.soft_factor": 0.9})


def test_point_spec_makes_a_relative_robot_path_absolute(tmp_path: Path) -> None:
    raw = {
        "env": "HalfCheetah-v5",
        "robot": "../../robots/cheetah.xml",
        "barriers": [{"name": "joints", "type": "exponential", "joints": "all",
                      "bounds": {"from": "robot", "soft_factor": 0.9}, "delta": {"a": 1.0, "b": 10.0}}],
    }  # fmt: skip
    loaded = load_spec(_write_spec(tmp_path / "specs" / "sub" / "spec.yaml", raw))
    point = point_spec(loaded, {"bounds.soft_factor": 0.8, "bounds.margin": 0.01})
    assert point.spec.robot == str((tmp_path / "robots" / "cheetah.xml").resolve())
    assert point.spec.barriers[0].bounds.soft_factor == 0.8
    assert yaml.safe_load(point.text)["robot"] == point.spec.robot
    raw["robot"] = "env"
    loaded = load_spec(_write_spec(tmp_path / "env.yaml", raw))
    assert point_spec(loaded, {"gamma": 2.0}).spec.robot == "env"


def test_sweep_rejects_bad_requests_before_training(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    spec = _cartpole(tmp_path, TINY_TRAINER)
    with pytest.raises(BfcError) as info:
        sweep(spec, tmp_path / "out", [parse_param("delta.a=1")], seeds=[0], metric="reward")
    assert info.value.field == "--metric"
    with pytest.raises(BfcError) as info:
        sweep(REPO / "specs/cartpole/quadratic.yaml", tmp_path / "out", [parse_param("delta.b=1,5")], seeds=[0])
    assert info.value.field == "--param"
    assert not (tmp_path / "out").exists()


def test_tiny_sweep_on_cartpole(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    spec = _cartpole(tmp_path, TINY_TRAINER)
    out = tmp_path / "sweep"
    ranked = sweep(spec, out, [parse_param("delta.a=0.1,1"), parse_param("delta.b=5,20")], seeds=[0], jobs=2)

    assert (out / "sweep.json").is_file() and (out / "ranking.md").is_file() and (out / "heatmap.png").is_file()
    assert not (out / "sweep.png").exists()
    assert [p["rank"] for p in ranked] == [1, 2, 3, 4]
    assert all(p["n_finished"] == 1 and p["n_failed"] == 0 and p["status"] == "finished" for p in ranked)
    means = [p["metric"]["mean"] for p in ranked]
    assert means == sorted(means, reverse=True)  # return_vanilla: higher is better

    data = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    assert data["request"]["metric"] == "return_vanilla"
    assert data["request"]["params"] == {"delta.a": [0.1, 1.0], "delta.b": [5.0, 20.0]}
    assert sorted(data["ranking"]) == sorted(p["name"] for p in ranked)
    names = {p["name"] for p in data["points"]}
    assert names == {"delta.a=0.1,delta.b=5", "delta.a=0.1,delta.b=20", "delta.a=1,delta.b=5", "delta.a=1,delta.b=20"}
    for name in names:
        point_dir = out / "points" / name
        trained = yaml.safe_load((point_dir / "spec.yaml").read_text(encoding="utf-8"))
        a, b = (float(part.split("=")[1]) for part in name.split(","))
        assert trained["barriers"][0]["delta"] == {"a": a, "b": b}
        run = json.loads((point_dir / "seed_0" / "run.json").read_text(encoding="utf-8"))
        assert run["status"] == "finished" and run["seed"] == 0
        assert (point_dir / "seed_0" / "train.log").is_file()
        assert (point_dir / "seed_0" / "eval" / "summary.json").is_file()

    table = (out / "ranking.md").read_text(encoding="utf-8")
    assert table.count("| 1/1 |") == 4
    assert "return_vanilla" in table and "higher is better" in table


def test_point_spec_breaks_yaml_aliases(tmp_path: Path) -> None:
    spec = _two_barriers(tmp_path, aliased=True)  # the second barrier's delta is written as a YAML alias of the first's
    text = spec.read_text(encoding="utf-8")
    assert "*id" in text
    with pytest.raises(BfcError, match="aliases are not allowed"):
        load_spec(spec)  # spec files with aliases are refused (an alias bomb expands a few bytes into gigabytes) ...
    loaded = LoadedSpec(spec=parse_spec(yaml.safe_load(text)), path=spec, text=text)  # ... a LoadedSpec made in code
    point = point_spec(loaded, {"barriers.1.delta.a": 0.3})
    assert [b.delta.a for b in point.spec.barriers] == [1.0, 0.3]
    assert "*id" not in point.text


class _FakeExecutor(Executor):
    """Trains nothing: writes a finished run.json, or exits 1 for runs whose point name is in ``fail``."""

    backend = "local"

    def __init__(self, fail: set[str]) -> None:
        self.fail = fail

    def describe(self) -> dict:
        return {"backend": "local", "jobs": 1}

    def run(self, jobs, retries=0):
        for job in jobs:
            job.run_dir.mkdir(parents=True, exist_ok=True)
            failed = job.run_dir.parent.name in self.fail
            status = "running" if failed else "finished"
            info = {"status": status, "timesteps_done": 128, "timesteps": 256}
            (job.run_dir / "run.json").write_text(json.dumps(info))
            yield JobResult(job.key, 1 if failed else 0, retries + 1 if failed else 1)


def _fake_runs(monkeypatch: pytest.MonkeyPatch, fail: set[str], metric: dict[str, float]) -> None:
    """Replace training and evaluation: runs whose point name is in ``fail`` exit 1; metric by point name."""
    import bfc.experiment.sweep as module

    def evaluate(run_dir: Path, episodes) -> dict:
        value = metric[run_dir.parent.name] + run_dir.name.count("1")  # seed_1 scores one more than seed_0
        mean = {"return_vanilla": value, "energy_abs": 10 * value, "violation_fraction": 0.0}
        return {"episodes": 1, "mean": mean, "std": dict.fromkeys(mean, 0.0)}

    monkeypatch.setattr(module, "make_executor", lambda *args, **kwargs: _FakeExecutor(fail))
    monkeypatch.setattr(module, "_evaluate", evaluate)


def test_failed_points_are_listed_not_dropped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    _fake_runs(monkeypatch, fail={"gamma=2"}, metric={"gamma=0.1": 3.0, "gamma=1": 5.0, "gamma=2": 0.0})
    out = tmp_path / "out"
    ranked = sweep(_cartpole(tmp_path, TINY_TRAINER), out, ["gamma=0.1,1,2"], seeds=[0, 1], jobs=2)
    assert [(p["name"], p["rank"], p["status"]) for p in ranked] == [
        ("gamma=1", 1, "finished"), ("gamma=0.1", 2, "finished"), ("gamma=2", None, "failed"),
    ]  # fmt: skip
    # The sample std of 5 and 6.
    assert ranked[0]["metric"] | {"per_seed": None} == {"name": "return_vanilla", "mean": 5.5, "std": 2**-0.5, "n": 2,
                                                         "per_seed": None}  # fmt: skip
    assert ranked[2]["n_failed"] == 2 and "train.log" in ranked[2]["runs"][0]["error"]
    assert (out / "sweep.png").is_file() and not (out / "heatmap.png").exists()
    table = (out / "ranking.md").read_text(encoding="utf-8")
    assert "| - | 2 | *failed* |" in table and "0/2" in table and "5.5 ± 0.707" in table
    assert "Runs that did not finish (2 of 6; not in the ranking)" in table
    assert "| `gamma=2` | 1 | **failed** | 128/256 | 1 | 1 | training exited 1, run.json status running;" in table

    ranked = sweep(_cartpole(tmp_path, TINY_TRAINER), out, ["gamma=0.1,1,2"], seeds=[0], metric="energy_abs",
                   minimize=True)  # fmt: skip
    assert [p["name"] for p in ranked] == ["gamma=0.1", "gamma=1", "gamma=2"]
    assert "lower is better" in (out / "ranking.md").read_text(encoding="utf-8")


def test_plots_for_a_log_grid_and_for_three_parameters(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    spec = _cartpole(tmp_path, TINY_TRAINER)
    grid = ["delta.a=0.01,0.1,1", "delta.b=5,20", "gamma=1"]  # gamma has one value: two parameters vary
    names = [point_name(p) for p in grid_points(grid)]
    _fake_runs(monkeypatch, fail={names[0]}, metric=dict(zip(names, range(6), strict=True)))
    ranked = sweep(spec, tmp_path / "log", grid, seeds=[0])
    assert (tmp_path / "log" / "heatmap.png").is_file()
    assert [p["rank"] for p in ranked] == [1, 2, 3, 4, 5, None]

    grid = ["delta.a=0.1,1", "delta.b=5,20", "gamma=1,2"]
    names = [point_name(p) for p in grid_points(grid)]
    _fake_runs(monkeypatch, fail=set(), metric=dict(zip(names, range(8), strict=True)))
    ranked = sweep(spec, tmp_path / "three", grid, seeds=[0])
    assert (tmp_path / "three" / "sweep.png").is_file() and not (tmp_path / "three" / "heatmap.png").exists()
    assert ranked[0]["name"] == names[-1]


def test_words_set_the_spec_fields_and_sort_after_numbers(tmp_path: Path) -> None:
    from bfc.experiment.sweep_grid import value_order

    loaded = load_spec(_cartpole(tmp_path))
    point = point_spec(loaded, {"hdot": "difference", "weight": "auto"})
    (barrier,) = point.spec.barriers
    assert (barrier.hdot, barrier.weight) == ("difference", "auto")
    assert point_name({"hdot": "difference", "weight": "auto"}) == "hdot=difference,weight=auto"
    assert sorted([1.0, "auto", 0.1], key=value_order) == [0.1, 1.0, "auto"]


def test_a_sweep_over_hdot_and_weight_words_ranks_and_plots(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    spec = _cartpole(tmp_path, TINY_TRAINER)
    grid = ["delta.a=0.1,1", "hdot=analytic,difference"]
    names = [point_name(p) for p in grid_points(grid)]
    _fake_runs(monkeypatch, fail=set(), metric=dict(zip(names, range(4), strict=True)))
    ranked = sweep(spec, tmp_path / "words", grid, seeds=[0])
    assert (tmp_path / "words" / "heatmap.png").is_file() and ranked[0]["values"]["hdot"] == "difference"
    assert "`hdot` = analytic, difference" in (tmp_path / "words" / "ranking.md").read_text(encoding="utf-8")
    names = [point_name(p) for p in grid_points(["weight=0.5,auto"])]
    _fake_runs(monkeypatch, fail=set(), metric=dict(zip(names, range(2), strict=True)))
    sweep(spec, tmp_path / "auto", ["weight=0.5,auto"], seeds=[0])
    assert (tmp_path / "auto" / "sweep.png").is_file()
    saved = json.loads((tmp_path / "auto" / "sweep.json").read_text(encoding="utf-8"))
    assert saved["request"]["params"] == {"weight": [0.5, "auto"]}


def test_log_tick_labels() -> None:
    from bfc.experiment.sweep_report import _log_spaced, _tick

    assert _log_spaced([0.01, 0.1, 1]) and not _log_spaced([1, 5, 10]) and not _log_spaced([-1, 0, 100])
    assert _tick(0.01, log=True) == "$10^{-2}$"
    assert _tick(0.03, log=True) == "$3\\times10^{-2}$"
    assert _tick(5.0, log=False) == "5"
