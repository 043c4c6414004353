"""A self-contained HTML report: verdict, key numbers, controller design and embedded figures."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2rem auto;
max-width:1200px;color:#222;padding:0 1rem}
h1{margin-bottom:.2rem} .verdict{font-size:1.4rem;padding:.4rem .8rem;border-radius:6px;
display:inline-block;color:#fff} .avoided,.no_threat{background:#2a8a3a}
.braked{background:#c78a00} .collision,.plant_error{background:#b3261e}
table{border-collapse:collapse;margin:1rem 0} td,th{border:1px solid #ccc;padding:.25rem .6rem;
text-align:left;font-size:.92rem} th{background:#f3f3f3}
figure{margin:1.5rem 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#555;font-size:.9rem} pre{background:#f6f6f6;padding:.6rem;overflow:auto;
font-size:.8rem}
table.key-lines th{font-weight:600;white-space:nowrap}
tr.disagree th,tr.disagree td{background:#fde7e6;color:#b3261e;border-color:#b3261e;
font-weight:600} tr.note td{color:#555;font-style:italic}
details{margin:.5rem 0 1rem} summary{cursor:pointer;color:#555}
"""


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items())
    return html.escape(str(v))


def write_report(out_html: str | Path, title: str, outcome: str | None, summary: dict,
                 figures: list[tuple[str | Path, str]], design: dict | None = None,
                 sections: list[tuple[str, dict | list[tuple[str, str, str]],
                                      list[tuple[str | Path, str]]]] | None = None,
                 extra_html: str = "", *,
                 key_lines: list[tuple[str, str, str]] | None = None) -> Path:
    """Write one HTML page with the figures embedded as base64 PNG (no external files)."""
    # key_lines: (label, text, css_class) rows (swerve.report.key_numbers.key_lines) shown as
    # the key numbers, class "disagree" in red, the summary dict folded away below them; a
    # section's summary may be such rows too
    out_html = Path(out_html)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             f"</title><style>{_CSS}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    if outcome is not None:
        parts.append(f"<p><span class='verdict {html.escape(outcome)}'>{html.escape(outcome)}"
                     "</span></p>")
    if key_lines is not None:
        parts.append(_lines_table("Key numbers", key_lines))
        if summary:
            parts.append(f"<details><summary>All values</summary>"
                         f"{_table('Summary values', summary)}</details>")
    else:
        parts.append(_table("Key numbers", summary))
    if extra_html:
        parts.append(extra_html)
    if design is not None:
        parts.append(_design_block(design))
    parts.extend(_figures(figures))
    for name, summ, figs in sections or []:
        parts.append(f"<h2>{html.escape(name)}</h2>")
        parts.append(_lines_table("Key numbers", summ) if isinstance(summ, list)
                     else _table("Key numbers", summ))
        parts.extend(_figures(figs))
    parts.append("</body></html>")
    out_html.write_text("\n".join(parts))
    return out_html


def _table(caption: str, d: dict) -> str:
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{_fmt(v)}</td></tr>"
                   for k, v in d.items())
    return f"<table><caption>{html.escape(caption)}</caption>{rows}</table>"


def _lines_table(caption: str, lines: list[tuple[str, str, str]]) -> str:
    """(label, text, css_class) rows as a table; the class goes on the row."""
    rows = []
    for label, text, css in lines:
        cls = f" class='{html.escape(css, quote=True)}'" if css else ""
        rows.append(f"<tr{cls}><th>{html.escape(str(label))}</th>"
                    f"<td>{html.escape(str(text))}</td></tr>")
    return (f"<table class='key-lines'><caption>{html.escape(caption)}</caption>"
            f"{''.join(rows)}</table>")


def _design_block(design: dict) -> str:
    blocks = []
    for key in ("yaw_loop", "preview", "lateral_loop", "input_loop"):
        if key in design:
            sub = {k: v for k, v in design[key].items() if not isinstance(v, list | dict)}
            blocks.append(_table(f"Controller design: {key}", sub))
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in design.get("notes", []))
    return "<h2>Controller design</h2>" + "".join(blocks) + (f"<ul>{notes}</ul>" if notes
                                                               else "")


def _figures(figures) -> list[str]:
    out = []
    for path, caption in figures:
        data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
        out.append(f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,"
                   f"{data}'><figcaption>{html.escape(caption)}</figcaption></figure>")
    return out


def dumps(obj) -> str:
    """Compact JSON for embedding."""
    return json.dumps(obj, separators=(",", ":"))
