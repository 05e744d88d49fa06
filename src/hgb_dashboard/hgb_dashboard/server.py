"""The dashboard's web server (ROS-free): a Bokeh server with the page at ``/`` and
``GET /state.json``, bound to 127.0.0.1 unless told otherwise, BokehJS served by
itself (no CDN: the rig network needs no internet and the page loads nothing from
elsewhere).

Every request's ``Host`` must name the address served (on loopback: 127.0.0.1,
localhost or [::1]) with its port, or it is answered 403 before any handler runs: a
page of another site whose name an attacker has pointed at this address (DNS
rebinding) reaches neither the page, nor ``/state.json``, nor the session's WebSocket
(Tornado's origin check lets an Origin equal to the Host through, whatever the Host).
"""
from __future__ import annotations

import json
import math
import os
import time
from typing import Callable

import numpy as np
from bokeh.application import Application
from bokeh.application.handlers.function import FunctionHandler
from bokeh.server.server import Server
from tornado.ioloop import PeriodicCallback
from tornado.web import ErrorHandler, RequestHandler

from .controls import Controls
from .page import Page, Shared
from .state import DashboardState

DEFAULT_HOST, DEFAULT_PORT = '127.0.0.1', 5006
LOOPBACK = ('127.0.0.1', 'localhost', '::1')


def finite(obj):
    """``obj`` with every non-finite float as None (JSON has no NaN), numpy's scalars as
    Python's."""
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    return obj


class StateHandler(RequestHandler):
    """``GET /state.json``: :meth:`DashboardState.snapshot` now."""

    def initialize(self, state: DashboardState, clock: Callable[[], float], controls: Controls | None):
        self.state, self.clock, self.controls = state, clock, controls

    def get(self):
        self.set_header('Content-Type', 'application/json')
        self.set_header('Cache-Control', 'no-store')
        snap = self.state.snapshot(self.clock(), time.time())
        snap['operator'] = None if self.controls is None else self.controls.summary()
        self.write(json.dumps(finite(snap)))


def origins(host: str, port: int) -> list[str]:
    """The origins whose pages may open the WebSocket: the address served, and on
    loopback its other names."""
    if host in LOOPBACK:
        return [f'{h}:{port}' for h in ('127.0.0.1', 'localhost')]
    return [f'{host}:{port}']


def allowed_hosts(host: str, port: int) -> frozenset[str]:
    """The ``Host`` header values a request may carry: the address served (on loopback
    its names), with the port, IPv6 in brackets."""
    names = ('127.0.0.1', 'localhost', '::1') if host in LOOPBACK else (host,)
    return frozenset(f'[{n}]:{port}' if ':' in n else f'{n}:{port}' for n in names)


def check_host(app, hosts: frozenset[str]) -> None:
    """Answer 403 to every request of ``app`` (a tornado Application) whose Host is not in
    ``hosts``, before its handler is found (pages, static files, JSON, WebSocket alike)."""
    find = app.find_handler

    def find_handler(request, **kwargs):
        if request.headers.get('Host', '').lower() not in hosts:
            return app.get_handler_delegate(request, ErrorHandler, {'status_code': 403})
        return find(request, **kwargs)
    app.find_handler = find_handler


class DashboardServer(Server):
    """Bokeh's server with the dashboard's own timer (the histories' advance), stopped
    with it."""

    history: PeriodicCallback | None = None

    def stop(self, wait: bool = True) -> None:
        if self.history is not None:
            self.history.stop()
        super().stop(wait)


def make_server(state: DashboardState, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                clearance_m: float | None = None, update_hz: float = 10.0, io_loop=None,
                clock: Callable[[], float] = time.monotonic, controls: Controls | None = None) -> DashboardServer:
    """The Bokeh server (not started): one :class:`~hgb_dashboard.page.Page` per session, with
    the operator's controls when ``controls`` is given."""
    os.environ['BOKEH_RESOURCES'] = 'server'          # BokehJS from this server, never a CDN
    shared = Shared(state, clock)

    def session(doc):
        Page(doc, state, shared, clearance_m, update_hz, clock, controls)
    kw = {} if io_loop is None else {'io_loop': io_loop}
    server = DashboardServer({'/': Application(FunctionHandler(session))}, address=host, port=port,
                    allow_websocket_origin=origins(host, port), num_procs=1,
                    extra_patterns=[(r'/state\.json', StateHandler, {'state': state, 'clock': clock, 'controls': controls})], **kw)
    check_host(server._tornado, allowed_hosts(host, port))       # Bokeh's tornado Application
    # the histories advance on the server's own timer, page or no page (/state.json's
    # order_1x, and a page opened later, see no gap)
    server.history = PeriodicCallback(shared.advance, int(1000 * shared.period))
    server.io_loop.add_callback(server.history.start)
    return server
