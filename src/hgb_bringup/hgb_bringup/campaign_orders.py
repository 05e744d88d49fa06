"""A campaign step's order vectors (the 1X and 2X against speed, by order tracking on the
encoder angle: :mod:`hgb_identification.order`, as ``hgb-runup`` does), for the campaign's
report (each ramp's 1X critical speeds, run-up or coast-down) and its export (the vectors
per step).  Raw vectors: a campaign has no slow-roll speed of its own; ``hgb-runup BAG
--step N --slow-roll-band LO:HI`` compensates and draws them."""
from __future__ import annotations

import numpy as np

from hgb_core.errors import IdentificationError
from hgb_identification import order

#: The orders a campaign step's export and report carry.
ORDERS = (1, 2)


def step_track(x, y, angle, fs: float):
    """``(track, None)``: the step's order track (:class:`hgb_identification.order.OrderTrack`),
    or ``(None, reason)`` where the record has no encoder angle or too few revolutions."""
    if angle is None or not np.all(np.isfinite(angle)):
        return None, 'no encoder angle in the record'
    try:
        return order.track(x, y, angle, fs, ORDERS), None
    except IdentificationError as exc:
        return None, str(exc)


def ramp_criticals(step: int, label: str, direction: str, x, y, angle, fs: float) -> dict:
    """A ramp step's 1X critical speeds (raw vectors; half-power AF, phase change), as a
    report row: ``{'step', 'label', 'direction', 'speeds_rpm', 'critical_speeds', 'note'}``."""
    tr, why = step_track(x, y, angle, fs)
    row = {'step': step, 'label': label, 'direction': direction, 'speeds_rpm': None, 'critical_speeds': [],
           'note': ''}
    if tr is None:
        row['note'] = f'no 1X analysis: {why}'
        return row
    row['speeds_rpm'] = [float(tr.speed_rpm.min()), float(tr.speed_rpm.max())]
    row['critical_speeds'] = order.critical_speeds(tr, 1)
    if not row['critical_speeds']:
        row['note'] = 'no 1X peak that stands out as a resonance'
    return row


def markdown(rows) -> list[str]:
    """The report's section on the ramps' 1X critical speeds."""
    if not rows:
        return []
    lines = ['', '## Ramps: 1X critical speeds', '', 'Raw 1X vectors (no slow-roll compensation) by order tracking '
             'on the encoder angle; the critical speed is the peak of the 1X orbit\'s semi-major axis, its AF by '
             'the half-power method.  The figures: `hgb-runup DIR/bag --step N --plot`.', '',
             '| step | label | ramp | speeds (rpm) | critical (rpm) | 1X (um pk) | AF | phase change (deg, x) |',
             '|---|---|---|---|---|---|---|---|']
    for r in rows:
        span = '' if r['speeds_rpm'] is None else '{:.0f}-{:.0f}'.format(*r['speeds_rpm'])
        if not r['critical_speeds']:
            lines.append(f'| {r["step"]} | {r["label"]} | {r["direction"]} | {span} | {r["note"]} | | | |')
        for c in r['critical_speeds']:
            af = c['amplification_factor']
            ph = c.get('phase_change_deg')
            lines.append(f'| {r["step"]} | {r["label"]} | {r["direction"]} | {span} | {c["speed_rpm"]:.0f} | '
                         f'{c["amplitude_m"] * 1e6:.2f} | {"-" if af is None else f"{af:.1f}"} | '
                         f'{"-" if not ph else f"{ph[0]:.0f}"} |')
    return lines
