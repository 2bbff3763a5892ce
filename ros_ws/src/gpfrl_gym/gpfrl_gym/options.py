"""Checks of the environments' options: a bad value is refused when the environment is made,
with a :class:`OptionError` naming the environment and the option."""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import NDArray


class OptionError(ValueError):
    """An option an environment cannot use; the message names the option."""


def _fail(env: str, name: str, why: str) -> OptionError:
    return OptionError(f"{env}: option {name!r}: {why}")


def number(env: str, name: str, value: Any, *, minimum: float | None = None,
           above: float | None = None, maximum: float | None = None) -> float:  # fmt: skip
    """``value`` as a finite float (an integer is a number, a bool is not) within the bounds:
    ``minimum`` <= value, ``above`` < value, value <= ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise _fail(env, name, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise _fail(env, name, f"must be finite, got {value!r}")
    if minimum is not None and v < minimum:
        raise _fail(env, name, f"must be >= {minimum:g}, got {value!r}")
    if above is not None and v <= above:
        raise _fail(env, name, f"must be > {above:g}, got {value!r}")
    if maximum is not None and v > maximum:
        raise _fail(env, name, f"must be <= {maximum:g}, got {value!r}")
    return v


def integer(env: str, name: str, value: Any, minimum: int) -> int:
    """``value`` as an int >= ``minimum`` (a bool or a float is not one)."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise _fail(env, name, f"must be an integer, got {value!r}")
    if value < minimum:
        raise _fail(env, name, f"must be >= {minimum}, got {value!r}")
    return int(value)


def flag(env: str, name: str, value: Any) -> bool:
    """``value``, which must be a bool."""
    if not isinstance(value, bool):
        raise _fail(env, name, f"must be True or False, got {value!r}")
    return value


def choice(env: str, name: str, value: Any, choices: tuple[str, ...]) -> str:
    """``value``, which must be one of ``choices``."""
    if value not in choices:
        raise _fail(env, name, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return str(value)


def refuse(env: str, name: str, why: str) -> OptionError:
    """The error for option ``name`` (to raise)."""
    return _fail(env, name, why)


def reset_options(env: str, options: dict[str, Any] | None, known: tuple[str, ...]) -> dict:
    """The ``options`` of ``reset`` (None: none), every key one of ``known``."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise OptionError(f"{env}: reset options must be a dict, got {options!r}")
    unknown = sorted(set(options) - set(known))
    if unknown:
        names = ", ".join(known) or "none"
        raise OptionError(f"{env}: reset option {unknown[0]!r}: unknown (known: {names})")
    return options


def no_render(env: str, render_mode: Any) -> None:
    """The environments draw nothing: any ``render_mode`` but None is refused."""
    if render_mode is not None:
        raise _fail(env, "render_mode", f"no render modes, got {render_mode!r}")


def action(env: str, value: Any, size: int, what: str) -> NDArray[np.float64]:
    """An action of ``step``: ``size`` finite numbers (``what``: their meaning and unit, for
    the message) as float64, one number also given bare or nested; ValueError otherwise."""
    a = np.asarray(value, dtype=np.float64)
    if size == 1:
        a = a.reshape(-1)
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{env}: an action is {size} finite {what}, got {value!r}")
    return a
