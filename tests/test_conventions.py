"""Conventions of the package, checked over its source (in the spirit of python-control's
meta-tests): docstrings on every public name, the strict type-check list kept equal to the
modules that define the public API, one version, and files and functions of a size a
reader takes in at one sitting."""

from __future__ import annotations

import ast
import inspect
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pytest

import pursuit_ocp as po

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pursuit_ocp"
#: The house rules say ~400 lines a file and ~80 a function; these are the hard limits.
MAX_FILE_LINES, MAX_FUNCTION_LINES = 450, 90


def pyproject() -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        tomllib = pytest.importorskip("tomli")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


@pytest.mark.parametrize("name", po.__all__)
def test_every_public_name_has_a_numpydoc_docstring(name):
    obj = getattr(po, name)
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        return  # constants and aliases
    doc = inspect.getdoc(obj) or ""
    assert len(doc.split()) >= 5, f"pursuit_ocp.{name} has no real docstring"
    params = (
        [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        if inspect.isfunction(obj)
        else []
    )
    if len(params) >= 2:
        assert "Parameters\n----------" in doc, f"pursuit_ocp.{name}: no Parameters section"


def test_every_module_has_a_docstring():
    missing = [
        str(p.relative_to(ROOT))
        for p in PACKAGE.rglob("*.py")
        if ast.get_docstring(ast.parse(p.read_text())) is None
    ]
    assert missing == []


def test_the_strict_type_check_covers_exactly_the_modules_of_the_public_api():
    defining = {
        getattr(po, n).__module__
        for n in po.__all__
        if getattr(getattr(po, n), "__module__", "").startswith("pursuit_ocp")
    }
    strict = next(
        o["module"]
        for o in pyproject()["tool"]["mypy"]["overrides"]
        if o.get("disallow_untyped_defs")
    )
    assert set(strict) == defining | {"pursuit_ocp"}


def test_one_version():
    declared = pyproject()["project"]["version"]
    try:
        installed = version("pursuit-ocp")
    except PackageNotFoundError:
        pytest.skip("not installed: the version comes from the installed metadata")
    assert po.__version__ == installed == declared


def test_the_package_declares_its_types():
    assert (PACKAGE / "py.typed").exists()
    assert "py.typed" in pyproject()["tool"]["setuptools"]["package-data"]["pursuit_ocp"]


def test_files_and_functions_stay_small():
    too_long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text()
        if text.count("\n") > MAX_FILE_LINES:
            too_long.append(f"{path.relative_to(ROOT)}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    too_long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {n}")
    assert too_long == []
