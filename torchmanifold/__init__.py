"""torchmanifold: Locally Smooth Manifold Learning, projection and geodesic snakes in PyTorch.

Names are imported on first use (PEP 562), so that ``torchmanifold.numerics`` can pin the
numerics before torch loads; ``from torchmanifold import fit_lsml`` works as before.
"""

from ._lazy import lazy_namespace

_NAMES = {
    "LSML": "lsml",
    "Chart": "chart",
    "LSMLConfig": "config",
    "ProjectionConfig": "config",
    "SnakeConfig": "config",
    "TrainingReport": "fit",
    "fit_lsml": "fit",
    "stack_data": "fit",
    "training_key": "fit",
    "Projection": "projection",
    "ProjectionResult": "projection",
    "Snake": "snake",
    "SnakeResult": "snake",
    "StepResult": "snake",
    "NearestResult": "snake",
    "walk": "snake",
    "save": "io",
    "load": "io",
    "read_metadata": "io",
    "tensor_sha256": "io",
    "sample_projected": "sampling",
    "tangent_walk": "sampling",
    "anchor_bounds": "sampling",
    "orthonormalize": "linalg",
    "principal_angle_sin2": "linalg",
    "singular_value_ratio": "linalg",
    "TorchManifoldError": "exceptions",
    "InvalidArgumentError": "exceptions",
    "DimensionError": "exceptions",
    "InsufficientDataError": "exceptions",
    "CheckpointError": "exceptions",
}
_SUBMODULES = ("datasets", "testing", "numerics")

__all__ = [*_NAMES, *_SUBMODULES]


__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES, _SUBMODULES)
