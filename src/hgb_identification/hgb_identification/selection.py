"""Which part of a record to identify (ROS-free): one campaign step of a campaign bag
(``--step N``: its dwell, from the step's ``dwell`` event to its next event) or one
time window (``--window T0:T1``, s from the record's first sample), and the
operating points a record spans, so that a record of several is never identified
as one without a warning.

Operating points: the campaign's steps where the bag has step events; otherwise
the speed (``/hgb/rotor/joint_state``) and setpoints (``/hgb/injection/setpoint``)
recorded beside the probes, split where the speed moves by more than
:data:`SPEED_SPLIT_RPM` or a setpoint by more than :data:`PRESSURE_SPLIT_PA`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import interval_type

from .identify import IdentificationError
from .steps import step_event, windows

SPEED_SPLIT_RPM = 100.0
PRESSURE_SPLIT_PA = 5000.0


#: ``--window T0:T1`` (s from the record's first sample).
window_arg = interval_type('window', "s from the record's start", names=('T0', 'T1'))


@dataclass
class Context:
    """What a bag says about its operating points: step events (log time ns, event), the
    speed (stamp s, rpm) and the setpoints (log time ns, Pa) beside the probes."""

    events: list = field(default_factory=list)
    speeds: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    setpoints: list = field(default_factory=list)

    def steps(self) -> dict[int, tuple[dict, int, int | None]]:
        """Per step number: (its dwell event, dwell start, end log time in ns; None: the bag's end),
        as the campaign analysis takes them (:func:`hgb_identification.steps.windows`)."""
        return windows(self.events)

    def operating_points(self, t0_s: float | None = None, t1_s: float | None = None) -> list[str]:
        """The operating points between two times (s since the epoch; None: open), named."""
        names = []
        if self.events:
            for step, (e, start, end) in sorted(self.steps().items()):
                if (t1_s is None or start * 1e-9 < t1_s) and (t0_s is None or end is None or end * 1e-9 > t0_s):
                    where = e.get('speed_rpm')
                    where = f'{where:.0f} rpm' if isinstance(where, (int, float)) else \
                        ('ramp' if e.get('ramp') else '?')
                    names.append(f'step {step} ({e.get("label", "")}: strategy {e.get("strategy")}, {where})')
            return names
        sp = self.speeds
        if sp.size:
            sel = sp[((t0_s is None) | (sp[:, 0] >= (t0_s or 0))) & ((t1_s is None) | (sp[:, 0] <= (t1_s or 0)))]
            if sel.size and np.ptp(sel[:, 1]) > SPEED_SPLIT_RPM:
                names.append(f'speeds {sel[:, 1].min():.0f}-{sel[:, 1].max():.0f} rpm')
        pts = [p for t, p in self.setpoints if (t0_s is None or t * 1e-9 >= t0_s) and (t1_s is None or t * 1e-9 <= t1_s)]
        if pts and np.max(np.ptp(np.array(pts), axis=0)) > PRESSURE_SPLIT_PA:
            distinct = sorted({tuple(round(v / 1e3) for v in p) for p in pts})
            names.append('setpoints ' + '; '.join('/'.join(str(v) for v in p) for p in distinct[:4]) + ' kPa'
                         + (' ...' if len(distinct) > 4 else ''))
        return names


def bag_context(path: Path) -> Context:
    """The step events, speeds and setpoints of a bag (empty for a bag without them)."""
    from hgb_core.bags import BagError, BagReader
    ctx = Context()
    speeds = []
    try:
        reader = BagReader(path)
        for m in reader.messages([itf.CAMPAIGN_STEP.name, itf.JOINT_STATE.name, itf.INJECTION_SETPOINT.name]):
            if m.topic == itf.CAMPAIGN_STEP.name:
                e = step_event(m.msg)                  # the campaign analysis' reading; malformed: ignored
                if 'malformed' not in e:
                    ctx.events.append((m.log_time_ns, e))
            elif m.topic == itf.JOINT_STATE.name:
                v = itf.rotor_speed_rpm(m.msg)
                if v is not None:
                    st = m.msg.header.stamp
                    speeds.append((st.sec + 1e-9 * st.nanosec, v))
            else:
                data = np.asarray(m.msg.data, float)
                if data.size == itf.N_ORIFICES and np.all(np.isfinite(data)):
                    ctx.setpoints.append((m.log_time_ns, data))
    except BagError:
        return ctx
    ctx.speeds = np.array(speeds) if speeds else np.empty((0, 2))
    return ctx


def step_span(ctx: Context, step: int) -> tuple[float, float]:
    """The dwell of campaign step ``step`` (s since the epoch; the end: inf for the bag's end)."""
    steps = ctx.steps()
    if not ctx.events:
        raise IdentificationError('--step: the bag has no campaign step events (use --window T0:T1)')
    if step not in steps:
        raise IdentificationError(f'--step {step}: the bag has steps {", ".join(map(str, sorted(steps))) or "none"} '
                                  'with a dwell')
    _, start, end = steps[step]
    return start * 1e-9, (np.inf if end is None else end * 1e-9)
