"""The [ompl] extra is optional: planners imports without it, and asking for an OMPL planner
without it is a clear error naming the extra (these run whether or not OMPL is installed)."""

import ast
import sys
from pathlib import Path

import pytest
import torch

from planners import FreeEvaluator, PlanningProblem
from planners.ompl import OMPLUnavailableError, make_planner, ompl_available

PLANNERS_DIR = Path(__file__).resolve().parents[2] / "planners"


def _module_level_imports(tree: ast.Module) -> list[str]:
    """Modules imported outside any function or class body of a module."""
    names, todo = [], list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.append(node.module or "")
        elif isinstance(node, (ast.If, ast.Try, ast.With)):
            todo += [n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom))]
    return names


def test_no_module_of_planners_imports_ompl_when_imported():
    """OMPL is imported inside functions only (when a planner is built), so importing
    planners or planners.ompl never needs the extra."""
    hits = []
    for src in sorted(PLANNERS_DIR.rglob("*.py")):
        for name in _module_level_imports(ast.parse(src.read_text())):
            if name == "ompl" or name.startswith("ompl."):
                hits.append(f"{src.relative_to(PLANNERS_DIR)}: {name}")
    assert hits == []


def test_an_ompl_planner_without_the_extra_is_an_error_naming_it(monkeypatch):
    for name in ("ompl", "ompl.base", "ompl.geometric", "ompl.util"):
        monkeypatch.setitem(sys.modules, name, None)  # as if the extra were not installed
    p = PlanningProblem(torch.zeros(2), torch.full((2,), 0.5), -torch.ones(2), torch.ones(2),
                        tolerance=0.1)  # fmt: skip
    assert not ompl_available()
    with pytest.raises(OMPLUnavailableError) as e:
        make_planner("ompl-rrt", p, FreeEvaluator())
    assert "planner 'ompl-rrt' needs the optional extra [ompl]" in str(e.value)
    assert "pip install 'manifold-rrt[ompl]'" in str(e.value)
