"""Optional numba compilation of the learning kernels.

Every equation of the core is written once, as a plain Python function over numpy arrays and
scalars. When numba is importable (it is pinned in the workspace's requirements) the kernels are
compiled with ``numba.njit``; without it (numba absent, as on a stock ROS image, or
``GPFRL_NO_JIT=1``) the very same functions run as ordinary Python. Floating-point faults follow
numpy/C semantics either way (a division by zero gives ``inf``, not an exception), as the
dissertation's C code behaved.

Kernels are inlined into the kernels that call them (a call that is not inlined costs tens of
nanoseconds of reference counting per array). Numba's on-disk cache only notices changes to
the file of the function it compiled, not to the files of the kernels inlined into it, so the
cache lives in a folder named after a hash of the sources of gpfrl_core and of every package
that defines kernels of its own and says so with :func:`register_package` before it defines
them (``gpfrl_sim`` does, in its ``__init__``): editing any of them starts a fresh cache. A
kernel's cache folder is fixed when it is defined, so a kernel defined after a registration
is keyed on every package registered so far, which includes every kernel it can inline.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

#: Packages whose kernels may be inlined across files: gpfrl_core and those registered.
_packages: list[str] = ["gpfrl_core"]

try:  # pragma: no cover - depends on the environment
    if os.environ.get("GPFRL_NO_JIT", "") not in ("", "0"):
        raise ImportError("GPFRL_NO_JIT is set")
    import numba as _numba
except ImportError:  # pragma: no cover - depends on the environment
    _numba = None


def _sources_digest() -> str:
    digest = hashlib.sha256()
    for name in _packages:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            continue
        for folder in spec.submodule_search_locations:
            for path in sorted(Path(folder).rglob("*.py")):
                digest.update(path.name.encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_dir() -> str:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "gpfrl", "numba"
    )
    return os.path.join(base, _sources_digest())


if _numba is not None:  # pragma: no cover - depends on the environment
    _numba.config.CACHE_DIR = _cache_dir()


def register_package(name: str) -> None:
    """Key the cache of the kernels defined from now on on package ``name``'s sources too.

    A package that defines kernels calling gpfrl_core's calls this in its ``__init__``."""
    if name in _packages:
        return
    _packages.append(name)
    if _numba is not None:  # pragma: no cover - depends on the environment
        _numba.config.CACHE_DIR = _cache_dir()

#: True when kernels are compiled (numba present and not disabled).
JIT_ENABLED: bool = _numba is not None and not _numba.config.DISABLE_JIT


def kernel(func: F) -> F:
    """Compile ``func`` in nopython mode with numpy error semantics, or return it unchanged.

    Loops that call kernels must be kernels themselves: an inlined kernel takes its caller's
    error model.
    """
    if _numba is None:
        return func
    options = {"error_model": "numpy", "nogil": True, "inline": "always"}
    try:
        return _numba.njit(cache=True, **options)(func)  # type: ignore[no-any-return]
    except RuntimeError:  # no file to key a cache on (an interactive or ``-c`` definition)
        return _numba.njit(**options)(func)  # type: ignore[no-any-return]

