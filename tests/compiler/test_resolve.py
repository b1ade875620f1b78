from pathlib import Path

import numpy as np
import pytest
import yaml

from bfc.compiler import compile_spec, default_lock_path, read_lock, write_lock
from bfc.errors import BfcError, BfcSpecError
from bfc.spec import load_spec

from ..conftest import SPECS

BUNDLED = sorted(SPECS.glob("*/*.yaml"))


def write_spec(tmp_path: Path, data: dict, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def cheetah(**barrier) -> dict:
    base = {
        "name": "joints",
        "type": "exponential",
        "joints": ["b*", "f*"],
        "bounds": {"from": "robot"},
        "delta": {"a": 0.1, "b": 10.0},
    }
    return {"env": "HalfCheetah-v5", "robot": "env", "barriers": [base | barrier]}


@pytest.mark.parametrize("spec", BUNDLED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_bundled_spec_compiles_and_reports_the_nominal_check(spec):
    compiled = compile_spec(spec)
    for barrier in compiled.resolved.barriers:
        assert barrier.entries
        assert all(e.nominal_inside is not None for e in barrier.entries)
        assert all(e.lower < e.upper for e in barrier.entries)
        if not all(e.nominal_inside for e in barrier.entries):
            assert barrier.warnings, "a nominal pose outside the bounds must be reported"


def test_ant_bundle_warns_about_its_ankles():
    compiled = compile_spec(SPECS / "walkers/ant-exp.yaml")
    (barrier,) = compiled.resolved.barriers
    outside = sorted(e.name for e in barrier.entries if not e.nominal_inside)
    assert outside == ["ankle_1", "ankle_2", "ankle_3", "ankle_4"]
    assert "ankle_1" in barrier.warnings[0]


def test_joints_map_to_observation_indices_from_the_model():
    resolved = compile_spec(SPECS / "walkers/halfcheetah-exp.yaml").resolved
    (barrier,) = resolved.barriers
    names = [e.name for e in barrier.entries]
    assert names == ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
    # HalfCheetah-v5 observes qpos[1:] then qvel: joint qpos address k -> obs k - 1, qvel address k -> 8 + k.
    assert [e.obs_index for e in barrier.entries] == [2, 3, 4, 5, 6, 7]
    assert [e.velocity_index for e in barrier.entries] == [11, 12, 13, 14, 15, 16]
    bthigh = barrier.entries[0]
    assert (bthigh.lower, bthigh.upper) == pytest.approx((-0.52, 1.05))
    assert bthigh.provenance.source == "robot" and bthigh.provenance.joint == "bthigh"


def test_soft_factor_is_centred_on_the_midpoint_and_margin_shrinks(tmp_path):
    spec = write_spec(tmp_path, cheetah(bounds={"from": "robot", "soft_factor": 0.5, "margin": 0.01}))
    entry = compile_spec(spec).resolved.barriers[0].entries[0]  # bthigh [-0.52, 1.05]
    mid, half = (1.05 - 0.52) / 2, (1.05 + 0.52) / 2
    assert entry.lower == pytest.approx(mid - 0.5 * half + 0.01)
    assert entry.upper == pytest.approx(mid + 0.5 * half - 0.01)
    assert entry.provenance.soft_factor == 0.5 and entry.provenance.hard_upper == pytest.approx(1.05)


def test_nominal_outside_is_an_error_by_default(tmp_path):
    spec = write_spec(tmp_path, cheetah(bounds=[[0.1, 0.5]]))
    with pytest.raises(BfcSpecError, match=r"nominal pose lies outside.*bthigh = 0 not in \[0.1, 0.5\]"):
        compile_spec(spec)
    ok = write_spec(tmp_path, cheetah(bounds=[[0.1, 0.5]], nominal_check="ignore"), "ok.yaml")
    assert compile_spec(ok).resolved.barriers[0].warnings == []


def test_unlimited_joint_is_an_error(tmp_path):
    spec = write_spec(tmp_path, cheetah(joints=["rootz"]))
    with pytest.raises(BfcSpecError, match="has no limits"):
        compile_spec(spec)


def test_problems_are_collected(tmp_path):
    data = cheetah()
    data["barriers"].append(
        {"name": "b", "type": "quadratic", "indices": [99], "bounds": [[0, 1]], "delta": {"a": 1}, "hdot": "none"}
    )
    data["barriers"].append({"name": "c", "type": "quadratic", "indices": [0], "bounds": [[-1, 1]], "delta": {"a": 1}})
    with pytest.raises(BfcSpecError) as err:
        compile_spec(write_spec(tmp_path, data))
    text = str(err.value)
    assert "2 problems" in text and "barriers.1.indices" in text and "barriers.2.hdot" in text


def test_custom_kernel_params_are_checked_against_its_signature(tmp_path, monkeypatch):
    monkeypatch.setenv("BFC_ALLOW_IMPORTS", "1")  # the kernel is named by module:function
    data = {
        "env": "CartPole-v1",
        "barriers": [
            {
                "name": "pole",
                "type": "custom",
                "kernel": "bfc.barrier.kernels:exponential",
                "params": {"a": 1.0},
                "indices": [2],
                "velocity_indices": [3],
                "bounds": [[-0.2095, 0.2095]],
            }
        ],
    }
    with pytest.raises(BfcSpecError, match=r"barriers.0.params.*mandatory parameters \['b'\]"):
        compile_spec(write_spec(tmp_path, data))
    data["barriers"][0]["params"] = {"a": 1.0, "b": 20.0}
    compiled = compile_spec(write_spec(tmp_path, data))
    reference = compile_spec(SPECS / "cartpole/exponential.yaml")
    obs = np.array([[0.0, 0.1, 0.05, -0.3], [0.0, 0.0, 0.19, 1.0]])
    np.testing.assert_allclose(compiled.barrier(obs).reward, reference.barrier(obs).reward, rtol=1e-12)


def test_a_spec_naming_an_unregistered_kernel_by_module_is_refused_without_consent(tmp_path, monkeypatch):
    monkeypatch.delenv("BFC_ALLOW_IMPORTS", raising=False)
    data = {"env": "CartPole-v1", "barriers": [{"name": "pole", "type": "custom", "kernel": "os:system",
            "params": {}, "indices": [2], "bounds": [[-0.2, 0.2]], "hdot": "none"}]}  # fmt: skip
    with pytest.raises(BfcSpecError, match="would run code") as err:
        compile_spec(write_spec(tmp_path, data))
    assert err.value.field == "barriers.0.kernel"


def test_explicit_bounds_broadcast_and_count(tmp_path):
    base = {
        "env": "CartPole-v1",
        "barriers": [
            {"name": "x", "type": "quadratic", "indices": [0, 2], "velocity_indices": [1, 3], "delta": {"a": 1}}
        ],
    }
    base["barriers"][0]["bounds"] = [[-1, 1]]
    entries = compile_spec(write_spec(tmp_path, base)).resolved.barriers[0].entries
    assert [(e.lower, e.upper) for e in entries] == [(-1, 1), (-1, 1)]
    base["barriers"][0]["bounds"] = [[-1, 1], [-2, 2], [-3, 3]]
    with pytest.raises(BfcSpecError, match="3 \\[min, max\\] pairs for 2 entries"):
        compile_spec(write_spec(tmp_path, base))


def test_robot_file_bounds_with_env_observation(tmp_path, repo):
    # Bounds from the Go1 URDF cannot map onto CartPole's observation: the error lists what is observed.
    data = {
        "env": "CartPole-v1",
        "robot": str(repo / "robots/go1/go1.urdf"),
        "barriers": [
            {
                "name": "legs",
                "type": "exponential",
                "joints": "all",
                "bounds": {"from": "robot"},
                "delta": {"a": 0.1, "b": 10},
            }
        ],
    }
    with pytest.raises(BfcSpecError, match="not in the observation of env 'CartPole-v1'"):
        compile_spec(write_spec(tmp_path, data))


def test_missing_robot_file_and_robot_env_without_model(tmp_path):
    data = cheetah()
    data["robot"] = "nope.urdf"
    with pytest.raises(BfcError, match="nope.urdf"):
        compile_spec(write_spec(tmp_path, data))
    data = {
        "env": "CartPole-v1",
        "robot": "env",
        "barriers": [
            {"name": "x", "type": "quadratic", "joints": "all", "bounds": {"from": "robot"}, "delta": {"a": 1}}
        ],
    }
    with pytest.raises(BfcSpecError, match="no MuJoCo model"):
        compile_spec(write_spec(tmp_path, data))


def test_lock_round_trip_and_tamper_detection(tmp_path):
    compiled = compile_spec(SPECS / "cartpole/quadratic.yaml")
    path = write_lock(compiled.resolved, tmp_path / "q.lock.json")
    again = read_lock(path)
    assert again == compiled.resolved
    assert again.content_hash() == compiled.resolved.content_hash()
    path.write_text(path.read_text().replace("0.2095", "0.3"))
    with pytest.raises(BfcError, match="hash does not match"):
        read_lock(path)
    assert default_lock_path(Path("specs/a/b.yaml")) == Path("specs/a/b.lock.json")


def test_locks_written_before_the_provenance_sources_still_verify(tmp_path):
    """Locks of runs from before ``lower_from``/``upper_from`` existed carry the hash of a dump without them."""
    import hashlib
    import json

    compiled = compile_spec(SPECS / "cartpole/quadratic.yaml")
    lock = compiled.resolved.lock()
    for barrier in lock["resolved"]["barriers"]:
        for entry in barrier["entries"]:
            del entry["provenance"]["lower_from"], entry["provenance"]["upper_from"]
    payload = {k: v for k, v in lock["resolved"].items() if k not in {"bfc_version", "spec_file"}}
    lock["hash"] = hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    path = tmp_path / "old.lock.json"
    path.write_text(json.dumps(lock))
    assert read_lock(path) == compiled.resolved
    path.write_text(json.dumps(lock).replace("0.2095", "0.3"))
    with pytest.raises(BfcError, match="hash does not match"):
        read_lock(path)


def test_hash_depends_on_content_not_on_location(tmp_path):
    text = (SPECS / "cartpole/quadratic.yaml").read_text()
    (tmp_path / "a").mkdir()
    (tmp_path / "a/x.yaml").write_text(text)
    (tmp_path / "y.yaml").write_text(text)
    h1 = compile_spec(tmp_path / "a/x.yaml").resolved.content_hash()
    h2 = compile_spec(tmp_path / "y.yaml").resolved.content_hash()
    assert h1 == h2
    (tmp_path / "z.yaml").write_text(text.replace("a: 1.0", "a: 2.0"))
    assert compile_spec(tmp_path / "z.yaml").resolved.content_hash() != h1


def test_loaded_spec_is_not_mutated_by_resolution():
    loaded = load_spec(SPECS / "walkers/hopper-exp.yaml")
    before = loaded.spec.model_dump()
    compile_spec(loaded)
    assert loaded.spec.model_dump() == before


def test_a_nominal_on_a_bound_is_refused_as_inspect_shows_it(tmp_path):
    # Walker2d-v5's thigh and leg joints start at 0, their upper limit: `bfc inspect bounds` shows "on bound".
    barrier = {"name": "j", "type": "quadratic", "joints": ["thigh_joint"], "bounds": {"from": "robot"},
               "delta": {"a": 1.0}}  # fmt: skip
    data = {"env": "Walker2d-v5", "robot": "env", "barriers": [barrier]}
    with pytest.raises(BfcSpecError, match=r"thigh_joint = 0 on a bound of \[-2.618, 0\]") as err:
        compile_spec(write_spec(tmp_path, data))
    assert "negative margin" in err.value.fix and "(0, 1]" in err.value.fix
