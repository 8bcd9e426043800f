"""The runtime's value types keep their dataclass semantics under :func:`gnc.runtime.types.fast_init`."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from gnc.runtime.kalman import UpdateResult
from gnc.runtime.rover import Command
from gnc.runtime.types import Measurement, RoverState, fast_init


@pytest.mark.parametrize("cls", [RoverState, Measurement, UpdateResult, Command])
def test_fast_init_keeps_the_generated_signature_and_freezing(cls):
    fields = dataclasses.fields(cls)
    params = list(inspect.signature(cls).parameters.values())
    assert [p.name for p in params] == [f.name for f in fields]
    assert [p.default for p in params] == [inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default
                                           for f in fields]
    values = [float(i) for i in range(len(fields))]
    a, b = cls(*values), cls(**{f.name: v for f, v in zip(fields, values)})
    assert a == b and dataclasses.astuple(a) == tuple(values)
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(a, fields[0].name, 1.0)
    with pytest.raises(TypeError):
        cls()
    assert dataclasses.replace(a, **{fields[0].name: -1.0}) == cls(-1.0, *values[1:])


def test_fast_init_defaults_and_refusals():
    s = RoverState(1.0, 2.0, 3.0, 0.1, 0.2, 0.3)
    assert s.wheel_v is None and s.wheel_omega is None
    m = Measurement("gps", "position", 0.0, np.zeros(2), np.eye(2), True)
    assert m.R_gain is None

    @dataclasses.dataclass(frozen=True, slots=True)
    class WithFactory:
        items: list = dataclasses.field(default_factory=list)

    with pytest.raises(TypeError, match="generated __init__"):
        fast_init(WithFactory)

    @dataclasses.dataclass(frozen=True, slots=True)
    class WithPost:
        x: float

        def __post_init__(self) -> None:
            pass

    with pytest.raises(TypeError, match="__post_init__"):
        fast_init(WithPost)
