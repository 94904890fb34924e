"""Regenerate lsml_v1_circle.{safetensors,json}: a tiny format-version-1 checkpoint fixture.

Run once per format change, from the repository root: python tests/data/make_v1_checkpoint.py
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
