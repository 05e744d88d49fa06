"""What the page draws from its data, apart from the plots' layout (ROS-free): the
colours of the whirl directions and of the /diagnostics levels, the legend's columns,
the HTML tables, the time axes' formatter and the PSD in dB."""
from __future__ import annotations

import html
import math

import numpy as np
from bokeh.models import ColumnDataSource, CustomJSTickFormatter

UM = 1e6                                  # m -> µm on the page
#: colours of the whirl directions and of the /diagnostics levels
WHIRL_COLOUR = {1: '#1f77b4', -1: '#d62728'}
LEVEL_COLOUR = {'OK': '#2ca02c', 'WARN': '#ff7f0e', 'ERROR': '#d62728', 'STALE': '#7f7f7f'}


#: the HTML tables: (column, heading) of their sources
TABLE_COLUMNS = {'health': (('node', 'node'), ('level', 'level'), ('message', 'message')),
                 'injection_table': (('orifice', 'orifice'), ('setpoint_kpa', 'setpoint (kPa abs)'),
                                     ('measured_kpa', 'measured (kPa abs)'), ('voltage_v', 'piezo (V)'))}


def html_table(data: dict, columns) -> str:
    """A source's columns as an HTML table (levels coloured, NaN as a dash, text escaped)."""
    def cell(k, v):
        if isinstance(v, float) and math.isnan(v):
            return '-'
        text = html.escape(str(v))
        return f'<b style="color:{LEVEL_COLOUR[v]}">{text}</b>' if k == 'level' and v in LEVEL_COLOUR else text
    n = len(next(iter(data.values()), []))
    head = ''.join(f'<th style="text-align:left;padding:2px 10px">{h}</th>' for _, h in columns)
    rows = ''.join('<tr>' + ''.join(f'<td style="padding:2px 10px">{cell(k, data[k][i])}</td>' for k, _ in columns)
                   + '</tr>' for i in range(n))
    return f'<table style="border-collapse:collapse;font-size:13px"><tr>{head}</tr>{rows}</table>'



#: The time axes' label: their ticks are seconds before the newest point drawn.
SECONDS_BEFORE = 'time (s; 0: the newest sample)'


def seconds_before_newest(*sources: ColumnDataSource) -> CustomJSTickFormatter:
    """A tick formatter for an axis of ``t_ms`` (ms since the epoch): each tick as the
    seconds before the newest point of ``sources`` (their last ``t_ms``), so the axis reads
    -2.0 ... 0.0 rather than clock times."""
    return CustomJSTickFormatter(args={'sources': list(sources)}, code='''
        let now = -Infinity;
        for (const s of sources) {
            const t = s.data.t_ms;
            if (t && t.length) { now = Math.max(now, t[t.length - 1]); }
        }
        return Number.isFinite(now) ? ((tick - now) / 1000).toFixed(1) : '';
    ''')


def whirl_legend(whirl, kind: str) -> dict:
    """The ``colour`` and legend ``label`` columns of points of whirl +1/-1: the legend has
    one entry per kind and direction, in that direction's colour."""
    forward = [v >= 0 for v in whirl]
    label = {True: f'{kind} forward', False: f'{kind} backward'}     # one string each, shared by the points
    return {'colour': [WHIRL_COLOUR[1 if f else -1] for f in forward],
            'label': [label[f] for f in forward]}


def legend_by_whirl(fig, renderers) -> None:
    """Legend entries for ``renderers`` (points coloured by whirl): one per renderer,
    split in the browser by its source's ``label`` column (:func:`whirl_legend`), so each
    entry shows its points' colour.  One item per renderer: Bokeh merges items of one
    field, which it cannot draw across sources."""
    from bokeh.core.property.vectorization import Field
    from bokeh.models import Legend, LegendItem
    items = [LegendItem(label=Field('label'), renderers=[r]) for r in renderers]
    legends = fig.select({'type': Legend})
    if legends:
        legends[0].items = items + list(legends[0].items)
    else:
        fig.add_layout(Legend(items=items))


def db(psd: np.ndarray) -> np.ndarray:
    """PSD (m^2/Hz) in dB re 1 µm^2/Hz (NaN where there is none)."""
    with np.errstate(divide='ignore', invalid='ignore'):
        return 10 * np.log10(np.where(psd > 0, psd * UM ** 2, np.nan))
