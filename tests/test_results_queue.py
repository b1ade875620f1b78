"""Every command of ``results/queue.sh`` is one bfc accepts: a typo there would cost a session of training.

Each ``run NAME ARGS...`` line is checked as far as it can be without training: the spec loads, the variants
exist, the seeds parse, and for ``sweep`` every grid point yields a valid spec.
"""

import re
import shlex
from pathlib import Path

import pytest

from bfc.experiment.compare import parse_seeds, plan_runs
from bfc.experiment.sweep_grid import grid_points, point_spec
from bfc.spec import load_spec
from bfc.train.config_check import parse_trainer
from bfc.train.variants import make_variant

REPO = Path(__file__).resolve().parents[1]
QUEUE = REPO / "results" / "queue.sh"


def _commands() -> list[tuple[str, list[str]]]:
    text = QUEUE.read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if re.match(r"^run [a-z0-9-]+ (compare|sweep) ", line)]
    return [(words[1], words[2:]) for words in (shlex.split(line) for line in lines)]


def _options(args: list[str]) -> tuple[str, dict[str, list[str]]]:
    """The positional spec and the ``--option value`` pairs (repeated options keep every value)."""
    spec, options = args[1], {}
    for flag, value in zip(args[2::2], args[3::2], strict=True):
        options.setdefault(flag, []).append(value)
    return spec, options


def test_the_queue_has_commands_and_unique_names() -> None:
    names = [name for name, _ in _commands()]
    assert len(names) >= 5 and len(set(names)) == len(names)


@pytest.mark.parametrize(("name", "args"), _commands(), ids=[name for name, _ in _commands()])
def test_each_queued_command_is_valid(name: str, args: list[str], tmp_path: Path) -> None:
    spec, options = _options(args)
    loaded = load_spec(REPO / spec)
    parse_trainer(loaded.spec.trainer, str(loaded.path))
    seeds = parse_seeds(options["--seeds"][0])
    assert options["--jobs"] == ["2"] and options["--out"][0].startswith("$out/")  # into results/, two at a time
    if args[0] == "compare":
        variants = options["--variants"][0].split(",")
        plan_runs(tmp_path, variants, seeds)
        for variant in variants:
            make_variant(loaded, variant)
    else:
        for point in grid_points(options["--param"]):
            point_spec(loaded, point)
