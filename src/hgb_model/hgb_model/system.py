"""The rotor-bearing system of the rig: the FE rotor with the MRE gas bearing at
its node (ROS-free)."""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from .bearing import RIG_LOAD, BearingModel, feed_pressures
from .rotor import Rotor, RotorModel


class GasBearing:
    """K(w), D(w) of the gas bearing at a set of feed pressures, as a rotor bearing.

    ``__call__(speed_rpm, whirl_hz)`` evaluates the model exactly (the bearing
    model caches equilibria per speed and coefficients per whirl frequency);
    ``approx`` interpolates a cubic spline over ``n_freq`` whirl frequencies in
    0..``f_max`` (Hz) built once per speed, for the first stage of the eigenvalue
    iteration and for sweeps.
    """

    def __init__(self, model: BearingModel, feed, load=RIG_LOAD, f_max: float = 2000.0, n_freq: int = 21):
        self.model = model
        self.feed = np.asarray(feed, float)
        self.load = load
        self.freqs = np.linspace(0.0, f_max, n_freq)
        self._splines: dict = {}

    def __call__(self, speed_rpm: float, whirl_hz: float):
        c = self.model.operating_point(speed_rpm, self.feed, (abs(float(whirl_hz)),), self.load).coefficients[0]
        return c.K, c.D

    def approx(self, speed_rpm: float, whirl_hz: float):
        f = abs(float(whirl_hz))
        if f > self.freqs[-1]:
            return self(speed_rpm, f)
        key = round(float(speed_rpm), 6)
        if key not in self._splines:
            op = self.model.operating_point(speed_rpm, self.feed, tuple(self.freqs), self.load)
            K = np.array([c.K for c in op.coefficients])
            D = np.array([c.D for c in op.coefficients])
            self._splines[key] = (CubicSpline(self.freqs, K, axis=0), CubicSpline(self.freqs, D, axis=0))
        sK, sD = self._splines[key]
        return sK(f), sD(f)


def rig_system(rotor_file=None, bearing_file=None, strategy: str | None = None, pressures=None,
               grid=None, injection_model: str = 'paper', load=RIG_LOAD,
               bearing_model: BearingModel | None = None, reduction: int | None = None
               ) -> tuple[RotorModel, GasBearing | None]:
    """The rotor of ``rotor_file`` (default: the rig) with its ``type: gas`` bearing
    modelled by the MRE bearing of ``bearing_file`` at the strategy or pressures."""
    from .bearing import DEFAULT_GRID
    bm = bearing_model or BearingModel.from_file(bearing_file, grid or DEFAULT_GRID, injection_model)
    gas = GasBearing(bm, feed_pressures(bm.bearing, strategy, pressures), load)
    rotor = Rotor.from_file(rotor_file, gas_bearing=gas)
    used = any(b.kind == 'gas' for b in rotor.bearings)
    return RotorModel(rotor, reduction=reduction), gas if used else None
