"""Every relative link of the committed markdown (README, docs/, results/ and its tables) leads
to a file that exists: a page written by the report links only what it wrote."""

import os
import re
import subprocess

LINK = re.compile(r"\]\(([^)\s]+)\)")


def _markdown():
    return subprocess.run(["git", "ls-files", "*.md"], capture_output=True, text=True, check=True).stdout.split()


def relative_links(path: str) -> list[str]:
    """The relative targets of ``path``'s markdown links (no URL, no anchor-only link)."""
    with open(path) as f:
        targets = [m.group(1).split("#")[0] for m in LINK.finditer(f.read())]
    return [t for t in targets if t and not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def test_the_link_finder_finds_relative_links_only(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("[a](early/methods.md) [b](https://x.org/y.md) [c](#top) [d](../docs/fidelity.md#weights) ![e](glance.png)")
    assert relative_links(str(page)) == ["early/methods.md", "../docs/fidelity.md", "glance.png"]


def test_every_relative_link_of_the_committed_markdown_exists():
    missing = [f"{page}: {target}" for page in _markdown() for target in relative_links(page)
               if not os.path.exists(os.path.normpath(os.path.join(os.path.dirname(page), target)))]
    assert not missing, "links to nothing:\n" + "\n".join(missing)
