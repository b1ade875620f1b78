"""Lock files: the resolved spec and its content hash, written atomically."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from bfc.compiler.resolved import ResolvedSpec
from bfc.errors import BfcError

__all__ = ["default_lock_path", "read_lock", "write_json_atomic", "write_lock"]


def default_lock_path(spec_path: Path) -> Path:
    """``specs/x/y.yaml`` -> ``specs/x/y.lock.json``."""
    return spec_path.with_name(spec_path.stem + ".lock.json")


def write_json_atomic(path: Path, data: Any) -> None:  # noqa: ANN401 - any JSON value
    """Write JSON to a temp file in the same directory, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, sort_keys=False)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_lock(resolved: ResolvedSpec, path: Path) -> Path:
    """Write the lock file and return its path.

    Raises:
        BfcError: The directory cannot be written.
    """
    try:
        write_json_atomic(path, resolved.lock())
    except OSError as e:
        raise BfcError(f"cannot write the lock file ({e.strerror})", file=path, fix="choose a writable -o PATH") from e
    return path


def read_lock(path: Path) -> ResolvedSpec:
    """Read a lock file back, checking its hash.

    Raises:
        BfcError: Missing file, bad JSON, or a hash that does not match the content (edited by hand).
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        resolved = ResolvedSpec.model_validate(data["resolved"])
    except ValidationError as e:
        first = e.errors(include_url=False)[0]
        where = ".".join(str(p) for p in first["loc"])
        raise BfcError(
            f"the lock file does not match this bfc version's schema ({e.error_count()} problem(s); first: "
            f"'{where}': {first['msg']})",
            file=path,
            fix="re-create it with `bfc compile SPEC` using this bfc version",
        ) from e
    except (OSError, ValueError, KeyError, TypeError) as e:
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise BfcError(
            f"cannot read the lock file ({reason})", file=path, fix="re-create it with `bfc compile SPEC`"
        ) from e
    if data.get("hash") not in resolved.accepted_hashes():
        raise BfcError(
            "the lock file's hash does not match its content (it was edited)",
            file=path,
            field="hash",
            fix="re-create it with `bfc compile SPEC` instead of editing it",
        )
    return resolved
