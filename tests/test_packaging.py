"""pyproject.toml declares what the package imports, and its metadata in today's forms."""

import ast
import re
import sys
from importlib.metadata import distributions, packages_distributions

import pytest
from conftest import REPO_ROOT

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


def project() -> dict:
    return tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]


def declared_names(requirements: list[str]) -> set[str]:
    return {re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0].lower().replace("_", "-") for r in requirements}


def test_the_license_is_an_spdx_expression():
    assert project()["license"] == "MIT"  # not the table form setuptools stops reading in 2027


def test_every_third_party_module_the_package_imports_is_declared():
    """Each top-level module imported anywhere in gesture_lit/ comes from a declared distribution (scipy for
    the corpus generator's window, ...); an optional extra counts for the modules only some commands use."""
    modules = set()
    for path in (REPO_ROOT / "gesture_lit").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                modules |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.add(node.module.split(".")[0])
    third_party = modules - set(sys.stdlib_module_names) - {"gesture_lit", "__future__"}
    meta = project()
    declared = declared_names(meta["dependencies"])
    for extra in meta["optional-dependencies"].values():
        declared |= declared_names(extra)
    undeclared = {module: sorted(sources(module)) for module in third_party if not sources(module) & declared}
    assert undeclared == {}


def sources(module: str) -> set[str]:
    """The names (normalized) of the installed distributions that provide the top-level `module`: by their
    metadata, or by their files where the metadata says nothing (an extension module such as parselmouth's)."""
    names = set(packages_distributions().get(module, []))
    if not names:
        names = {
            d.metadata["Name"]
            for d in distributions()
            if any(
                f.parts[0] == module or f.name.startswith(f"{module}.")
                for f in d.files or []
                if len(f.parts) <= 2
            )
        }
    return {name.lower().replace("_", "-") for name in names}


def test_make_installs_every_extra_so_ci_runs_the_tests_that_need_them():
    """`make` (and so CI's `make test`) installs each extra pyproject.toml declares: the launcher tests run in
    CI instead of skipping, and every README command (a joblib or submitit sweep too) works after `make`."""
    makefile = (REPO_ROOT / "Makefile").read_text()
    (extras,) = re.findall(r"^EXTRAS := (.+)$", makefile, flags=re.M)
    assert sorted(extras.split(",")) == sorted(project()["optional-dependencies"])
    (install,) = [line for line in makefile.splitlines() if "pip install" in line and " -e " in line]
    assert "[$(EXTRAS)]" in install
    assert re.search(r"^\$\(STAMP\): .*\bpyproject\.toml\b.*\bMakefile\b", makefile, flags=re.M)


def test_the_launchers_extra_provides_the_launchers_the_readme_uses():
    """hydra/launcher=joblib and the submitit launchers (conf/hydra/launcher/slurm.yaml builds on them)."""
    import hydra_plugins.hydra_joblib_launcher  # noqa: F401
    import hydra_plugins.hydra_submitit_launcher  # noqa: F401

    assert declared_names(project()["optional-dependencies"]["launchers"]) == {
        "hydra-joblib-launcher",
        "hydra-submitit-launcher",
    }


def test_every_python_m_command_the_docs_give_is_a_command_module_with_main():
    """`python -m gesture_lit.<module>` in the README and docs/ names a module of `gesture_lit.commands` that
    exists and has `main` (the entry points live in one wing; an old path left in a page would fail a user)."""
    import importlib
    import re

    pages = [
        REPO_ROOT / "README.md",
        *sorted((REPO_ROOT / "docs").rglob("*.md")),
        REPO_ROOT / "sweeps" / "README.md",
    ]
    named = {m for page in pages for m in re.findall(r"python -m (gesture_lit(?:\.\w+)+)", page.read_text())}
    named.discard("gesture_lit.commands")  # `python -m gesture_lit.commands.<name>`, the pattern itself
    assert "gesture_lit.commands.score" in named  # the pattern reads the pages
    for module in sorted(named):
        assert module.startswith("gesture_lit.commands."), f"{module}: not in gesture_lit/commands/"
        assert callable(getattr(importlib.import_module(module), "main", None)), module
