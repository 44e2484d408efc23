"""The longest integration step is the engine's (kMaxStepLimit, model_spec.hpp, the watched
contact roots' refresh interval): the configuration's simulation.max_step_us holds to it."""

from __future__ import annotations

import pytest

from beltcore import _core
from beltcore.config import SimulationConfig


def test_max_step_us_is_bounded_by_the_engines_limit():
    limit_s = _core.SPEC_LIMITS["max_step_s"]
    assert limit_s == 50e-6
    field = SimulationConfig.model_fields["max_step_us"]
    upper = next(m.le for m in field.metadata if getattr(m, "le", None) is not None)
    assert upper * 1e-6 == pytest.approx(limit_s, rel=1e-15)
    # the default is the longest step allowed, and resolves to a spec within it
    assert field.default == upper
    assert field.default * 1e-6 <= limit_s
