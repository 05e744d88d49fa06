"""The page's operator controls (``hgb-dashboard --operator``; ROS-free): a strategy for
the injection and a speed for a simulated rig, each checked here, sent by the node
through the same topic and service a person's tools use, and logged.

Off by default.  With ``--operator`` the node is :data:`OPERATOR_NODE` (its parameters
under that name), and the controls are enabled only while it runs
under the operator's enclave (:data:`OPERATOR_ENCLAVE`, ``--ros-args --enclave
/hgb/operator``: with SROS2 enforced, only a holder of that enclave's key may publish
``/hgb/injection/command``), checked again at every command against the enclaves the
graph reports (:func:`enclave_refusal`).  injection_node audits each strategy command
as it audits any other (its log and ``/diagnostics``); this module keeps its own
bounded log of what the page sent, from which session, and what came of it.
"""
from __future__ import annotations

import collections
import html
import math
import threading
import time
from typing import Callable

from hgb_core.backend import SPEED_SET_BACKENDS
from hgb_core.errors import CoreError
from hgb_core.strategy import PAPER_STRATEGIES, resolve

#: The enclave the controls need, and the name of the node that offers them (not
#: dashboard_node's: a read-only dashboard may run beside it, hgb-graph's).
OPERATOR_ENCLAVE = '/hgb/operator'
OPERATOR_NODE = 'operator_dashboard'
#: The strategies the page offers: the safe state and the paper's presets.
STRATEGIES = ('none', *PAPER_STRATEGIES)
#: How long a speed request may wait for sensor_node's answer (s).
ANSWER_S = 5.0
#: Commands kept in the page's log.
LOG_LENGTH = 50


def enclave_refusal(name: str, namespace: str, nodes) -> str | None:
    """Why the controls are off for the node ``namespace``/``name``, given the graph's
    ``(name, namespace, enclave)`` triples, or None when it runs under the operator's
    enclave.  A second node of the same name makes the answer unknowable: refused."""
    mine = [enc for n, ns, enc in nodes if n == name and ns == namespace]
    full = f'{namespace.rstrip("/")}/{name}'
    if not mine:
        return f'{full} is not in the graph yet'
    if len(mine) > 1:
        return (f'{len(mine)} nodes are named {full} (enclaves {", ".join(sorted(mine))}): which one is this '
                'cannot be told; give this one a name of its own (--ros-args -r __node:=NAME)')
    if mine[0] != OPERATOR_ENCLAVE:
        return f'runs under the enclave {mine[0]!r}, not {OPERATOR_ENCLAVE} (--ros-args --enclave {OPERATOR_ENCLAVE})'
    return None


