"""What the documentation site is built from (the strict build itself runs in `make docs`)."""

import re
from pathlib import Path

import nbformat
import pytest

from marine_formation.scenarios import scenario_table

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_the_scenario_table_in_the_docs_is_the_suite():
    assert scenario_table() in (ROOT / "docs" / "scenarios.md").read_text()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebooks_carry_their_executed_outputs(path):
    """The site renders the notebooks as committed (``make notebooks`` executes them): every code cell ran,
    in order, and none raised."""
    cells = [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    counts = [c.get("execution_count") for c in cells]
    assert None not in counts and counts == sorted(counts), f"{path.name}: run `make notebooks`"
    assert not any(o.get("output_type") == "error" for c in cells for o in c.get("outputs", []))
    assert any(c.get("outputs") for c in cells)


def test_every_page_in_the_nav_exists():
    """mkdocs.yml's nav names only pages that exist or that docs/gen_pages.py generates."""
    nav = re.findall(r"^\s+- [^:]+: (\S+)$", (ROOT / "mkdocs.yml").read_text(), re.M)
    generated = {"envs/", "notebooks/", "reference/", "reproduction-figures.md"}
    assert len(nav) >= 14
    for page in nav:
        assert page in generated or (ROOT / "docs" / page).exists(), page


def test_the_api_reference_covers_every_public_module():
    """docs/gen_pages.py lists the reference's modules by hand (in reading order): none may be forgotten."""
    import ast

    tree = ast.parse((ROOT / "docs" / "gen_pages.py").read_text())
    listed = next(ast.literal_eval(node.value) for node in tree.body
                  if isinstance(node, ast.Assign) and node.targets[0].id == "PUBLIC_MODULES")
    package = ROOT / "marine_formation"
    modules = {".".join(("marine_formation",) + p.relative_to(package).with_suffix("").parts).removesuffix(".__init__")
               for p in package.rglob("*.py") if not any(part.startswith("_") and part != "__init__.py"
                                                         for part in p.relative_to(package).parts)}
    assert sorted(modules - set(listed)) == [] and sorted(set(listed) - modules) == []


def test_docstrings_use_markdown_tables():
    """The site renders docstrings as Markdown: a reStructuredText table would come out as a row of '='."""
    import ast

    for path in (ROOT / "marine_formation").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef)) and ast.get_docstring(node):
                assert not re.search(r"^\s*={3,}\s+={3,}", ast.get_docstring(node), re.M), f"{path}: {node}"


def test_the_getting_started_page_owns_its_text_and_its_code_is_the_readmes():
    """docs/index.md holds its own text (no snippet of the README); its commands and quickstart code are the
    README's, which tests/test_readme.py runs."""
    page, readme = (ROOT / "docs" / "index.md").read_text(), (ROOT / "README.md").read_text()
    assert "--8<--" not in page
    blocks = re.findall(r"```(?:bash|python)\n(.*?)```", page, re.S)
    assert len(blocks) == 2 and all(block in readme for block in blocks)
