"""Make throw-away plugin distributions on disk, as pip would install them."""

from __future__ import annotations

import pathlib
import textwrap


def make_distribution(site: pathlib.Path, dist: str, group: str, plugins: dict[str, str], version: str = "1.0") -> None:
    """Write module ``<dist>_plugins`` with `plugins` (name -> class source) registered in `group`.

    Each class source must define a class named like the plugin, CamelCased.
    """
    module = f"{dist}_plugins"
    body = "\n\n".join(textwrap.dedent(src) for src in plugins.values())
    (site / f"{module}.py").write_text(body)
    info = site / f"{dist}-{version}.dist-info"
    info.mkdir(parents=True, exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    lines = [f"[{group}]"] + [f"{name} = {module}:{camel(name)}" for name in plugins]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


def camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_"))
