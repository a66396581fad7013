"""A griffe extension for the docs build: the docstrings' Sphinx roles become mkdocstrings cross-references.

The docstrings are Markdown (tables, headings) with Sphinx-style roles for references, which read well in
``help()``: ``:class:`~marine_formation.envs.FormationConfig```, ``:func:`collect```, ``:mod:`.run```. Each
role becomes ``[`name`][full.path]``, resolved as Sphinx would: absolute, relative to the module
(``.run``) or by name in the object's scope (its members, its parents', its module's, imports included).
A role that resolves to nothing is logged as a warning, which fails the strict build; one that resolves
outside the package (numpy, say) stays inline code.
"""

from __future__ import annotations

import logging
import re

import griffe

ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj):`(~?)([\w.]+)`")
logger = logging.getLogger("mkdocs.plugins.griffe_roles")  # a warning here fails the strict build
PACKAGE = "marine_formation"


def _lookup(obj: griffe.Object, name: str) -> griffe.Object | griffe.Alias | None:
    head, _, rest = name.partition(".")
    scope = obj
    while scope is not None:
        if head in scope.members:
            found = scope.members[head]
            try:
                return found[rest] if rest else found
            except (KeyError, griffe.AliasResolutionError):
                return None
        scope = scope.parent
    return None


def resolve(obj: griffe.Object, target: str) -> str | None:
    """The full path of ``target`` seen from ``obj``; None where it cannot be found."""
    module = obj if obj.is_module else obj.module
    if target.startswith("."):
        base = module if module.is_init_module else module.parent
        target = f"{base.path}{target}"
    if target.split(".")[0] == PACKAGE:
        try:
            found = obj.package[target[len(PACKAGE) + 1:]] if target != PACKAGE else obj.package
        except (KeyError, griffe.AliasResolutionError):
            return None
    else:
        found = _lookup(obj, target)
    if found is None:
        return None
    try:
        return found.final_target.path if found.is_alias else found.path
    except griffe.AliasResolutionError:  # an import from outside the loaded package
        return found.target_path


def rewrite(obj: griffe.Object, text: str) -> str:
    def replace(match: re.Match) -> str:
        short, target = match.group(1), match.group(2)
        shown = target.split(".")[-1] if short else target.lstrip(".")
        path = resolve(obj, target)
        if path is None:
            logger.warning(f"{obj.path}: cannot resolve the cross-reference {match.group(0)}")
            return f"`{shown}`"
        if path.split(".")[0] != PACKAGE:
            return f"`{shown}`"
        return f"[`{shown}`][{path}]"

    return ROLE.sub(replace, text)


class SphinxRoles(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        stack = [pkg]
        while stack:
            obj = stack.pop()
            if obj.docstring is not None:
                obj.docstring.value = rewrite(obj, obj.docstring.value)
            stack.extend(m for m in obj.members.values() if not m.is_alias)
