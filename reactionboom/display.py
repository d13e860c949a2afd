"""Rich display in Jupyter: the HTML tables behind the result objects' ``_repr_html_``.

Pure Python (``html.escape`` on every text cell); the result objects build their rows and call
:func:`html_table`.

Examples
--------
>>> text = html_table(["a", "b"], [[1, "<x>"]], caption="t & u")
>>> text[:61]
'<table><caption>t &amp; u</caption><thead><tr><th>a</th><th>b'
>>> text[61:]
'</th></tr></thead><tbody><tr><td>1</td><td>&lt;x&gt;</td></tr></tbody></table>'
"""

from __future__ import annotations

import html
import math


def cell(value, fmt: str = ".4g") -> str:
    """The text of one cell: a float with ``fmt`` (``-`` for NaN, ``inf``), anything else by ``str``."""
    if isinstance(value, bool) or value is None:
        return "-" if value is None else ("yes" if value else "no")
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return format(value, fmt)
    return str(value)


def html_table(header, rows, *, caption: str | None = None) -> str:
    """An HTML table: ``header`` (the column names) over ``rows`` (sequences of cells, :func:`cell` text),
    every text escaped."""
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr></thead>")
    out.append("<tbody>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(cell(v))}</td>" for v in row) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


__all__ = ["cell", "html_table"]
