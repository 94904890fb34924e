"""The compiled per-step arithmetic equals the NumPy expressions it replaces."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import VectorSpace, step_kernels

_coords = st.lists(
    st.one_of(st.floats(-2, 2), st.just(0.5), st.just(float("nan"))), min_size=1, max_size=12
)


@settings(max_examples=100, deadline=None)
@given(a=_coords, b=_coords, tiny=st.sampled_from([0.0, 1e-9, 0.3]))
def test_classify_is_the_numpy_degenerate_and_bounds_tests(a, b, tiny):
    d = min(len(a), len(b))
    q_new, q_near = np.array(a[:d]), np.array(b[:d])
    lower, upper = np.full(d, -1.0), np.full(d, 1.0)
    with np.errstate(invalid="ignore"):
        if float(np.abs(q_new - q_near).max()) <= tiny:
            want = step_kernels.DEGENERATE
        elif bool(((q_new < lower) | (q_new > upper)).any()):
            want = step_kernels.OUTSIDE
        else:
            want = step_kernels.OK
    assert step_kernels.classify(q_new, q_near, lower, upper, tiny) == want


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dim=st.integers(1, 12), norm=st.sampled_from([1, 2]))
def test_the_straight_step_is_bit_equal_and_the_screen_within_its_bound(seed, dim, norm):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-3, 3, dim), rng.uniform(-3, 3, dim)
    s = float(rng.uniform(0, 1))
    assert step_kernels.toward(a, b, s).tolist() == (a + s * (b - a)).tolist()
    space = VectorSpace(rng.uniform(0.5, 2, dim), norm)
    exact = space.distance(a, b)  # the torch reduction
    assert abs(space.screen(a, b) - exact) <= (dim + 5) * 2.0**-52 * exact
