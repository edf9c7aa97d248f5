"""The stylesheet every review page shares (a test's, a survey's, the index).

On screen the layout is fluid: the body takes the window's width (tables and figures use a
1920 px screen), while prose keeps a readable measure (`PROSE_MEASURE`). Tables keep their
numbers on one line; a table wider than the window scrolls inside its own box, never the
page. Figures sit side by side where two fit (`FIGURE_MIN_PX`).

In print (``@media print``) the page reads as a report: no scroll boxes (a table is as
wide as the page and wraps its cells instead), every section (``h2``) on a new page,
figures and table rows not split across pages, images no wider than the page, and the
folded extra columns (``details``) printed open.
"""

from __future__ import annotations

__all__ = ["PAGE_STYLE", "PROSE_MEASURE", "FIGURE_MIN_PX"]

#: the widest a paragraph runs on screen
PROSE_MEASURE = "52em"
#: the narrowest a figure is shown beside another (two abreast on a 1920 px screen, one a
#: row at 1280 px, where it keeps its own pixel size)
FIGURE_MIN_PX = 720

PAGE_STYLE = f"""body {{ font-family: sans-serif; margin: 1.5em 2em; max-width: none; }}
p, li, figcaption, div.doubt-note {{ max-width: {PROSE_MEASURE}; line-height: 1.35; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }}
div.table {{ max-width: 100%; overflow-x: auto; }}
th, td {{ border: 1px solid #bbb; padding: 2px 6px; text-align: left; }}
th {{ background: #eee; }}
td.num {{ text-align: right; white-space: nowrap; }}
td.bad {{ color: #b00; }}
div.table.compact td {{ white-space: nowrap; }}
div.figures {{ display: flex; flex-wrap: wrap; gap: 0.5em 1.5em; align-items: flex-start; }}
div.figures figure {{ flex: 1 1 {FIGURE_MIN_PX}px; max-width: 100%; }}
img {{ max-width: 100%; border: 1px solid #ddd; box-sizing: border-box; }}
figure {{ margin: 1em 0; }}
details > summary {{ cursor: pointer; margin: 0.3em 0; }}
tr.doubtful td {{ background: #fff4e0; }}
td.doubt-mark {{ color: #a05a00; font-weight: bold; white-space: nowrap; }}
div.doubt-note {{ border-left: 4px solid #e0a040; padding: 0.2em 0.8em; background: #fffaf0; }}
@media print {{
  body {{ margin: 0; font-size: 10pt; }}
  nav, .no-print {{ display: none !important; }}
  p, li, figcaption, div.doubt-note {{ max-width: none; }}
  div.table, pre {{ overflow: visible !important; max-width: none; }}
  table {{ width: 100%; font-size: 7.5pt; }}
  th, td, div.table.compact td {{ white-space: normal; hyphens: manual;
                                         padding: 1px 3px; }}
  tr, figure, img, svg {{ break-inside: avoid; page-break-inside: avoid; }}
  h2 {{ break-before: page; page-break-before: always; }}
  h1 + h2, h1 + p + h2 {{ break-before: auto; page-break-before: auto; }}
  img {{ max-width: 100% !important; height: auto; }}
  div.figures {{ display: block; }}
  details::details-content {{ content-visibility: visible; display: block; }}
  details > summary {{ display: none; }}
  pre {{ white-space: pre-wrap; }}
}}"""
