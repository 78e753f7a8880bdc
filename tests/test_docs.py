"""The documentation: every page in the site's navigation, the gallery complete."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from cotransport import shipped

ROOT = Path(__file__).resolve().parents[1]


def _nav_pages(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [p for v in node.values() for p in _nav_pages(v)]
    if isinstance(node, list):
        return [p for v in node for p in _nav_pages(v)]
    return []


def test_every_page_is_in_the_site_navigation() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = set(_nav_pages(config["nav"]))
    pages = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md")}
    assert pages == nav


def test_the_gallery_shows_every_shipped_scenario() -> None:
    page = (ROOT / "docs" / "gallery.md").read_text()
    shown = re.findall(r"^## (\S+)$", page, flags=re.M)
    assert shown == shipped.names()
    for name in shown:
        assert f"](gallery/{name}.png)" in page
        assert (ROOT / "docs" / "gallery" / f"{name}.png").stat().st_size > 10_000
        assert f"`cotransport run {name} --out runs/{name}`" in page
