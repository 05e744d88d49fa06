"""The dashboard's Bokeh document: one per browser session, fed from the shared
:class:`~hgb_dashboard.state.DashboardState` by periodic callbacks that stream only
the new probe samples and history points (``ColumnDataSource.stream`` with a
rollover) and replace the small tables.  A history's source (Campbell, damping, 1X)
gains only its new points, up to its ring's capacity: an update's work does not grow
with the history.  Read-only unless given :class:`~hgb_dashboard.controls.Controls` (the
operator's, ``--operator``): then a row of widgets whose presses go to them.

Every model a test or another tool reads has a ``name`` (``Bokeh.documents[0]
.get_model_by_name(NAME)`` in the browser): the sources ``trace``, ``orbit``,
``spectrum``, ``identified``, ``predicted``, ``campbell_identified``,
``campbell_predicted``, ``damping_identified``, ``damping_predicted``,
``injection_table``, ``health``, ``waterfall``, ``order_1x`` (the live 1X and 2X
against speed: amplitude µm pk and lag in degrees per probe) and ``full_spectrum``
(x + i y, forward at positive frequencies), and the texts ``probe_status``,
``injection``, ``margin``, ``orders_status``, ``health_table`` and ``injection_html``
(the two tables as HTML); with the operator's controls ``strategy_select``,
``send_strategy``, ``speed_input``, ``set_speed`` and ``operator_status``.
"""
from __future__ import annotations

import html
import math
import time
from typing import Callable

import numpy as np
from bokeh.layouts import column, row
from bokeh.models import ColorBar, ColumnDataSource, Div, LinearColorMapper, Range1d, Span, Whisker
from bokeh.plotting import figure

from hgb_core.orders import lag_deg

from .controls import Controls, operator_panel
from .render import (
    LEVEL_COLOUR,
    SECONDS_BEFORE,
    TABLE_COLUMNS,
    UM,
    db,
    html_table,
    legend_by_whirl,
    seconds_before_newest,
    whirl_legend,
)
from .state import ORDER_REVOLUTIONS, SPECTRUM_MAX_HZ, DashboardState, order_vectors_of

TRACE_S, ORBIT_S = 1.0, 0.2               # seconds of signal on the traces and the orbit
TRACE_POINTS_PER_S, ORBIT_POINTS_PER_S = 2500, 5000      # shown (decimated from the probe rate)
#: The plots share a row's width (the page fits a window from 1280 px without scrolling sideways).
STRETCH = {'sizing_mode': 'stretch_width', 'min_width': 280}


class Shared:
    """Work done once for all sessions, at most every ``period`` s: the spectrum and the
    full spectrum; and the histories' new points (the waterfall's, the 1X history's),
    which :meth:`advance` adds whether a page is open or not (the server calls it on its
    own timer, :func:`hgb_dashboard.server.make_server`)."""

    def __init__(self, state: DashboardState, clock: Callable[[], float] = time.monotonic, period: float = 0.2):
        self.state, self.clock, self.period = state, clock, period
        self._spectra: tuple[float, tuple] | None = None

    def advance(self, now: float | None = None) -> None:
        """The waterfall's and the 1X history's next points, when their steps are due."""
        now = self.clock() if now is None else now
        self.state.update_waterfall(now)
        self.state.update_orders(now)

    def spectra(self) -> tuple:
        """((f, PSD x + y), (f, full spectrum of x + i y)) of the last second."""
        now = self.clock()
        if self._spectra is None or now - self._spectra[0] >= self.period:
            self.advance(now)
            self._spectra = (now, (self.state.spectrum(1.0), self.state.full_spectrum(1.0)))
        return self._spectra[1]

    def spectrum(self) -> tuple[np.ndarray, np.ndarray]:
        return self.spectra()[0]


def _decimated(rows: np.ndarray, first: int, q: int) -> np.ndarray:
    """Rows whose running sample number (``first`` + row) is a multiple of q."""
    keep = (first + np.arange(rows.shape[0])) % q == 0
    return rows[keep]


