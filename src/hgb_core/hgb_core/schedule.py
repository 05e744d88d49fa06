"""The injection schedule (ROS-free): bands of per-orifice pressures against speed,
written by ``hgb-model schedule`` and followed by supervisor_node.  The file is
``{schedule: {hysteresis_rpm, bands: [{from_rpm, to_rpm, pressures, ...}, ...]}}``
(docs/closed_loop.md); this module is the one reader of which band is in force,
shared by the writer's tests and the supervisor."""
from __future__ import annotations


def pressures_for(schedule_data: dict, speed_rpm: float, current_band: int | None = None) -> int:
    """The band of a schedule in force at a speed.  Up: at a band's start (its
    pressures are the ones stable there).  Down: only ``hysteresis_rpm`` below the
    start of the band in force, so the injection does not chatter when the speed
    hovers at a switch speed."""
    bands, h = schedule_data['bands'], float(schedule_data.get('hysteresis_rpm', 0.0))
    k = 0
    for i, b in enumerate(bands):
        if speed_rpm >= b['from_rpm']:
            k = i
    if current_band is not None and k < current_band and speed_rpm >= bands[current_band]['from_rpm'] - h:
        return current_band
    return k
