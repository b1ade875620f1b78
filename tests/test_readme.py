"""The README's code blocks marked ``<!-- readme-test: NAME -->`` run as written, at a tiny size."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _block(name: str) -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    match = re.search(rf"<!-- readme-test: {name} -->\s*```python\n(.*?)```", text, re.S)
    assert match, f"no README block marked readme-test: {name}"
    return match.group(1)


def test_rsl_rl_train_cfg_block_runs(tmp_path, monkeypatch):
    code = _block("rsl-rl")
    assert "num_envs=64" in code and "num_learning_iterations=1500" in code and '"runs/go1-rsl-rl"' in code
    code = code.replace("num_envs=64", "num_envs=4")
    code = code.replace("num_learning_iterations=1500", "num_learning_iterations=1")
    code = code.replace('"num_steps_per_env": 24', '"num_steps_per_env": 4')
    monkeypatch.chdir(REPO)  # the block names specs/ relative to the repository
    namespace: dict = {}
    exec(compile(code.replace('"runs/go1-rsl-rl"', repr(str(tmp_path / "log"))), "README.md", "exec"), namespace)
    runner = namespace["runner"]
    assert runner.current_learning_iteration == 0 and (tmp_path / "log").is_dir()
