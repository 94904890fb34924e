"""torchmanifold: Locally Smooth Manifold Learning, projection and geodesic snakes in PyTorch."""

from . import datasets, testing
from .chart import Chart
from .config import LSMLConfig, ProjectionConfig, SnakeConfig
from .exceptions import (
    CheckpointError,
    DimensionError,
    InsufficientDataError,
    InvalidArgumentError,
    TorchManifoldError,
)
from .fit import TrainingReport, fit_lsml, stack_data, training_key
from .io import load, read_metadata, save
from .linalg import orthonormalize, principal_angle_sin2, singular_value_ratio
from .lsml import LSML
from .projection import Projection, ProjectionResult
from .sampling import anchor_bounds, sample_projected, tangent_walk
from .snake import NearestResult, Snake, SnakeResult, StepResult, walk

__all__ = [
    "LSML",
    "Chart",
    "LSMLConfig",
    "ProjectionConfig",
    "SnakeConfig",
    "TrainingReport",
    "fit_lsml",
    "stack_data",
    "training_key",
    "Projection",
    "ProjectionResult",
    "Snake",
    "SnakeResult",
    "StepResult",
    "NearestResult",
    "walk",
    "save",
    "load",
    "read_metadata",
    "sample_projected",
    "tangent_walk",
    "anchor_bounds",
    "orthonormalize",
    "principal_angle_sin2",
    "singular_value_ratio",
    "TorchManifoldError",
    "InvalidArgumentError",
    "DimensionError",
    "InsufficientDataError",
    "CheckpointError",
    "datasets",
    "testing",
]
