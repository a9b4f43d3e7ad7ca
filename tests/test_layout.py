"""The layout shows the architecture, and the code keeps to the project's size limits.

- Each layer imports only the layers below it: ``plans``, ``search``, ``runtime``, ``stages``,
  then ``pretrain`` and ``pipeline`` side by side (then the baselines and the command line).
- No module over 400 lines, no function over 80, and none but constructors with more than 8
  parameters, beside the exceptions named here with their reason.
- Every package's docstring names each of its modules, and the README's layout each package.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dcte_sb3"
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80
MAX_PARAMETERS = 8

#: what each layer may not import: the layers above it
NOT_IMPORTED_BY = {
    "plans": {"search", "runtime", "stages", "pretrain", "pipeline", "baselines", "cli", "reports", "rl", "envs"},
    "search": {"runtime", "stages", "pretrain", "pipeline", "baselines", "cli", "reports"},
    "runtime": {"stages", "pretrain", "pipeline", "baselines", "cli", "reports"},
    "stages": {"pretrain", "pipeline", "baselines", "cli"},
    # offline training over the stages' windows: beside the pipeline, above the stages
    "pretrain": {"pipeline", "baselines", "cli"},
    "pipeline": {"pretrain", "baselines", "cli"},
}

#: functions allowed more than MAX_PARAMETERS parameters, and why (at most three)
MANY_PARAMETERS = {
    # the trainer every learned stage injects: SB3's `learn` arguments and the stop rules, each
    # a keyword with a default, as SB3's own `DQN.__init__` takes its knobs
    "rl/training.py:train_on_grid",
    # a stage Hydra builds (pipeline/plan_individually=shared_policy): its keyword-only knobs
    # are its config group's keys, documented in docs/configuration.md
    "stages/shared_policy.py:learn_shared_policy_paths",
}


def _modules() -> list[Path]:
    return sorted(path for path in PACKAGE.rglob("*.py") if "__pycache__" not in path.parts)


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _parameters(function: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    args = function.args
    names = [arg.arg for arg in (*args.posonlyargs, *args.args, *args.kwonlyargs)]
    return len([name for name in names if name not in ("self", "cls")])


def _imported_layers(tree: ast.AST) -> set[str]:
    layers = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("dcte_sb3."):
            layers.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            layers |= {alias.name.split(".")[1] for alias in node.names if alias.name.startswith("dcte_sb3.")}
    return layers


@pytest.mark.parametrize("layer", sorted(NOT_IMPORTED_BY))
def test_each_layer_imports_only_the_layers_below_it(layer):
    wrong = {}
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        above = _imported_layers(ast.parse(path.read_text())) & NOT_IMPORTED_BY[layer]
        if above:
            wrong[str(path.relative_to(PACKAGE))] = sorted(above)
    assert not wrong, f"{layer} imports layers above it: {wrong}"


def test_no_module_over_the_line_limit():
    long = {str(p.relative_to(PACKAGE)): n for p in _modules() if (n := p.read_text().count("\n")) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_function_over_the_line_limit():
    long = {}
    for path in _modules():
        for function in _functions(ast.parse(path.read_text())):
            lines = function.end_lineno - function.lineno + 1
            if lines > MAX_FUNCTION_LINES:
                long[f"{path.relative_to(PACKAGE)}:{function.name}"] = lines
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_only_constructors_and_named_exceptions_take_many_parameters():
    assert len(MANY_PARAMETERS) <= 3
    many = {}
    for path in _modules():
        for function in _functions(ast.parse(path.read_text())):
            name = f"{path.relative_to(PACKAGE)}:{function.name}"
            if function.name != "__init__" and name not in MANY_PARAMETERS and _parameters(function) > MAX_PARAMETERS:
                many[name] = _parameters(function)
    assert not many, f"functions with more than {MAX_PARAMETERS} parameters: {many}"


def _packages() -> list[Path]:
    return sorted(init.parent for init in PACKAGE.rglob("__init__.py") if "__pycache__" not in init.parts)


@pytest.mark.parametrize("package", _packages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_each_package_docstring_names_its_modules(package):
    doc = ast.get_docstring(ast.parse((package / "__init__.py").read_text())) or ""
    children = [p.stem for p in package.glob("*.py") if p.stem not in ("__init__", "conftest")]
    children += [p.name for p in package.iterdir() if (p / "__init__.py").exists()]
    missing = [name for name in children if not re.search(rf"(``|`|\.){re.escape(name)}(``|`|\b)", doc)]
    assert not missing, f"{package.relative_to(ROOT)}'s docstring does not name {missing}"


def test_readme_layout_names_every_package():
    readme = (ROOT / "README.md").read_text()
    layout = readme[readme.index("## Layout") :]
    top = [p for p in PACKAGE.iterdir() if (p / "__init__.py").exists()]
    missing = [p.name for p in top if f"`dcte_sb3/{p.name}/`" not in layout]
    assert not missing, f"README's layout does not name {missing}"


RUFF = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")


@pytest.mark.skipif(not Path(RUFF).exists(), reason="ruff is not installed (the test extra installs it)")
def test_cyclomatic_complexity_within_the_limit():
    """Ruff's C90 at the project's max-complexity (pyproject.toml), as SB3 runs it."""
    done = subprocess.run([RUFF, "check", "--select", "C90", str(PACKAGE)], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
