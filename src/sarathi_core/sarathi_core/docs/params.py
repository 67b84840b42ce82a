"""Parameter tables of the docs, generated from the `ParameterSpec`s the code declares.

Each page under ``docs/components/`` holds, between the markers::

    <!-- params:begin path_planner -->
    ...
    <!-- params:end -->

the parameters of that component and of each of its plugins (name, type, default, range,
whether it can change live, description). `./sarathi docs` rewrites those blocks in place;
`./sarathi docs --check` (and ``test/docs/test_param_docs.py``) says which pages are stale.

Components are found only through the ``sarathi.components`` entry-point group and their
plugins only through the group their interface names (``sarathi.planners``, ...): this module
never imports a component package by name, so the framework base stays below them.

Rendering and rewriting (`render_block`, `rewrite`, `stale_pages`) are pure functions of
`ComponentParameters`; only `declared_parameters` reads the installed entry points.
"""

from __future__ import annotations

import dataclasses
import logging
import pathlib
import re
from collections.abc import Mapping, Sequence

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import discover, registered_class

logger = logging.getLogger(__name__)

COMPONENT_GROUP = "sarathi.components"
#: The command that rewrites the tables; every stale report names it.
FIX_COMMAND = "./sarathi docs"

BEGIN = re.compile(r"<!-- params:begin (?P<name>[A-Za-z0-9_.-]+) -->\n")
END = "<!-- params:end -->"
_BLOCK = re.compile(
    r"(?P<begin><!-- params:begin (?P<name>[A-Za-z0-9_.-]+) -->\n)(?P<body>.*?)(?P<end><!-- params:end -->)", re.DOTALL
)


@dataclasses.dataclass(frozen=True)
class PluginParameters:
    """One plugin of a component's group and what it declares (as ``<plugin>.<name>``)."""

    name: str
    target: str  # "module:Class" of its entry point
    specs: tuple[ParameterSpec, ...]
    error: str = ""  # why its class could not be read, if it could not


@dataclasses.dataclass(frozen=True)
class ComponentParameters:
    """One registered component: its own parameters and its plugins'."""

    name: str
    target: str
    specs: tuple[ParameterSpec, ...]
    plugin_group: str = ""
    plugins: tuple[PluginParameters, ...] = ()


# ------------------------------------------------------------------ discovery
def declared_parameters() -> dict[str, ComponentParameters]:
    """Every component registered under ``sarathi.components``, by name, with its plugins.

    Raises:
        SarathiError: a component's class does not import (its parameters cannot be read).
    """
    found: dict[str, ComponentParameters] = {}
    for name, info in discover(COMPONENT_GROUP).items():
        cls = registered_class(COMPONENT_GROUP, name)
        if cls is None or not hasattr(cls, "parameter_specs"):
            raise SarathiError(
                f"component '{name}' ({info.target}) does not import, or is not a component",
                code=ErrorCode.PLUGIN_LOAD_FAILED,
                hint=f"python -c 'import {info.target.partition(':')[0]}' shows why",
            )
        interface = getattr(cls, "PLUGIN_INTERFACE", None)
        group = getattr(interface, "GROUP", "") if interface is not None else ""
        plugins = []
        for plugin, plugin_info in discover(group).items() if group else ():
            plugin_cls = registered_class(group, plugin)
            if plugin_cls is None:
                logger.warning("plugin %s of %s does not import; its parameters are left out", plugin, group)
                plugins.append(PluginParameters(plugin, plugin_info.target, (), error="does not import"))
                continue
            plugins.append(PluginParameters(plugin, plugin_info.target, tuple(getattr(plugin_cls, "parameters", ()))))
        found[name] = ComponentParameters(name, info.target, tuple(cls.parameter_specs()), group, tuple(plugins))
    return found


# ------------------------------------------------------------------ rendering
def _type(spec: ParameterSpec) -> str:
    value = spec.default
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        element = {frozenset({bool}): "bool", frozenset({int}): "integer", frozenset({str}): "string"}.get(
            frozenset(kinds), "double"
        )
        return f"{element}[]"
    return {bool: "bool", int: "integer", float: "double", str: "string"}.get(type(value), type(value).__name__)