class Controls:
    """What the page's controls do: check a request, send it, log it, remember its outcome.

    ``publish_command(spec)`` sends a strategy (``/hgb/injection/command``; False: nothing
    subscribes, not sent);
    ``request_speed(rpm, done)`` asks the simulated rig for a speed and calls
    ``done(ok, reason)`` with sensor_node's answer; ``refusal()`` is why the controls are
    off now (None: on); ``backend()`` sensor_node's backend as its readiness says (''
    unknown); ``log(line)`` the node's log.  Times are seconds since the epoch."""

    def __init__(self, publish_command: Callable[[str], bool], request_speed: Callable[[float, Callable], None],
                 refusal: Callable[[], str | None], backend: Callable[[], str], log: Callable[[str], None],
                 clock: Callable[[], float] = time.time):
        self._publish, self._request, self.refusal, self.backend = publish_command, request_speed, refusal, backend
        self._log, self.clock = log, clock
        self.history: collections.deque = collections.deque(maxlen=LOG_LENGTH)
        self.last = 'no command from this page yet'
        self._pending: dict | None = None
        # the presses come on the page server's thread, sensor_node's answers on the ROS thread
        self._lock = threading.RLock()

    def _done(self, entry: dict, result: str, why: str = '') -> str:
        entry.update(result=result, reason=why)
        self.last = (f'{entry["what"]} {entry["value"]}: {result}' + (f' ({why})' if why else '')
                     + f' at {time.strftime("%H:%M:%S", time.localtime(entry["time"]))}')
        self._log(f'operator control from page session {entry["session"]}: {entry["what"]} {entry["value"]!r} '
                  f'at {entry["time"]:.3f}: {result}' + (f' ({why})' if why else ''))
        return self.last

    def _entry(self, what: str, value, session: str) -> dict:
        entry = {'time': self.clock(), 'session': session, 'what': what, 'value': value, 'result': 'pending',
                 'reason': ''}
        self.history.append(entry)
        return entry

    def strategy(self, spec: str, session: str) -> str:
        """Send the strategy ``spec`` (one of :data:`STRATEGIES`); the message the page shows."""
        with self._lock:
            entry = self._entry('strategy', spec, session)
            why = self.refusal()
            if why is None and spec not in STRATEGIES:
                why = f'not one of the page\'s strategies ({", ".join(STRATEGIES)})'
            if why is None:
                try:
                    resolve(spec)
                except CoreError as exc:
                    why = str(exc)
            if why is not None:
                return self._done(entry, 'refused', why)
            if not self._publish(spec):
                return self._done(entry, 'refused', 'nothing subscribes to the injection\'s command topic yet (is '
                                                    'injection_node running?)')
            return self._done(entry, 'sent', 'injection_node\'s answer on the injection panel')

    def speed(self, rpm, session: str) -> str:
        """Ask the simulated rig for ``rpm``; the message the page shows (the answer comes later)."""
        with self._lock:
            entry = self._entry('twin speed (rpm)', rpm, session)
            why = self.refusal()
            backend = self.backend()
            if why is None and backend not in SPEED_SET_BACKENDS:
                why = (f'sensor_node\'s backend is {backend or "not known yet"}: the page sets the speed of a simulated '
                       f'rig only ({", ".join(SPEED_SET_BACKENDS)}); on the rig the drive sets it')
            if why is None:
                try:
                    value = float(rpm)
                except (TypeError, ValueError):
                    value = math.nan
                if not math.isfinite(value) or value < 0:
                    why = f'a speed is a number of rpm >= 0, got {rpm!r}'
            if why is not None:
                return self._done(entry, 'refused', why)
            if self._pending is not None and self.clock() - self._pending['time'] < ANSWER_S:
                return self._done(entry, 'refused', 'the last speed request is still unanswered')
            self._pending = entry
            self.last = f'twin speed {value:g} rpm: asked sensor_node'
            self._request(value, lambda ok, reason: self.answered(entry, ok, reason))   # may answer at once
            return self.last

    def answered(self, entry: dict, ok: bool, reason: str) -> None:
        """sensor_node's answer to a speed request."""
        with self._lock:
            if self._pending is entry:
                self._pending = None
            self._done(entry, 'accepted' if ok else 'refused', '' if ok else reason or 'sensor_node said no')

    def poll(self) -> str:
        """The message now (a speed request unanswered after :data:`ANSWER_S` is said to be)."""
        with self._lock:
            p = self._pending
            if p is not None and self.clock() - p['time'] >= ANSWER_S:
                self._pending = None
                self._done(p, 'no answer', f'sensor_node did not answer within {ANSWER_S:g} s')
            return self.last

    def summary(self) -> dict:
        """For ``/state.json``: whether the controls are on, why not, and the page's log."""
        why = self.refusal()
        with self._lock:
            return {'enabled': why is None, 'refusal': why, 'last': self.poll(), 'log': list(self.history)}


def operator_panel(controls: Controls, session: str):
    """The controls' Bokeh widgets and a function that refreshes their status line:
    (layout, refresh).  The buttons call :class:`Controls` in the server's thread."""
    from bokeh.layouts import column, row
    from bokeh.models import Button, Div, NumericInput, Select
    pick = Select(title='strategy', value='none', options=list(STRATEGIES), name='strategy_select', width=120)
    send = Button(label='send strategy', name='send_strategy', button_type='warning', width=130)
    rpm = NumericInput(title='twin speed (rpm)', value=4000, low=0, mode='float', name='speed_input', width=140)
    go = Button(label='set twin speed', name='set_speed', button_type='warning', width=130)
    status = Div(text='', name='operator_status')

    def refresh() -> None:
        why = controls.refusal()
        text = (f'<b>Operator controls</b> (every command logged): {html.escape(controls.poll())}' if why is None
                else f'<b>Operator controls off</b>: {html.escape(why)}')
        send.disabled = go.disabled = why is not None
        if status.text != text:
            status.text = text

    def on_send() -> None:
        controls.strategy(pick.value, session)
        refresh()

    def on_go() -> None:
        controls.speed(rpm.value, session)
        refresh()
    send.on_click(on_send)
    go.on_click(on_go)
    refresh()
    return column(status, row(pick, send, rpm, go)), refresh
