"""The numpy monitor equals RTAMT 0.4.10 offline discrete-time robustness at every sample."""

import logging

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from mtl_strategies import (
    SETTINGS,
    formulas,
    rtamt_expressible,
    rtamt_robustness,
    rtamt_text,
    traces,
)

from cegis.runtime.mtl.formula import to_text
from cegis.runtime.mtl.monitor import robustness

logging.getLogger().setLevel(logging.ERROR)  # RTAMT warns about undeclared-variable lookups

DTS = (1.0, 0.1, 0.05, 0.25)


def check_agreement(data) -> None:
    dt = data.draw(st.sampled_from(DTS), label="dt")
    formula = data.draw(formulas(4, dt).filter(rtamt_expressible), label="formula")
    signals = data.draw(traces(), label="signals")
    ours = robustness(formula, signals, dt)
    theirs = rtamt_robustness(rtamt_text(formula, dt), signals)
    np.testing.assert_allclose(
        ours, theirs, rtol=0, atol=1e-9, err_msg=f"{to_text(formula)} at dt={dt}"
    )


@settings(max_examples=examples(150), **SETTINGS)
@given(st.data())
def test_random_formulas_match_rtamt(data):
    check_agreement(data)


@pytest.mark.slow
@settings(max_examples=examples(3000), **SETTINGS)
@given(st.data())
def test_random_formulas_match_rtamt_many(data):
    check_agreement(data)