def _literal(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return f'"{value}"' if value == "" else value
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return str(value)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _code(text: str) -> str:
    return f"`{text}`" if text else ""


def render_table(specs: Sequence[ParameterSpec], prefix: str = "") -> str:
    """A Markdown table of `specs`, names with `prefix` (e.g. ``rrt_connect.``)."""
    lines = ["| name | type | default | range | live | description |", "|---|---|---|---|---|---|"]
    for spec in specs:
        description = spec.description + ("" if spec.persist else " Not remembered across starts.")
        lines.append(
            "| "
            + " | ".join(
                (
                    _code(prefix + spec.name),
                    _type(spec),
                    _code(_literal(spec.default)),
                    _cell(spec.allowed),
                    "no (read-only)" if spec.read_only else "yes",
                    _cell(description),
                )
            )
            + " |"
        )
    return "\n".join(lines)


def render_block(component: ComponentParameters) -> str:
    """The generated text between a component's markers (ends with a newline)."""
    parts = [
        f"<!-- generated by `{FIX_COMMAND}` from the ParameterSpecs of {component.target} "
        "and its plugins; edit the code, not this table -->",
        "",
        f"Parameters of `{component.name}` (`./sarathi param list {component.name}`):",
        "",
        render_table(component.specs),
    ]
    # plugins declaring the same parameters share one table (the OMPL planners, for example)
    groups: dict[str, list[PluginParameters]] = {}
    for plugin in component.plugins:
        if plugin.specs:
            groups.setdefault(render_table(plugin.specs, "<plugin>."), []).append(plugin)
    for plugins in groups.values():
        names = ", ".join(f"`{p.name}`" for p in plugins)
        word = "Plugin" if len(plugins) == 1 else "Plugins"
        prefix = f"{plugins[0].name}." if len(plugins) == 1 else "<plugin>."
        parts += [
            "",
            f"{word} {names} (group `{component.plugin_group}`), as `{prefix}<name>`:",
            "",
            render_table(plugins[0].specs, prefix),
        ]
    bare = [p.name for p in component.plugins if not p.specs and not p.error]
    if bare:
        parts += ["", "Plugins without parameters of their own: " + ", ".join(f"`{n}`" for n in bare) + "."]
    broken = [p for p in component.plugins if p.error]
    if broken:
        parts += ["", "Not readable: " + ", ".join(f"`{p.name}` ({p.target}: {p.error})" for p in broken) + "."]
    return "\n".join(parts) + "\n"


def stub_page(component: ComponentParameters) -> str:
    """A new page for a component that has none yet."""
    return (
        f"# {component.name}\n\nRole and interface: to be written.\n\n## Parameters\n\n"
        f"<!-- params:begin {component.name} -->\n{render_block(component)}{END}\n"
    )


# ------------------------------------------------------------------ rewriting
def rewrite(text: str, components: Mapping[str, ComponentParameters]) -> tuple[str, list[str]]:
    """(`text` with every parameter block regenerated, the components whose block changed).

    Raises:
        SarathiError: a block names a component that is not registered, or a marker is unclosed.
    """
    changed: list[str] = []
    if len(BEGIN.findall(text)) != len(_BLOCK.findall(text)):
        raise SarathiError(
            "a '<!-- params:begin NAME -->' marker has no '<!-- params:end -->'",
            code=ErrorCode.INVALID_REQUEST,
            hint="close every block with <!-- params:end -->",
        )

    def replace(match: re.Match) -> str:
        name = match["name"]
        if name not in components:
            raise SarathiError(
                f"a parameter block names '{name}', which is not a registered component",
                code=ErrorCode.INVALID_REQUEST,
                hint=f"components (entry-point group {COMPONENT_GROUP}): {', '.join(components)}",
            )
        body = render_block(components[name])
        if body != match["body"]:
            changed.append(name)
        return match["begin"] + body + match["end"]

    return _BLOCK.sub(replace, text), changed


def documented(text: str) -> list[str]:
    """The components that have a parameter block in `text`."""
    return [m["name"] for m in _BLOCK.finditer(text)]


@dataclasses.dataclass(frozen=True)
class Staleness:
    """What `stale_pages` found: pages whose tables differ, components without a table."""

    pages: dict[pathlib.Path, list[str]]  # page -> stale components
    missing: list[str]  # components with no block on any page

    @property
    def ok(self) -> bool:
        return not self.pages and not self.missing

    def report(self) -> str:
        lines = [f"{page}: stale parameter table of {', '.join(names)}" for page, names in self.pages.items()]
        lines += [f"no parameter table of component '{name}' under docs/components/" for name in self.missing]
        if lines:
            lines.append(
                f"the code declares other parameters than the docs show; run '{FIX_COMMAND}' "
                "and commit the pages it rewrites"
            )
        return "\n".join(lines)


def component_pages(docs_dir: pathlib.Path) -> list[pathlib.Path]:
    return sorted((docs_dir / "components").glob("*.md"))


def _scan(
    docs_dir: pathlib.Path, components: Mapping[str, ComponentParameters]
) -> tuple[list[tuple[pathlib.Path, str, list[str]]], set[str]]:
    """([(page, its regenerated text, the components whose block changed)], the documented components)."""
    scanned, seen = [], set()
    for page in component_pages(docs_dir):
        text = page.read_text(encoding="utf-8")
        seen.update(documented(text))
        scanned.append((page, *rewrite(text, components)))
    return scanned, seen


def stale_pages(docs_dir: pathlib.Path, components: Mapping[str, ComponentParameters]) -> Staleness:
    """Which pages of `docs_dir`/components hold tables that differ from `components`."""
    scanned, seen = _scan(docs_dir, components)
    return Staleness(
        {page: changed for page, _, changed in scanned if changed}, [name for name in components if name not in seen]
    )


def write_pages(docs_dir: pathlib.Path, components: Mapping[str, ComponentParameters]) -> list[pathlib.Path]:
    """Rewrite every stale table in place, and add a page for a component that has none;
    the pages written."""
    scanned, seen = _scan(docs_dir, components)
    written: list[pathlib.Path] = []
    for page, text, changed in scanned:
        if changed:
            page.write_text(text, encoding="utf-8")
            written.append(page)
    for name, component in components.items():
        if name not in seen:
            page = docs_dir / "components" / f"{name}.md"
            page.parent.mkdir(parents=True, exist_ok=True)
            if page.exists():  # a page without markers: append the block
                page.write_text(
                    page.read_text(encoding="utf-8").rstrip("\n") + "\n\n## Parameters\n\n"
                    f"<!-- params:begin {name} -->\n{render_block(component)}{END}\n",
                    encoding="utf-8",
                )
            else:
                page.write_text(stub_page(component), encoding="utf-8")
            written.append(page)
    return written
