"""planners.torch_norm: the inline Euclidean norm equals torch's wherever its check picks a form."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import torch_norm


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.integers(2, 24),
    decades=st.sampled_from([0.0, 3.0, 40.0, 150.0]),
)
def test_the_form_the_check_picks_is_torchs_norm(seed, dim, decades):
    form = torch_norm.matching_form(dim)
    if form == torch_norm.NONE:
        pytest.skip("torch's norm here matches no inline form: the planners call torch")
    rng = np.random.default_rng(seed)
    for _ in range(20):
        x = np.abs(rng.standard_normal(dim)) * 10.0 ** rng.uniform(-decades, decades, dim)
        want = float(torch.linalg.vector_norm(torch.from_numpy(x), 2, -1))
        assert torch_norm.norm2(x, form) == want


def test_the_pinned_numerics_take_the_inline_norm():
    """The tests run in the pinned numerics (torch capability DEFAULT): 4 lanes, no fused tail."""
    assert [torch_norm.matching_form(d) for d in (2, 7, 10)] == [0, 0, 0]


def test_no_form_for_an_empty_dimension():
    assert torch_norm.matching_form(0) == torch_norm.NONE


def test_a_space_with_its_own_reduction_or_steer_keeps_it():
    import numpy as np

    from planners import VectorSpace
    from planners.space import Nearest

    class Halved(VectorSpace):
        def reduce(self, diff, out=None):
            return super().reduce(diff, out=out)

        def steer(self, near, nodes, query, dx):
            return nodes[near.index] + 0.5 * (query - nodes[near.index])

    space = Halved(np.ones(3), 2)
    assert space.norm_form == torch_norm.NONE  # its reduce defines the distance
    nodes, q = np.zeros((1, 3)), np.ones(3)
    lo, hi = -np.ones(3) * 9, np.ones(3) * 9
    q_new, _ = space.steer_and_check(Nearest(0, 3**0.5), nodes, q, 0.1, False, lo, hi, 1e-12)
    assert q_new.tolist() == [0.5, 0.5, 0.5]
