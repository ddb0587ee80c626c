"""The packages' layering, read from the code: a package imports only those below it.

bob_description (the model, shared ROS helpers) <- bob_retarget (clips) <- bob_sim
(simulator, envs, apps) <- bob_policy (training, policies, the policy node); bob_viewer
reads what the apps publish. bob_sim asks bob_policy for what an app needs through
its `app_plan` executable, not by import (bob_sim.apps.definitions.ask_policy_package).
"""
import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
BELOW = {
    "bob_description": set(),
    "bob_retarget": {"bob_description"},
    "bob_sim": {"bob_description", "bob_retarget", "bob_viewer"},   # bob_viewer: `./bob view --live` only
    "bob_policy": {"bob_description", "bob_retarget", "bob_sim"},
}
OURS = set(BELOW) | {"bob_viewer", "bob_interfaces"}


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("package", sorted(BELOW))
def test_a_package_imports_only_the_packages_below_it(package):
    wrong = sorted({f"{p.relative_to(SRC)} imports {name}"
                    for p in (SRC / package / package).rglob("*.py")
                    for name in _imports(p) if name in OURS - BELOW[package] - {package, "bob_interfaces"}})
    assert not wrong, wrong


def test_every_package_folder_says_what_it_holds():
    """Each subpackage's __init__.py opens with a docstring: the layout table's sentence."""
    missing = [str(p.relative_to(SRC)) for pkg in BELOW for p in (SRC / pkg / pkg).rglob("__init__.py")
               if p.parent != SRC / pkg / pkg and not ast.get_docstring(ast.parse(p.read_text()))]
    assert not missing, missing
