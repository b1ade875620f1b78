"""What ``import bfc`` costs and shows: nothing heavy until a command needs it; public names in ``dir(bfc)``.

Each check runs in a fresh interpreter, so that what this test process imported does not hide an import.
No timings are asserted (``benchmarks/startup.py`` measures them).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "stable_baselines3", "rsl_rl", "matplotlib", "trimesh", "yourdfpy", "ray", "warp")


def run_python(code: str, cwd: Path) -> None:
    """Run ``code`` in a fresh interpreter; fail with its stderr."""
    done = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


def heavy_check(statement: str) -> str:
    return (
        "import sys\n"
        "import bfc\n"
        f"{statement}\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "assert not heavy, f'imported {heavy}'\n"
    )


def test_compile_spec_of_a_gymnasium_spec_imports_no_torch(tmp_path: Path) -> None:
    spec = REPO / "specs" / "walkers" / "halfcheetah-exp.yaml"
    statement = f"compiled = bfc.compiler.compile_spec({str(spec)!r})\nassert compiled.resolved.barriers"
    run_python(heavy_check(statement), tmp_path)  # tmp_path: MuJoCo may write MUJOCO_LOG.TXT in the cwd


def test_compile_spec_of_cartpole_imports_no_torch(tmp_path: Path) -> None:
    spec = REPO / "specs" / "cartpole" / "quadratic.yaml"
    run_python(heavy_check(f"bfc.compile_spec({str(spec)!r})"), tmp_path)


def test_load_robot_of_a_urdf_imports_no_mesh_library(tmp_path: Path) -> None:
    urdf = REPO / "robots" / "go1" / "go1.urdf"
    run_python(heavy_check(f"assert len(bfc.robot.load_robot({str(urdf)!r}).joints) == 12"), tmp_path)


def test_the_cli_module_imports_nothing_heavy(tmp_path: Path) -> None:
    run_python(heavy_check("import bfc.cli"), tmp_path)


def test_import_bfc_imports_no_subpackage(tmp_path: Path) -> None:
    code = (
        "import sys\nimport bfc\n"
        "loaded = sorted(m for m in sys.modules if m.startswith('bfc.'))\n"
        "assert not loaded, loaded\n"
        "assert 'numpy' not in sys.modules and 'gymnasium' not in sys.modules\n"
    )
    run_python(code, tmp_path)


def test_dir_lists_the_public_api_without_importing_it(tmp_path: Path) -> None:
    names = [
        "make_env", "make_vector_env", "make_rsl_rl_env", "wrap", "compile_spec", "CompiledSpec", "load_spec",
        "Barrier", "register_kernel", "load_robot", "BfcError", "BfcSpecError", "__version__",
        "compiler", "robot", "spec", "barrier", "inject", "envs", "evaluate", "train", "deploy", "errors",
    ]  # fmt: skip
    code = (
        "import sys\nimport bfc\n"
        "listed = dir(bfc)\n"
        f"missing = [n for n in {names!r} if n not in listed]\n"
        "assert not missing, missing\n"
        "assert listed == sorted(listed)\n"
        "assert not [m for m in sys.modules if m.startswith('bfc.')], 'dir() imported a subpackage'\n"
    )
    run_python(code, tmp_path)


def test_public_names_resolve_to_their_definitions() -> None:
    import bfc
    from bfc.barrier.compiled import Barrier
    from bfc.compiler.compile import compile_spec
    from bfc.errors import BfcError
    from bfc.inject.factory import make_env, wrap
    from bfc.spec.load import load_spec

    assert bfc.compile_spec is compile_spec and bfc.compiler.compile_spec is compile_spec
    assert bfc.load_spec is load_spec and bfc.Barrier is Barrier and bfc.BfcError is BfcError
    assert bfc.make_env is make_env and bfc.wrap is wrap
    assert set(bfc.__all__) <= set(dir(bfc))
    for name in bfc.__all__:
        assert getattr(bfc, name) is not None


def test_unknown_attribute_is_an_attribute_error() -> None:
    import bfc

    try:
        bfc.no_such_thing  # noqa: B018 - the access is the test
    except AttributeError as e:
        assert "no_such_thing" in str(e)
    else:
        raise AssertionError("bfc.no_such_thing did not raise AttributeError")
    assert not hasattr(bfc, "no_such_thing")
