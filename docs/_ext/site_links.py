"""After an HTML build, every link inside the site must lead to a file of the site.

Scans the written pages for ``href``/``src`` attributes that are relative (no scheme, not a
fragment alone) and warns, an error under ``-W``, for each one whose file is not in the
output. Links out of the site (``https://...``) are not followed: the build has no network.
"""

import html.parser
import pathlib
import urllib.parse

from sphinx.util import logging

LOGGER = logging.getLogger(__name__)


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        self.links += [value for name, value in attrs if name in ("href", "src") and value]


def dead_links(outdir: pathlib.Path) -> list[tuple[pathlib.Path, str]]:
    """Returns ``(page, link)`` for every relative link of ``outdir``'s pages that leads nowhere.

    Args:
        outdir: an HTML build's output folder.
    """
    dead = []
    for page in sorted(outdir.rglob("*.html")):
        if "_static" in page.parts or "replays" in page.parts:
            continue  # themes' own files and exported Meshcat replays (self-contained)
        parser = _Links()
        parser.feed(page.read_text(errors="replace"))
        for link in parser.links:
            parts = urllib.parse.urlsplit(link)
            if parts.scheme or parts.netloc or not parts.path:
                continue
            target = (page.parent / urllib.parse.unquote(parts.path)).resolve()
            if not target.exists():
                dead.append((page.relative_to(outdir), link))
    return dead


def _check(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    for page, link in dead_links(pathlib.Path(app.outdir)):
        LOGGER.warning("dead link inside the site: %s -> %s", page, link, type="vfdrake")


def setup(app):
    """Checks the links once the pages (and the notebooks' replays) are written."""
    app.connect("build-finished", _check, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
