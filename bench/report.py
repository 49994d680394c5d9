"""Writing a benchmark's table into its marked block of a report (docs/benchmarks.md)."""

from __future__ import annotations

from pathlib import Path


def splice(path: Path, block: str, begin: str, end: str) -> None:
    """Replace the block of ``path`` between the markers ``begin`` and ``end`` by ``block``
    (which carries the markers itself), or append it where the markers are absent."""
    text = path.read_text() if path.exists() else ""
    if begin in text and end in text:
        a, b = text.index(begin), text.index(end) + len(end)
        text = text[:a] + block.rstrip("\n") + text[b:]
    else:
        text = text.rstrip("\n") + "\n\n" + block
    path.write_text(text)
