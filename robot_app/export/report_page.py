"""The report's page: every segmented pose in one scrollable table, in the order given (worst first).

``index.html`` has its style inline and no script; its pictures are files beside it (the tiles under
``thumbs/``, the figures), so the folder opens in any browser, copied anywhere. A row shows the
pose's tile, key, pass and view, then its figures: the columns of every row, in the order they
first appear, a blank where a row has none (the robot's offsets, where measured). The first figure
column ranks the rows and its cells are shaded red (0 %) to green (100 %); a cell past a warning
threshold is marked.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape
from pathlib import Path

from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from robot_app.export.contact_sheet import COLOURS
from robot_app.export.robot_offsets import MARK

STYLE = """
body { font-family: sans-serif; margin: 1em; }
table { border-collapse: collapse; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { position: sticky; top: 0; background: #eee; }
td.key { text-align: left; font-family: monospace; }
.flag, td.past { color: #c00; font-weight: bold; }
.swatch { display: inline-block; width: 2em; height: 0.9em; vertical-align: middle; border: 3px solid; }
img.figure { max-width: 100%; }
"""


@dataclass(frozen=True)
class PageRow:
    """One pose of the table; ``columns`` in display form (percent, mm, ...), by column name."""

    key: str
    thumbnail: str  # path relative to the page
    pass_index: int
    view_index: int
    flagged: bool
    columns: dict[str, float]
    past: frozenset[str] = frozenset()  # the columns whose value is past a warning threshold: marked


def write_page(path: Path, title: str, notes: list[str], figures: list[str], rows: list[PageRow]) -> None:
    """Write the page: ``title``, the legend with ``notes`` under it, the ``figures`` (paths relative to the
    page), then the table of ``rows``."""
    names = list(dict.fromkeys(name for row in rows for name in row.columns))
    header = "".join(f"<th>{escape(h)}</th>" for h in ["#", "frame", "pose", "pass", "view", *names])
    body = "\n".join(_row(rank, row, names) for rank, row in enumerate(rows, 1))
    pictures = "".join(f'<p><img class="figure" src="{escape(f)}" alt="{escape(f)}"></p>' for f in figures)
    path.write_text(
        f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{escape(title)}</title>"
        f"<style>{STYLE}</style></head><body>\n<h1>{escape(title)}</h1>\n{_legend(notes)}\n{pictures}\n"
        f"<table>\n<thead><tr>{header}</tr></thead>\n<tbody>\n{body}\n</tbody></table>\n</body></html>\n"
    )


def _legend(notes: list[str]) -> str:
    items = [
        f'<li><span class="swatch" style="border-color: {_css(COLOURS[OBJECT])}"></span> object mask (outline over a '
        "light tint): what the dataset exports</li>",
        f'<li><span class="swatch" style="border-color: {_css(COLOURS[ROBOT])}"></span> robot mask</li>',
        '<li><span class="flag">flagged</span>: too little motion; no object mask is exported</li>',
        *(f"<li>{escape(note)}</li>" for note in notes),
    ]
    return '<div class="legend"><h2>Legend</h2><ul>\n' + "\n".join(items) + "\n</ul></div>"


def _row(rank: int, row: PageRow, names: list[str]) -> str:
    flag = ' <span class="flag">flagged</span>' if row.flagged else ""
    cells = [
        f"<td>{rank}</td>",
        f'<td><img src="{escape(row.thumbnail)}" alt="{escape(row.key)}" loading="lazy"></td>',
        f'<td class="key">{escape(row.key)}{flag}</td>',
        f"<td>{row.pass_index + 1}</td>",
        f"<td>{row.view_index}</td>",
    ]
    for k, name in enumerate(names):
        value = row.columns.get(name)
        shade = f' style="background: {_shade(value)}"' if k == 0 and value is not None else ""
        past = name in row.past
        marked = ' class="past"' if past else ""
        text = "" if value is None else f"{value:.2f}" + (f" {MARK}" if past else "")
        cells.append(f"<td{marked}{shade}>{text}</td>")
    return f'<tr id="{escape(row.key)}">' + "".join(cells) + "</tr>"


def _shade(percent: float) -> str:
    """Red at 0 %, through yellow, to green at 100 %."""
    return f"hsl({1.2 * min(max(percent, 0.0), 100.0):.0f}, 70%, 80%)"


def _css(colour: tuple[int, int, int]) -> str:
    return "rgb({}, {}, {})".format(*colour)
