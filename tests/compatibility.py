"""docs/libraries.md's compatibility table, read by the tests that check it against what is installed."""

import re
from importlib.metadata import version
from pathlib import Path

TABLE_PAGE = Path(__file__).resolve().parents[1] / "docs" / "libraries.md"


def table() -> dict[str, str]:
    """library -> the 'version tested' cell."""
    body = re.search(r"<!-- compatibility-table -->\n(.*?)<!-- /compatibility-table -->", TABLE_PAGE.read_text(), re.S)
    rows = [line.split("|")[1:3] for line in body.group(1).splitlines()[2:] if line.startswith("|")]
    return {name.strip(): cell.strip() for name, cell in rows}


def check(library: str, *distributions: str) -> None:
    """Every distribution's installed version appears in ``library``'s row."""
    cell = table()[library]
    for dist in distributions:
        assert version(dist) in re.findall(r"\d+(?:\.\d+)+", cell), \
            f"{dist} {version(dist)} is installed; docs/libraries.md says {library}: {cell}"
