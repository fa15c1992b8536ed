"""Rendering a report: the Markdown subset to HTML, the page, the numbers as JSON."""

from __future__ import annotations

import base64
import html
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .content import Figure, Table


# ------------------------------------------------------------------------------ text
def _inline(text: str) -> str:
    """Escape, then the inline Markdown subset: `code`, **bold**, *italic*."""
    parts = re.split(r"(`[^`]+`)", text)
    out = []
    for part in parts:
        if len(part) > 1 and part.startswith("`") and part.endswith("`"):
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
            continue
        s = html.escape(part)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"(?<![*\w])\*(?!\s)(.+?)(?<!\s)\*(?![*\w])", r"<em>\1</em>", s)
        out.append(s)
    return "".join(out)


def markdown_to_html(text: str) -> str:
    """The report's Markdown subset as HTML (paragraphs, headings, lists, code blocks)."""
    blocks = []
    lines = text.strip("\n").splitlines()
    i = 0
    para: list[str] = []

    def flush() -> None:
        if para:
            blocks.append(f"<p>{_inline(' '.join(s.strip() for s in para))}</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if stripped.startswith("```"):
            flush()
            code = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith("```"):
                code.append(lines[i])
                i += 1
            blocks.append(f"<pre><code>{html.escape(chr(10).join(code))}</code></pre>")
        elif not stripped:
            flush()
        elif m := re.match(r"^(#{1,4})\s+(.*)$", stripped):
            flush()
            level = len(m.group(1)) + 2  # section titles are h2, so "#" in text is h3
            blocks.append(f"<h{min(level, 6)}>{_inline(m.group(2))}</h{min(level, 6)}>")
        elif stripped.startswith(("- ", "* ")):
            flush()
            items = []
            while i < len(lines) and lines[i].strip().startswith(("- ", "* ")):
                item = lines[i].strip()[2:]
                while (
                    i + 1 < len(lines)
                    and lines[i + 1].startswith("  ")
                    and not lines[i + 1].strip().startswith(("- ", "* "))
                    and lines[i + 1].strip()
                ):
                    i += 1
                    item += " " + lines[i].strip()
                items.append(f"<li>{_inline(item)}</li>")
                i += 1
            blocks.append("<ul>" + "".join(items) + "</ul>")
            continue
        else:
            para.append(line)
        i += 1
    flush()
    return "\n".join(blocks)


_NUMERIC = re.compile(r"^[-+−–]?(\d|\.\d|–$)")


def _td(text: str) -> str:
    """A table cell; numbers (and short cells that start with one) are right-aligned and
    kept on one line; longer text that happens to start with a digit wraps as text."""
    cls = ' class="n"' if _NUMERIC.match(text) and len(text) <= 24 else ""
    return f"<td{cls}>{html.escape(text)}</td>"


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


# ------------------------------------------------------------------------------ rendering
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;
max-width:72rem;margin:2rem auto;padding:0 1.5rem;line-height:1.5;color:#1d1d1f;background:#fff}
h1{font-size:2rem;margin-bottom:.2rem}h2{font-size:1.6rem;margin-top:2.5rem;
border-bottom:1px solid #ddd;padding-bottom:.2rem}h3{font-size:1.3rem;margin-top:1.8rem}
h4{font-size:1.12rem}h5,h6{font-size:1.02rem}.meta{color:#666;font-size:.9rem}
table{border-collapse:collapse;margin:.8rem 0 1.5rem;font-size:.92rem;
font-variant-numeric:tabular-nums}
th,td{border:1px solid #d0d0d0;padding:.3rem .6rem;text-align:left;vertical-align:top}
th{background:#f3f3f5;font-weight:600}td.n{text-align:right;white-space:nowrap}
details{margin:.6rem 0 1.2rem}details>summary{cursor:pointer;color:#1f4e8c;font-weight:600}
details[open]>summary{margin-bottom:.3rem}
tr:nth-child(even) td{background:#fafafa}caption{caption-side:top;text-align:left;
font-weight:600;padding:.3rem 0}
figure{margin:1.5rem 0}figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{color:#444;font-size:.92rem;margin-top:.3rem}
code,pre{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.9em;
background:#f5f5f7;border-radius:3px}code{padding:.05rem .25rem}pre{padding:.7rem;overflow:auto}
.table-wrap{overflow-x:auto;width:max-content;
max-width:calc(100% + max(0px, (100vw - 72rem) / 2 - 2rem))}
td{max-width:34rem;overflow-wrap:break-word}
details .table-wrap{max-height:36rem;overflow-y:auto}details th{position:sticky;top:0}
"""


def _render(title, subtitle, sections, figures_png) -> tuple[str, str]:
    """(html, markdown) of the report; ``figures_png`` maps figure names to PNG bytes."""
    h = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    md = [f"# {title}", ""]
    if subtitle:
        h.append(f'<p class="meta">{_inline(subtitle)}</p>')
        md += [subtitle, ""]
    for sec in sections:
        h.append(f"<h2>{html.escape(sec.title)}</h2>")
        md += [f"## {sec.title}", ""]
        items = ([sec.text] if sec.text else []) + list(sec.items)
        for item in items:
            if isinstance(item, str):
                h.append(markdown_to_html(item))
                md += [item.strip("\n"), ""]
            elif isinstance(item, Table) and not item.show:
                cols, rows = item.normalised()
                what = f"{item.caption}: " if item.caption else ""
                line = f"{what}{len(rows)} rows x {len(cols)} columns, `tables/{item.name}.csv`"
                h.append(f'<p class="meta">{_inline(line)}</p>')
                md += [line, ""]
            elif isinstance(item, Table):
                cols, rows = item.normalised()
                folded = item.folded(len(rows))
                if folded:
                    what = _inline(item.caption) if item.caption else html.escape(item.name)
                    h.append(f"<details><summary>{what} ({len(rows)} rows)</summary>")
                h.append('<div class="table-wrap"><table>')
                if item.caption and not folded:
                    h.append(f"<caption>{_inline(item.caption)}</caption>")
                heads = (
                    f'<th title="{html.escape(c, quote=True)}">{html.escape(item.header(c))}</th>'
                    for c in cols
                )
                h.append("<tr>" + "".join(heads) + "</tr>")
                for r in rows:
                    cells = "".join(_td(item.cell(v)) for v in r)
                    h.append(f"<tr>{cells}</tr>")
                h.append("</table></div>")
                if folded:
                    h.append("</details>")
                if item.caption:
                    md += [f"**{item.caption}**", ""]
                md.append("| " + " | ".join(_md_cell(item.header(c)) for c in cols) + " |")
                md.append("|" + "|".join("---" for _ in cols) + "|")
                md += ["| " + " | ".join(_md_cell(item.cell(v)) for v in r) + " |" for r in rows]
                md += ["", f"(CSV: `tables/{item.name}.csv`)", ""]
            elif isinstance(item, Figure):
                data = base64.b64encode(figures_png[item.name]).decode("ascii")
                alt = html.escape(item.caption or item.name, quote=True)
                h.append(
                    f'<figure id="fig-{item.name}"><img alt="{alt}" '
                    f'src="data:image/png;base64,{data}">'
                )
                if item.caption:
                    h.append(f"<figcaption>{_inline(item.caption)}</figcaption>")
                h.append("</figure>")
                md += [f"![{item.caption or item.name}](figures/{item.name}.png)", ""]
                if item.caption:
                    md += [f"*{item.caption}*", ""]
            else:
                raise TypeError(
                    f"section {sec.title!r}: items must be str, Table or Figure, got "
                    f"{type(item).__name__}"
                )
    h.append("</body></html>")
    return "\n".join(h) + "\n", "\n".join(md).rstrip() + "\n"


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, int | str) or value is None:
        return value
    if isinstance(value, Path):
        return str(value)
    return str(value)
