"""The accuracy targets of the torchmanifold issue, on held-out points, float64, seeded."""

import pytest

CASES = ["sphere", "swiss_roll"]


@pytest.mark.parametrize("case", CASES)
def test_tangent_error_beats_local_pca(accuracy, case):
    r = accuracy[case]
    assert r.tangent_error_mean <= r.pca_tangent_error_mean, r


@pytest.mark.parametrize("case", CASES)
def test_rank_deficient_share_under_one_percent(accuracy, case):
    assert accuracy[case].rank_deficient_share < 0.01, accuracy[case]


@pytest.mark.parametrize("case", CASES)
def test_projection_within_001_at_p95(accuracy, case):
    r = accuracy[case]
    assert r.projection_converged_share == 1.0, r
    assert r.projection_error_p95 < 0.01, r


def test_sphere_geodesics_within_two_percent_at_p95(accuracy):
    assert accuracy["sphere"].geodesic_rel_error_p95 < 0.02, accuracy["sphere"]


def test_swiss_roll_near_geodesics_within_two_percent_at_p95(accuracy):
    assert accuracy["swiss_roll"].geodesic_rel_error_p95 < 0.02, accuracy["swiss_roll"]


@pytest.mark.parametrize("case", CASES)
def test_heldout_pair_error_small(accuracy, case):
    assert accuracy[case].heldout_pair_error < 1e-2, accuracy[case]
