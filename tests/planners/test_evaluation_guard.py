"""evaluate_guarded: bool verdicts (torch or NumPy) are read once, as Python bools."""

import numpy as np
import pytest
import torch

from planners import EvaluationResult
from planners.evaluation import evaluate_guarded


class _Keeps:
    """Returns the same verdict array every call, and may change it afterwards."""

    def __init__(self, valid):
        self.valid = valid

    def evaluate(self, q_from, q_to):
        return EvaluationResult(self.valid, ["ok", "wall"])


@pytest.mark.parametrize(
    "valid",
    [torch.tensor([True, False]), np.array([True, False])],
    ids=["torch", "numpy"],
)
def test_bool_verdicts_are_read_once_and_kept(valid):
    ev = _Keeps(valid)
    q = torch.zeros(2, 3)
    got = evaluate_guarded(ev, q, q)
    valid[0] = False  # the evaluator changes its array after the call
    assert got.flags == [True, False]
    assert type(got.flags[0]) is bool
    assert got.valid.tolist() == [True, False] and got.valid.dtype == torch.bool
    assert got.reasons == ["ok", "wall"]


def test_a_numpy_verdict_of_floats_is_still_checked_for_nan():
    ev = _Keeps(np.array([1.0, np.nan]))
    got = evaluate_guarded(ev, torch.zeros(2, 3), torch.zeros(2, 3))
    assert got.flags == [True, False]
    assert got.reasons == ["ok", "evaluator returned NaN"]
