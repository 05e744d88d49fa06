"""A campaign bag's step events (``/hgb/campaign/step``, JSON text; ROS-free): how
they are read, and the dwell window of each step.  The campaign's report and
``hgb-identify --step`` read them here."""
from __future__ import annotations

import json

from hgb_core.inputs import quote

#: The step events the campaign runner writes.
EVENTS = {'settling', 'dwell', 'done', 'aborted'}


def step_event(msg) -> dict:
    """A step event, or ``{'malformed': reason}`` (never an exception: one bad event
    is one failed step, the rest of the campaign is still analysed)."""
    try:
        e = json.loads(msg.data)
    except (ValueError, TypeError, AttributeError) as exc:
        return {'malformed': f'step event is not JSON text ({type(exc).__name__})'}
    if not isinstance(e, dict):
        return {'malformed': f'step event is a JSON {type(e).__name__}, not an object'}
    step = e.get('step')
    if isinstance(step, bool) or not isinstance(step, int) or step < 1:
        return {'malformed': f'step event without a step number ({quote(step)})'}
    if e.get('event') not in EVENTS:
        return {'malformed': f'step {step}: unknown event {quote(e.get("event"))}', 'step': step}
    return e


def windows(events):
    """Per step: (step number, its event dict, dwell start and end log times; end None: bag end)."""
    out = {}
    for k, (t, e) in enumerate(events):
        if e.get('event') == 'dwell':
            end = next((t2 for t2, e2 in events[k + 1:] if e2.get('step') == e['step'] or e2.get('event') in
                        ('settling', 'aborted')), None)
            out[e['step']] = (e, t, end)
    return out
