"""The project's error types: one base, one subclass per layer (ROS-free).

Every error the toolkit raises on bad input derives from :class:`HgbError`, so a
caller can catch them all; the layer's subclass says where it arose.  They also
derive from ``ValueError`` (bad input), as they always have, so code that caught
``ValueError`` still does.

=========================  ==========================================================
``CoreError``              the shared base: probe codec, setpoints, strategy grammar
``SensorError``            acquisition (hgb_sensors) and bags (hgb_core.bags)
``InjectionError``         the actuators (hgb_injection)
``ModelError``             the bearing, the rotor, the CFD case (hgb_model)
``IdentificationError``    identification (hgb_identification)
``BringupError``           the application: graph runs, campaigns (hgb_bringup)
=========================  ==========================================================
"""
from __future__ import annotations


class HgbError(ValueError):
    """Base of every error the toolkit raises on bad input or an impossible request."""


class CoreError(HgbError):
    """Raised by hgb_core: a malformed probe block, setpoint or strategy."""


class SensorError(HgbError):
    """Raised by hgb_sensors: a backend's configuration, a bag."""


class InjectionError(HgbError):
    """Raised by hgb_injection."""


class ModelError(HgbError):
    """Raised by hgb_model: a bearing or rotor file, a grid, a CFD case."""


class IdentificationError(HgbError):
    """Raised by hgb_identification: a record that cannot be identified."""


class BringupError(HgbError):
    """Raised by hgb_bringup: a plan, a graph run, a campaign bag."""
