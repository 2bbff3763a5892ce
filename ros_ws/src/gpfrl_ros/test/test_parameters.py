"""The parameter rules every node shares, checked without ROS (:func:`gpfrl_ros.validate`)."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass

import pytest

from gpfrl_ros import ParameterError, param, validate


@dataclass(frozen=True)
class Settings:
    port: str = param("/dev/rfcomm0", "serial port", nonempty=True)
    baud: int = param(115200, "baud rate", minimum=1)
    rate_hz: float = param(20.0, "cycles per second", above=0.0)
    gain: float = param(0.5, "a fraction", minimum=0.0, maximum=1.0)
    seed: int = param(-1, "seed; -1: none", minimum=-1)
    learning: bool = param(True, "learn or only exploit")
    mode: str = param("fast", "how", choices=("fast", "slow"))
    topics: tuple[str, ...] = param((), "topics to record")
    odd: int = param(1, "an odd number", check=lambda v: None if v % 2 else "must be odd")


def test_defaults_and_a_frozen_result() -> None:
    s = validate(Settings, {})
    assert s == Settings()
    with pytest.raises(FrozenInstanceError):
        s.baud = 9600  # type: ignore[misc]


def test_an_integer_is_a_valid_float_and_becomes_one() -> None:
    s = validate(Settings, {"rate_hz": 2, "gain": 1})
    assert s.rate_hz == 2.0 and isinstance(s.rate_hz, float)
    assert isinstance(s.gain, float)


def test_a_string_array_becomes_a_tuple() -> None:
    assert validate(Settings, {"topics": ["/a", "/b"]}).topics == ("/a", "/b")


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"seed": 1e21}, "parameter 'seed': must be an integer, got 1e+21"),
        ({"seed": "soon"}, "parameter 'seed': must be an integer, got 'soon'"),
        ({"seed": True}, "parameter 'seed': must be an integer, got True"),
        ({"learning": "maybe"}, "parameter 'learning': must be true or false, got 'maybe'"),
        ({"learning": 1}, "parameter 'learning': must be true or false, got 1"),
        ({"rate_hz": "soon"}, "parameter 'rate_hz': must be a number, got 'soon'"),
        ({"rate_hz": float("inf")}, "parameter 'rate_hz': must be finite, got inf"),
        ({"rate_hz": float("nan")}, "parameter 'rate_hz': must be finite, got nan"),
        ({"rate_hz": 0.0}, "parameter 'rate_hz': must be > 0, got 0.0"),
        ({"gain": -0.1}, "parameter 'gain': must be >= 0, got -0.1"),
        ({"gain": 2}, "parameter 'gain': must be <= 1, got 2"),
        ({"baud": 0}, "parameter 'baud': must be >= 1, got 0"),
        ({"mode": "medium"}, "parameter 'mode': must be one of fast, slow, got 'medium'"),
        ({"port": ""}, "parameter 'port': must not be empty, got ''"),
        ({"port": 3}, "parameter 'port': must be a string, got 3"),
        ({"topics": [1, 2]}, "parameter 'topics': must be a list of strings, got [1, 2]"),
        ({"topics": "/a"}, "parameter 'topics': must be a list of strings, got '/a'"),
        ({"odd": 4}, "parameter 'odd': must be odd, got 4"),
    ],
)
def test_a_bad_value_is_refused_naming_the_parameter(values: dict, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        validate(Settings, values)
    assert str(info.value) == message


def test_an_unknown_parameter_is_refused() -> None:
    with pytest.raises(ParameterError, match="parameter 'rate': unknown"):
        validate(Settings, {"rate": 20.0})


def test_a_declaration_with_a_bad_default_fails_where_it_is_written() -> None:
    with pytest.raises(TypeError, match="must be > 0"):
        param(0.0, "a rate", above=0.0)
    with pytest.raises(TypeError, match="unsupported default"):
        param([1], "a list")
