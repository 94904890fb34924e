"""OMPL's geometric planners as peers of cRRT and mRRT, behind the optional extra ``[ompl]``.

Importing this package does not import OMPL; constructing a planner does, and raises
:class:`OMPLUnavailableError` naming the extra where it is missing. Planner names:
:data:`PLANNERS` ("ompl-rrt", "ompl-rrtconnect", "ompl-kpiece1", "ompl-bkpiece1",
"ompl-bitrrt", "ompl-projected-rrt", "ompl-projected-rrtconnect"); :func:`make_planner` builds
one by name.
"""

from ._import import EXTRA_HINT, OMPLUnavailableError, ompl_available, ompl_version
from .config import OMPLConfig
from .constraint import AnalyticConstraint, numerical_jacobian
from .planner import PLANNERS, OMPLPlanner, PlannerSpec, ProjectedOMPLPlanner, planner_spec


def make_planner(name, problem, evaluator, config=None, constraint=None, stream=None):
    """The OMPL planner registered as ``name`` (a key of :data:`PLANNERS`, any case).

    Args:
        name: e.g. "ompl-rrt"; a projected name needs ``constraint``.
        problem: the :class:`~planners.PlanningProblem`.
        evaluator: judges each motion.
        config: an :class:`OMPLConfig` (default ``OMPLConfig()``).
        constraint: the :class:`AnalyticConstraint` of a projected planner.
        stream: the goal's random stream.

    Raises:
        InvalidConfigError: an unknown name, or a constraint missing or not wanted.
        OMPLUnavailableError: OMPL (or this planner in it) is not installed.
    """
    from ..exceptions import InvalidConfigError

    spec = PLANNERS.get(name.lower()) if isinstance(name, str) else None
    if spec is None:
        raise InvalidConfigError(f"unknown OMPL planner {name!r}; choose among {list(PLANNERS)}")
    if spec.projected:
        return ProjectedOMPLPlanner(problem, evaluator, constraint, config, name, stream)
    if constraint is not None:
        raise InvalidConfigError(f"planner {name!r} plans without a constraint; got one")
    return OMPLPlanner(problem, evaluator, config, name, stream)


__all__ = [
    "PLANNERS",
    "PlannerSpec",
    "planner_spec",
    "OMPLConfig",
    "OMPLPlanner",
    "ProjectedOMPLPlanner",
    "AnalyticConstraint",
    "numerical_jacobian",
    "make_planner",
    "OMPLUnavailableError",
    "ompl_available",
    "ompl_version",
    "EXTRA_HINT",
]
