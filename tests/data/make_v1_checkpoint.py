"""How lsml_v1_circle.{safetensors,json}, a tiny format-version-1 checkpoint fixture, was made.

It was run, from the repository root, with torchmanifold at checkpoint format 1 (commit 8c5da08).
Since format 2, ``save`` writes format 2, so do not rerun it: the fixture is the record of an old
file that must keep loading (with the format-1 graph defaults, n_neighbours=8, cross_neighbours=2).
"""

import json
from pathlib import Path

import torch

from torchmanifold import LSMLConfig, fit_lsml, save
from torchmanifold.datasets import Circle

here = Path(__file__).parent
model, _ = fit_lsml(
    Circle(3, seed=0).sample(60, seed=1),
    LSMLConfig(manifold_dim=1, n_centres=8, n_iter=10, n_restarts=1),
)
save(model, here / "lsml_v1_circle.safetensors", extra={"purpose": "format v1 fixture"})
h = model(torch.tensor([[1.0, 0.0, 0.0]]))[0].tolist()
(here / "lsml_v1_circle.json").write_text(json.dumps({"H_at_e1": h}, indent=1) + "\n")
