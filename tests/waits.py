"""Waiting for an event of the graph in a test: every wait returns when its event comes;
its bound is generous, since the suite runs beside CPU tests (and CI on a busy host)."""
import time

#: The shortest bound of a wait (s): a loaded machine may take this long to start a node.
EVENT_S = 60.0


def until(mon, predicate, timeout: float = EVENT_S, step: float = 0.05, floor: float = EVENT_S) -> bool:
    """Spin the monitor until ``predicate()`` holds, for ``timeout`` s but never less than
    ``floor``; the predicate's last value."""
    end = time.monotonic() + max(timeout, floor)
    while time.monotonic() < end:
        if predicate():
            return True
        mon.spin(step)
    return predicate()


def repeat_until(mon, action, predicate, timeout: float = EVENT_S, every: float = 0.5) -> bool:
    """Do ``action`` every ``every`` s until ``predicate`` holds (a message sent before
    discovery matched the subscriber is lost), for ``timeout`` s but never less than EVENT_S."""
    end = time.monotonic() + max(timeout, EVENT_S)
    while time.monotonic() < end:
        action()
        if until(mon, predicate, every, floor=0.0):
            return True
    return predicate()
