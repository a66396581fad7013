"""``report.html``: one self-contained page of a benchmark run (``--report``, ``marine-formation report DIR``).

The figures are embedded as data URIs, the tables sort by any column (a click; numbers by value, with the
order in ``aria-sort``), each summary row links to its per-seed records, and the header holds the command,
package versions, machine, seeds and wall time. Nothing is fetched: the page works from a file, offline.
``tests/test_report_browser.py`` opens it in headless Chromium.
"""

from __future__ import annotations

import base64
import math
import re
from html import escape
from pathlib import Path

from .aggregate import METRIC
from .figures import FIGURES

CAPTIONS = {
    "heatmap_rms.png": "Late formation RMS per scenario and controller family (mean over training and evaluation "
                       "seeds; the reference outlined).",
    "heatmap_score.png": "Normalised score per scenario: IQM of the reference's late RMS over the family's.",
    "heatmap_effort.png": "Effort and the share of saturated decision steps.",
    "error_over_time.png": "Worst vessel's slot error over time: median and interquartile band over runs; the "
                           "settled window shaded.",
    "effort_over_time.png": "Effort over time: median and interquartile band over runs.",
    "tracks.png": "The first seed's worst vessel in the path frame over the settled window.",
    "aggregate.png": "Aggregate IQM with stratified-bootstrap 95 % intervals, and performance profiles.",
}
RECORD_COLUMNS = (("seed", "seed", "d"), ("return", "return", ".1f"), ("terminated", "terminated", ""),
                  (METRIC, "late RMS [m]", ".4g"), ("formation_max_settled", "max settled [m]", ".4g"),
                  ("heading_rms", "heading RMS [rad]", ".3g"), ("settling_time", "settling [s]", ".0f"),
                  ("effort", "effort", ".4f"), ("saturation", "saturation", ".3f"), ("collisions", "collisions", ".0f"),
                  ("near_misses", "near misses", ".0f"), ("min_separation", "min clearance [m]", ".3g"),
                  ("solver_failures", "solver failures", "d"))
SUMMARY_COLUMNS = ((METRIC, "late RMS [m]", ".3g"), ("formation_max_settled", "max settled [m]", ".3g"),
                   ("heading_rms", "heading RMS [rad]", ".2g"), ("settling_time", "settling [s]", ".0f"),
                   ("effort", "effort", ".3f"), ("saturation", "saturation", ".2f"))

STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1400px; padding: 0 1.5em 3em; color: #222; }
header { border-bottom: 1px solid #ccc; margin-bottom: 1em; }
header dl { display: grid; grid-template-columns: max-content 1fr; gap: .2em 1em; }
header dt { font-weight: 600; } header dd { margin: 0; overflow-wrap: anywhere; }
code { background: #f3f3f3; padding: 0 .25em; }
nav a { margin-right: 1em; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
#map td a { color: inherit; text-decoration: none; display: block; }
table { border-collapse: collapse; margin: .5em 0 1.5em; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #ddd; padding: .25em .6em; text-align: right; white-space: nowrap; }
th { background: #f5f5f5; cursor: pointer; user-select: none; position: sticky; top: 0; white-space: normal; }
.scroll { overflow-x: auto; }
th[aria-sort=ascending]::after { content: " \\25B2"; } th[aria-sort=descending]::after { content: " \\25BC"; }
td.name, th.name { text-align: left; }
tr.reference td { font-weight: 600; }
details { margin: .3em 0; } details:target, details[open] { background: #fafafa; }
"""

SCRIPT = """
function sortKey(cell) {
  const v = cell.dataset.sort !== undefined ? cell.dataset.sort : cell.textContent.trim();
  const x = parseFloat(v);
  return (v !== '' && !isNaN(x) && isFinite(v)) ? [0, x] : [1, v.toLowerCase()];
}
function sortTable(th) {
  const table = th.closest('table'), body = table.tBodies[0], col = th.cellIndex;
  const order = th.getAttribute('aria-sort') === 'ascending' ? 'descending' : 'ascending';
  table.querySelectorAll('th').forEach(h => h.removeAttribute('aria-sort'));
  const rows = Array.from(body.rows), sign = order === 'ascending' ? 1 : -1;
  rows.sort((a, b) => {
    const p = sortKey(a.cells[col]), q = sortKey(b.cells[col]);
    if (p[0] !== q[0]) return p[0] - q[0];
    return sign * (p[1] < q[1] ? -1 : p[1] > q[1] ? 1 : 0);
  });
  rows.forEach(r => body.appendChild(r));
  th.setAttribute('aria-sort', order);
}
function openTarget() {
  const id = decodeURIComponent(location.hash.slice(1));
  const el = id && document.getElementById(id);
  if (el && el.tagName === 'DETAILS') { el.open = true; el.scrollIntoView(); }
}
document.addEventListener('DOMContentLoaded', () => {
  document.querySelectorAll('table.sortable th').forEach(th => th.addEventListener('click', () => sortTable(th)));
  openTarget();
});
window.addEventListener('hashchange', openTarget);
"""


def _h(value) -> str:
    """Any value as HTML text: every string from a run (results.json is untrusted input) goes through here."""
    return escape(str(value))


def anchor(scenario: str, controller: str) -> str:
    """The id of a (scenario, controller)'s records section."""
    return "rec-" + re.sub(r"[^A-Za-z0-9_.-]", "-", f"{scenario}--{controller}")


def _number(x, spec: str) -> tuple[str, str]:
    """``(shown, sort key)`` of a value."""
    if isinstance(x, bool):
        return ("yes" if x else "no"), str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return escape(str(x)), escape(str(x))
    if not math.isfinite(v):
        return ("inf" if v > 0 else "-inf" if v < 0 else "-"), ("" if math.isnan(v) else repr(v))
    return (f"{int(v)}" if spec == "d" else f"{v:{spec}}"), repr(v)


def _td(x, spec: str) -> str:
    shown, key = _number(x, spec)
    return f'<td data-sort="{key}">{shown}</td>'


def _stat_td(stat, spec: str) -> str:
    mean, half, n = stat
    if n == 0:
        return '<td data-sort="">-</td>'
    shown = f"{mean:{spec}}" + (f" ± {half:{spec}}" if math.isfinite(half) else "")
    return f'<td data-sort="{mean!r}">{shown}</td>'


def _table(head: list[str], body: list[str], names: int = 0, cls: str = "sortable") -> str:
    ths = "".join(f'<th class="name" scope="col">{h}</th>' if k < names else f'<th scope="col">{h}</th>'
                  for k, h in enumerate(head))
    return (f'<div class="scroll"><table class="{cls}"><thead><tr>{ths}</tr></thead><tbody>\n' + "\n".join(body)
            + "\n</tbody></table></div>")


def _summary(rows: list[dict], reference: str | None) -> str:
    head = ["scenario", "controller"] + [label for _, label, _ in SUMMARY_COLUMNS] + [
        "collisions", "min clearance [m]", "terminated"] + ([f"vs {escape(reference)}: RMS difference [m]"]
                                                           if reference else [])
    body = []
    for r in rows:
        link = f'href="#{anchor(r["scenario"], r["controller"])}"'
        cells = [f'<td class="name"><a {link}>{_h(r["scenario"])}-v{_h(r["scenario_version"])}</a></td>',
                 f'<td class="name"><a {link}>{escape(r["controller"])}</a></td>']
        cells += [_stat_td(r[key], spec) for key, _, spec in SUMMARY_COLUMNS]
        cells += [_td(r["collisions_total"], "d"), _td(r["min_clearance"], ".3g"),
                  f'<td data-sort="{_h(r["terminated"])}">{_h(r["terminated"])}/{_h(r["seeds"])}</td>']
        if reference:
            cells.append(_stat_td(r[f"{METRIC}_diff"], ".3g") if f"{METRIC}_diff" in r else
                         '<td data-sort="0">(reference)</td>')
        cls = ' class="reference"' if r["controller"] == reference else ""
        body.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return _table(head, body, names=2)


def _safety(rows: list[dict]) -> str:
    """The hazard scenarios' safety table (:func:`.report.safety_markdown`'s columns), or nothing."""
    rows = [r for r in rows if "hazard_ends" in r]
    if not rows:
        return ""
    head = ["scenario", "controller", "ended by a hazard", "min obstacle clearance [m]", "min ship clearance [m]",
            "closest approach [m]", "domain steps", "COLREGs compliance"]
    body = []
    for r in rows:
        cells = [f'<td class="name">{_h(r["scenario"])}-v{_h(r["scenario_version"])}</td>',
                 f'<td class="name">{escape(r["controller"])}</td>',
                 f'<td data-sort="{_h(r["hazard_ends"])}">{_h(r["hazard_ends"])}/{_h(r["seeds"])}</td>',
                 _td(r["min_obstacle_clearance"], ".3g"), _td(r["min_ship_clearance"], ".3g"), _td(r["min_cpa"], ".3g"),
                 _stat_td(r["domain_violations"], ".3g"), _td(r["colregs_compliance"], ".2f")]
        body.append("<tr>" + "".join(cells) + "</tr>")
    return ('<section id="safety"><h2>Hazards</h2><p>Episodes ended by a grounding or a ship collision, the smallest '
            "clearances and closest approach over seeds, the steps with a ship in a vessel's domain, the ended "
            "encounters' COLREGs compliance (docs/hazards.md).</p>" + _table(head, body, names=2) + "</section>")


def _shade(ratio: float) -> str:
    """A cell's background from its late RMS over the reference's: green better, red worse, full at 10x."""
    if not math.isfinite(ratio) or ratio <= 0:
        return "background: #ddd"
    x = min(1.0, abs(math.log10(ratio)))
    r, g, b = (1 - 0.55 * x, 1 - 0.2 * x, 1 - 0.55 * x) if ratio < 1 else (1 - 0.1 * x, 1 - 0.6 * x, 1 - 0.6 * x)
    return f"background: rgb({255 * r:.0f}, {255 * g:.0f}, {255 * b:.0f})"


def _map(rows: list[dict], reference: str | None) -> str:
    """Scenario x controller: the late RMS of each, shaded by its ratio to the reference, linking to its records."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    by = {(r["scenario"], r["controller"]): r for r in rows}
    body = []
    for s in scenarios:
        ref = by.get((s, reference), {}).get(METRIC, (math.nan,))[0]
        cells = [f'<td class="name">{escape(s)}</td>']
        for c in controllers:
            row = by.get((s, c))
            if row is None:
                cells.append('<td data-sort="">-</td>')
                continue
            mean = row[METRIC][0]
            ratio = mean / ref if math.isfinite(ref) and ref > 0 else math.nan
            tip = f"{ratio:.3g}x {reference}'s late RMS" if math.isfinite(ratio) else "no reference"
            cells.append(f'<td data-sort="{mean!r}" style="{_shade(ratio)}" title="{escape(tip)}">'
                         f'<a href="#{anchor(s, c)}">{mean:.3g}</a></td>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    head = ["scenario"] + [escape(c).replace("_", "_<wbr>") + (" (reference)" if c == reference else "")
                           for c in controllers]  # long names break at their underscores
    return _table(head, body, names=1)


def _aggregate(agg: dict | None) -> str:
    if agg is None:
        return "<p>No aggregate: the run has no reference controller.</p>"
    ci = lambda d: (f'<td data-sort="{d["point"]!r}">{d["point"]:.3g} [{d["low"]:.3g}, {d["high"]:.3g}]</td>')
    body = [f'<tr><td class="name">{escape(f)}</td>{_td(e["runs_per_scenario"], "d")}{ci(e["iqm"])}{ci(e["median"])}'
            f'{ci(e["mean"])}{ci(e["probability_of_improvement"])}</tr>' for f, e in agg["families"].items()]
    text = (f"<p>Normalised score = late formation RMS of <code>{escape(agg['reference'])}</code> over the "
            "controller's, paired by seed (1 = the reference, 2 = half its error). A family is a policy's training "
            "seeds; its runs are every training seed x evaluation seed; 95 % stratified-bootstrap intervals.</p>")
    return text + _table(["family", "runs / scenario", "IQM", "median", "mean", "P(improvement)"], body, names=1)


def _records(records: list[dict]) -> str:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["scenario"], r["controller"]), []).append(r)
    parts = []
    for (s, c), rs in groups.items():
        body = ["<tr>" + "".join(_td(r.get(key, math.nan), spec) for key, _, spec in RECORD_COLUMNS) + "</tr>"
                for r in rs]
        parts.append(f'<details id="{anchor(s, c)}"><summary>{escape(s)} · {escape(c)} ({len(rs)} seeds)</summary>'
                     + _table([label for _, label, _ in RECORD_COLUMNS], body) + "</details>")
    return "\n".join(parts)


def _figure(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    caption = CAPTIONS.get(path.name, path.name)
    return (f'<figure id="fig-{path.stem}"><img alt="{escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def page(header: dict, records: list[dict], rows: list[dict], agg: dict | None, reference: str | None,
         figures: list[Path]) -> str:
    """The report page's HTML."""
    versions = ", ".join(f"{k} {v}" for k, v in (header.get("versions") or {}).items()) or "not recorded"
    facts = [("command", f"<code>{_h(header['command'])}</code>"),
             ("written", escape(str(header.get("date", "not recorded")))),
             ("versions", escape(versions)), ("machine", escape(header["machine"])),
             ("seeds", f"{_h(header['seeds'])} from {_h(header['seed_start'])} (held out from training)"),
             ("episodes", f"{float(header['seconds']):g} s at a decision step of {float(header['decision_dt']):g} s"),
             ("wall time", f"{float(header['wall_s']):.0f} s ({_h(header['workers'])})"),
             ("reference", escape(reference or "none"))]
    dl = "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in facts)
    shown = sorted((f for f in figures if f.name in FIGURES), key=lambda f: FIGURES.index(f.name))
    title = _h(header.get("title", "Benchmark"))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title><style>{STYLE}</style></head>
<body>
<header><h1>{title}</h1><dl>{dl}</dl>
<nav><a href="#figures">Figures</a><a href="#map">Scenario x controller</a><a href="#summary">Summary</a><a href="#aggregate">Aggregate</a>
<a href="#records">Records</a></nav></header>
<main>
<section id="figures"><h2>Figures</h2>
{"".join(_figure(f) for f in shown) or "<p>No figures (the plot extra is not installed).</p>"}
</section>
<section id="map"><h2>Scenario x controller</h2>
<p>Late formation RMS [m], mean over seeds; green: below the reference's, red: above (full colour at 10x); hover
for the ratio, click for the records.</p>
{_map(rows, reference)}
</section>
<section id="summary"><h2>Summary</h2>
<p>Mean ± 95 % Student-t half-width over seeds; click a column to sort, a name for its records.</p>
{_summary(rows, reference)}
</section>
{_safety(rows)}
<section id="aggregate"><h2>Aggregate</h2>
{_aggregate(agg)}
</section>
<section id="records"><h2>Records</h2>
{_records(records)}
</section>
</main>
<script>{SCRIPT}</script>
</body></html>
"""