class Page:
    """One browser session's document and its updates."""

    def __init__(self, doc, state: DashboardState, shared: Shared, clearance_m: float | None = None,
                 update_hz: float = 10.0, clock: Callable[[], float] = time.monotonic, controls: Controls | None = None):
        self.doc, self.state, self.shared, self.clock = doc, state, shared, clock
        self._refresh_controls = None
        self.cursor = state.probe.total
        self.fields = {}
        self._slow = 0
        self._cursors = {'identified': 0, 'predicted': 0, 'orders': 0}      # the rings' rows streamed so far
        self._top_speed = 0.0
        ctx = getattr(doc, 'session_context', None)
        self._build(clearance_m, controls, ctx.id if ctx is not None else 'local')
        doc.title = 'hgb rig'
        doc.add_periodic_callback(self.update, int(1000 / update_hz))

    # --- layout ----------------------------------------------------------------------------
    def _build(self, clearance_m, controls: Controls | None, session: str):
        src = {k: ColumnDataSource(data=v, name=k) for k, v in {
            'trace': {'t_ms': [], 'x_um': [], 'y_um': []},
            'orbit': {'x_um': [], 'y_um': []},
            'spectrum': {'f': [], 'db': []},
            'identified': {'frequency_hz': [], 'damping_factor': [], 'whirl': [], 'frequency_std_hz': [],
                           'damping_std': []},
            'predicted': {'frequency_hz': [], 'damping_factor': [], 'whirl': []},
            'campbell_identified': {'speed_rpm': [], 'f': [], 'lo': [], 'hi': [], 'colour': [], 'label': []},
            'campbell_predicted': {'speed_rpm': [], 'f': [], 'colour': [], 'label': []},
            'damping_identified': {'t_ms': [], 'zeta': [], 'lo': [], 'hi': [], 'colour': [], 'label': []},
            'damping_predicted': {'t_ms': [], 'zeta': [], 'colour': [], 'label': []},
            'orders': {'speed_rpm': [], 'f1': [], 'f2': []},
            'order_1x': {'speed_rpm': [], 'x_um': [], 'y_um': [], 'x_lag_deg': [], 'y_lag_deg': [], 'x2_um': [],
                         'y2_um': []},
            'full_spectrum': {'f': [], 'db': []},
            'injection_table': {'orifice': [1, 2, 3, 4], 'setpoint_kpa': [math.nan] * 4,
                                'measured_kpa': [math.nan] * 4, 'voltage_v': [math.nan] * 4},
            'health': {'node': [], 'level': [], 'message': [], 'colour': []},
            'waterfall': {'image': [np.full((2, 2), np.nan)], 'x': [0.0], 'y': [-1.0], 'dw': [SPECTRUM_MAX_HZ],
                          'dh': [1.0]},
        }.items()}
        self.src = src
        self.status = Div(text='waiting for the probe stream', name='probe_status', styles={'font-size': '16px'})
        self.injection = Div(text='injection: no status yet', name='injection')
        self.margin = Div(text='', name='margin')
        self.orders_status = Div(text='', name='orders_status')

        orbit = figure(title='Orbit at the disc (last 0.2 s)', width=360, height=360, match_aspect=True,
                       x_axis_label='x (µm)', y_axis_label='y (µm)', name='orbit_plot')
        orbit.line('x_um', 'y_um', source=src['orbit'])
        if clearance_m:
            c = clearance_m * UM
            th = np.linspace(0, 2 * np.pi, 181)
            circle = ColumnDataSource(data={'x': c * np.cos(th), 'y': c * np.sin(th)}, name='clearance')
            orbit.line('x', 'y', source=circle, color='grey', line_dash='dashed',
                       legend_label=f'bearing clearance {c:.0f} µm')
        traces = figure(title='Probe signals', **STRETCH, height=360, x_axis_label=SECONDS_BEFORE,
                        y_axis_label='displacement (µm)', name='trace_plot')
        traces.xaxis.formatter = seconds_before_newest(src['trace'])
        traces.line('t_ms', 'x_um', source=src['trace'], legend_label='x', color='#1f77b4')
        traces.line('t_ms', 'y_um', source=src['trace'], legend_label='y', color='#ff7f0e')
        spec = figure(title='Spectrum (x + y, 1 s Welch)', **STRETCH, height=360, x_range=Range1d(0, SPECTRUM_MAX_HZ),
                      x_axis_label='frequency (Hz)', y_axis_label='PSD (dB re 1 µm²/Hz)', name='spectrum_plot')
        spec.line('f', 'db', source=src['spectrum'])
        self.spans = {k: Span(location=math.nan, dimension='height', line_dash=d, line_color=c)
                      for k, d, c in (('1x', 'dashed', 'black'), ('2x', 'dotted', 'black'))}
        for s in self.spans.values():
            spec.add_layout(s)
        spec.scatter('frequency_hz', 0.0, source=src['identified'], marker='inverted_triangle', size=12,
                     color='green', legend_label='identified')
        spec.scatter('frequency_hz', 0.0, source=src['predicted'], marker='diamond', size=10, color='#e7298a',
                     fill_alpha=0.3, legend_label='predicted')

        camp = figure(title='Campbell: identified (±1σ) and predicted', **STRETCH, height=360,
                      x_axis_label='speed (rpm)', y_axis_label='frequency (Hz)', name='campbell_plot')
        by_whirl = [camp.scatter('speed_rpm', 'f', source=src['campbell_predicted'], color='colour', size=3, alpha=0.5),
                    camp.scatter('speed_rpm', 'f', source=src['campbell_identified'], color='colour', size=7)]
        camp.add_layout(Whisker(source=src['campbell_identified'], base='speed_rpm', upper='hi', lower='lo'))
        camp.line('speed_rpm', 'f1', source=src['orders'], color='black', line_dash='dashed', legend_label='1x')
        camp.line('speed_rpm', 'f2', source=src['orders'], color='black', line_dash='dotted', legend_label='2x')
        legend_by_whirl(camp, by_whirl)
        damp = figure(title='Damping factors', **STRETCH, height=360, x_axis_label=SECONDS_BEFORE,
                      y_axis_label='damping factor (-)', name='damping_plot')
        damp.xaxis.formatter = seconds_before_newest(src['damping_identified'], src['damping_predicted'])
        legend_by_whirl(damp, [
            damp.scatter('t_ms', 'zeta', source=src['damping_predicted'], color='colour', size=3, alpha=0.5),
            damp.scatter('t_ms', 'zeta', source=src['damping_identified'], color='colour', size=6)])
        damp.add_layout(Whisker(source=src['damping_identified'], base='t_ms', upper='hi', lower='lo'))
        self.guard = Span(location=self.state.guard_damping, dimension='width', line_color='red', line_dash='dashed')
        damp.add_layout(self.guard)
        fall = figure(title='Waterfall (last minutes)', **STRETCH, height=360, x_range=Range1d(0, SPECTRUM_MAX_HZ),
                      x_axis_label='frequency (Hz)', y_axis_label='time (s, 0 = now)', name='waterfall_plot')
        self.fall_colours = LinearColorMapper(palette='Viridis256', low=-120.0, high=0.0, nan_color=(0, 0, 0, 0))
        fall.image(image='image', x='x', y='y', dw='dw', dh='dh', source=src['waterfall'], color_mapper=self.fall_colours)
        fall.add_layout(ColorBar(color_mapper=self.fall_colours, title='dB re 1 µm²/Hz', width=10), 'right')

        amp = figure(title=f'1X and 2X against speed (last {ORDER_REVOLUTIONS} revolutions)', **STRETCH, height=300,
                     x_axis_label='speed (rpm)', y_axis_label='amplitude (µm pk)', name='order_amplitude_plot')
        for col, colour, marker, name in (('x_um', '#1f77b4', 'circle', '1X x'), ('y_um', '#ff7f0e', 'circle', '1X y'),
                                          ('x2_um', '#1f77b4', 'triangle', '2X x'),
                                          ('y2_um', '#ff7f0e', 'triangle', '2X y')):
            amp.scatter('speed_rpm', col, source=src['order_1x'], color=colour, marker=marker, size=4, legend_label=name)
        lag = figure(title='1X phase lag from the keyphasor', **STRETCH, height=300, x_range=amp.x_range,
                     y_range=Range1d(0, 360), x_axis_label='speed (rpm)', y_axis_label='lag (deg)',
                     name='order_phase_plot')
        lag.scatter('speed_rpm', 'x_lag_deg', source=src['order_1x'], color='#1f77b4', size=3, legend_label='x')
        lag.scatter('speed_rpm', 'y_lag_deg', source=src['order_1x'], color='#ff7f0e', size=3, legend_label='y')
        full = figure(title='Full spectrum (x + i y: forward > 0, backward < 0)', **STRETCH, height=300,
                      x_range=Range1d(-SPECTRUM_MAX_HZ / 2, SPECTRUM_MAX_HZ / 2), x_axis_label='frequency (Hz)',
                      y_axis_label='PSD (dB re 1 µm²/Hz)', name='full_spectrum_plot')
        full.line('f', 'db', source=src['full_spectrum'])
        self.full_spans = {k: Span(location=math.nan, dimension='height', line_dash='dashed', line_color='black')
                           for k in ('1x', '-1x')}
        for s in self.full_spans.values():
            full.add_layout(s)

        # the tables are HTML in a Div (their sources keep the values for tools and tests)
        health = Div(text='', name='health_table', sizing_mode='stretch_width')
        inj = Div(text='', name='injection_html', width=360)
        self.tables_html = {'health': health, 'injection_table': inj}
        wide = {'sizing_mode': 'stretch_width'}
        top = [self.status]
        if controls is not None:
            panel, self._refresh_controls = operator_panel(controls, session)
            top.append(panel)
        self.doc.add_root(column(
            *top, row(orbit, traces, spec, **wide), row(camp, damp, fall, **wide), self.orders_status,
            row(amp, lag, full, **wide),
            row(column(Div(text='<b>Injection</b>'), self.injection, inj),
                column(Div(text='<b>Health</b>'), self.margin, health, **wide), **wide), **wide))
        for name in self.tables_html:           # their sources drawn by no glyph: in the document all the same
            self.doc.add_root(src[name])

    # --- updates ----------------------------------------------------------------------------
    def update(self) -> None:
        """Every period: the new probe samples and the status line; then the spectrum or the rest."""
        now = self.clock()
        st = self.state
        fs = st.fs or st.fs_max
        with st.lock:
            new, total = st.probe.since(self.cursor, int(TRACE_S * fs))
        first, self.cursor = total - new.shape[0], total
        if new.shape[0]:
            q = max(int(math.ceil(fs / TRACE_POINTS_PER_S)), 1)
            t = _decimated(new, first, q)
            self.src['trace'].stream({'t_ms': t[:, 0] * 1e3, 'x_um': t[:, 1] * UM, 'y_um': t[:, 2] * UM},
                                     rollover=int(TRACE_S * fs / q))
            q = max(int(math.ceil(fs / ORBIT_POINTS_PER_S)), 1)
            o = _decimated(new, first, q)
            self.src['orbit'].stream({'x_um': o[:, 1] * UM, 'y_um': o[:, 2] * UM}, rollover=int(ORBIT_S * fs / q))
        self._status(now)
        self._slow = (self._slow + 1) % 4            # at 10 Hz: the spectrum and the tables at 2.5 Hz each
        if self._slow == 1:
            self._spectrum()
        elif self._slow == 3:
            self._tables(now)
            if self._refresh_controls is not None:
                self._refresh_controls()

    def _status(self, now: float) -> None:
        st = self.state
        if st.stale('probe', now):
            age = st.seen.get('probe')
            why = 'never received' if age is None else f'no block for {now - age:.1f} s'
            text = f'<b style="color:{LEVEL_COLOUR["STALE"]}">probe STALE: {why}</b>'
        else:
            text = f'<b style="color:{LEVEL_COLOUR["OK"]}">probe live</b>, {st.fs / 1e3:.1f} kHz'
        speed = 'speed STALE' if st.stale('speed', now) else f'{st.speed_rpm:.0f} rpm'
        camp = st.campaign
        step = '' if not camp else f' | campaign step {camp.get("step", "?")} {html.escape(str(camp.get("label", "")))}' \
                                   f' ({html.escape(str(camp.get("event", "")))})'
        text += f' | {speed}{step}'
        self._text(self.status, text)

    def _spectrum(self) -> None:
        (f, p), (fz, pz) = self.shared.spectra()
        self.src['spectrum'].data = {'f': f, 'db': db(p)}
        self.src['full_spectrum'].data = {'f': fz, 'db': db(pz)}
        self._orders()
        img = self.state.waterfall.last(self.state.waterfall.capacity)
        L = self.state.limits
        if img.shape[0] >= 2:
            t = img[:, 0]
            level = db(img[:, 1:])
            self.src['waterfall'].data = {'image': [level], 'x': [0.0], 'y': [float(t[0] - t[-1])],
                                          'dw': [SPECTRUM_MAX_HZ], 'dh': [float(max(t[-1] - t[0], L.spectrogram_step_s))]}
            finite = level[np.isfinite(level)]
            if finite.size:                                 # the colour bar over what is drawn: 60 dB below its top
                top = float(np.max(finite))
                self.fall_colours.update(low=top - 60.0, high=top)

    def _tables(self, now: float) -> None:
        st = self.state
        snap = st.snapshot(now, time.time())
        speed = snap['speed_rpm']
        self.spans['1x'].location = math.nan if speed is None else speed / 60
        self.spans['2x'].location = math.nan if speed is None else speed / 30
        ident = [] if snap['identified_stale'] else snap['identified']
        self._set('identified', {k: [m[k] for m in ident] for k in self.src['identified'].data})
        self._set('predicted', {k: [m[k] for m in snap['predicted']] for k in self.src['predicted'].data})
        ci = self._new_rows('identified', st.campbell_identified)
        cp = self._new_rows('predicted', st.campbell_predicted)
        if ci.shape[0] or cp.shape[0]:
            self._history(ci, cp)
        self.guard.location = snap['guard_damping']
        m = st.margin()
        self._text(self.margin, 'least identified damping: none yet' if m is None or snap['identified_stale'] else
                   f'least identified damping {m + snap["guard_damping"]:.4f}, margin to the guard '
                   f'{snap["guard_damping"]:.3f}: <b style="color:{LEVEL_COLOUR["OK" if m > 0 else "ERROR"]}">'
                   f'{m:+.4f}</b>')
        inj = snap['injection']
        sp = inj['setpoints_pa'] or [math.nan] * 4
        self._set('injection_table', {
            'orifice': [1, 2, 3, 4], 'setpoint_kpa': [round(v / 1e3, 1) for v in sp],
            'measured_kpa': [math.nan if p is None else round(p / 1e3, 1) for p in snap['pressures_pa']],
            'voltage_v': [round(v, 1) for v in snap['voltages_v'] or [math.nan] * 4]})
        inj_level = snap['health'].get('injection_node', {}).get('level', 'STALE')
        command = ('no command yet' if not inj['last_command'] else
                   f'last command {html.escape(str(inj["last_command"]))}: {html.escape(str(inj["last_result"]) or "-")}')
        self._text(self.injection, f'strategy <b>{html.escape(str(inj["strategy"] or "-"))}</b> '
                   f'(<span style="color:{LEVEL_COLOUR[inj_level]}">{inj_level}</span>), '
                   f'held by {html.escape("nobody" if inj["held_by"] in (None, "", "-") else str(inj["held_by"]))}<br>{command}')
        h = snap['health']
        self._set('health', {'node': list(h), 'level': [v['level'] for v in h.values()],
                             'message': [v['message'] for v in h.values()],
                             'colour': [LEVEL_COLOUR[v['level']] for v in h.values()]})

    def _orders(self) -> None:
        """The 1X/2X panel's new points (streamed); its status line."""
        st = self.state
        rows = self._new_rows('orders', st.orders)
        if rows.shape[0]:
            sp, X = rows[:, 1], order_vectors_of(rows)
            self.src['order_1x'].stream({'speed_rpm': sp, 'x_um': np.abs(X[:, 0, 0]) * UM,
                                         'y_um': np.abs(X[:, 0, 1]) * UM,
                                         'x_lag_deg': lag_deg(X[:, 0, 0]), 'y_lag_deg': lag_deg(X[:, 0, 1]),
                                         'x2_um': np.abs(X[:, 1, 0]) * UM, 'y2_um': np.abs(X[:, 1, 1]) * UM},
                                        rollover=st.orders.capacity)
        now = self.clock()
        v = st.order_1x(now)
        why = 'probe STALE' if st.stale('probe', now) else st.orders_note or 'no point yet'
        self._text(self.orders_status, f'<b>1X</b>: {why}' if v is None else
                   f'<b>1X</b> at {v["speed_rpm"]:.0f} rpm: x {v["x"]["amplitude_m"] * UM:.2f} µm pk, lag '
                   f'{v["x"]["lag_deg"]:.0f} deg; y {v["y"]["amplitude_m"] * UM:.2f} µm pk, lag {v["y"]["lag_deg"]:.0f} deg')
        speed = None if st.stale('speed', now) else st.speed_rpm
        self.full_spans['1x'].location = math.nan if speed is None else speed / 60
        self.full_spans['-1x'].location = math.nan if speed is None else -speed / 60

    def _set(self, name: str, data: dict) -> None:
        """A small table's new data, sent only when it changed (each send is a message to the browser)."""
        key = repr(data)
        if self.fields.get(name) != key:
            self.fields[name] = key
            self.src[name].data = data
            if name in self.tables_html:
                self.tables_html[name].text = html_table(data, TABLE_COLUMNS[name])

    @staticmethod
    def _text(div, text: str) -> None:
        if div.text != text:
            div.text = text

    def _new_rows(self, name: str, ring) -> np.ndarray:
        """The rows ``ring`` gained since this page last streamed from it."""
        with self.state.lock:
            rows, self._cursors[name] = ring.since(self._cursors[name], ring.capacity)
        return rows

    def _history(self, ci: np.ndarray, cp: np.ndarray) -> None:
        """The Campbell and damping plots' new points (rows t, speed, f, f_std, zeta, zeta_std,
        whirl), streamed into their sources."""
        st = self.state
        if ci.shape[0]:
            ident, n = whirl_legend(ci[:, 6], 'identified'), st.campbell_identified.capacity
            self.src['campbell_identified'].stream({'speed_rpm': ci[:, 1], 'f': ci[:, 2], 'lo': ci[:, 2] - ci[:, 3],
                                                    'hi': ci[:, 2] + ci[:, 3], **ident}, rollover=n)
            self.src['damping_identified'].stream({'t_ms': ci[:, 0] * 1e3, 'zeta': ci[:, 4], 'lo': ci[:, 4] - ci[:, 5],
                                                   'hi': ci[:, 4] + ci[:, 5], **ident}, rollover=n)
        if cp.shape[0]:
            model, n = whirl_legend(cp[:, 6], 'model'), st.campbell_predicted.capacity
            self.src['campbell_predicted'].stream({'speed_rpm': cp[:, 1], 'f': cp[:, 2], **model}, rollover=n)
            self.src['damping_predicted'].stream({'t_ms': cp[:, 0] * 1e3, 'zeta': cp[:, 4], **model}, rollover=n)
        speeds = np.r_[ci[:, 1], cp[:, 1]]
        top = max(float(np.nanmax(speeds)) * 1.1, 1.0) if np.isfinite(speeds).any() else 0.0
        if top > self._top_speed:              # the 1X and 2X lines across the fastest point drawn yet
            self._top_speed = top
            v = np.array([0.0, top])
            self.src['orders'].data = {'speed_rpm': v, 'f1': v / 60, 'f2': v / 30}
