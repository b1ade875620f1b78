"""What may run code: nothing named in a file someone else wrote, unless the user consents.

A spec, a lock, a trainer section or a deploy manifest can name Python objects by ``module:function``
(a custom kernel, an rsl-rl ``class_name``). Importing one runs the module's code, so bfc refuses it unless
the user passed ``--allow-imports`` (which sets :data:`ENV_VAR` for the process and the children it
starts) or the object is registered by installed code: a kernel registered with ``@register_kernel`` in an
imported module, or through a ``bfc.kernels`` entry point of an installed package.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["ENV_VAR", "allow_imports", "imports_allowed"]

ENV_VAR = "BFC_ALLOW_IMPORTS"
"""Set to ``1`` by ``--allow-imports``; inherited by ``bfc compare`` / ``bfc sweep`` children."""


def imports_allowed() -> bool:
    """Whether names from files may be imported in this process."""
    return os.environ.get(ENV_VAR, "") == "1"


@contextmanager
def allow_imports(enabled: bool = True) -> Iterator[None]:
    """Allow (or forbid) imports from files within a ``with`` block (tests, library users who trust a file)."""
    before = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = "1" if enabled else "0"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = before
