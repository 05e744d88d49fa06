"""The rotor-bearing system of the rig: the FE rotor with the MRE gas bearing at
its node (ROS-free)."""
from __future__ import annotations

import numpy as np

from hgb_core.lru import LRU
from hgb_model.film import BearingModel, feed_pressures
from .analysis import gas_bearing_load
from .fe import Rotor, load_yaml
from .modes import RotorModel
from hgb_core.errors import ModelError


#: how the rotor sees the gas bearing: at each mode's own whirl frequency (exact), or
#: at the spin frequency for every mode (one reading of the paper's Eq. 11)
COEFFICIENTS = ('whirl', 'synchronous')


class GasBearing:
    """K(w), D(w) of the gas bearing at a set of feed pressures, as a rotor bearing;
    ``coefficients='synchronous'`` evaluates them at the spin frequency for every mode.

    ``__call__(speed_rpm, whirl_hz)`` evaluates the model exactly (the bearing
    model caches equilibria per speed and coefficients per whirl frequency);
    ``approx`` evaluates a reduced model of the film built once per speed, exact in
    value and first two derivatives at ``n_freq`` whirl frequencies spread over
    0..``f_max`` (Hz; :meth:`~hgb_model.film.BearingModel.reduced_impedance`), for the
    first stage of the eigenvalue iteration and for scans.  Above ``f_max`` too: it
    extrapolates well (on the rig at 20000 rpm, f_max 2 kHz: 1e-8 of K and 2e-7 of D
    at 3.7 kHz, 2e-6 and 5e-5 at 15 kHz; src/hgb_model/test/test_stability_search.py),
    and the shaft's high modes a threshold examines would otherwise cost a full film
    solution per fixed-point step.
    """

    def __init__(self, model: BearingModel, feed, load, f_max: float = 2000.0, n_freq: int = 3,
                 coefficients: str = 'whirl'):
        if coefficients not in COEFFICIENTS:
            raise ModelError(f'coefficients must be one of {", ".join(COEFFICIENTS)}, got {coefficients!r}')
        self.model = model
        self.feed = np.asarray(feed, float)
        self.load = load
        self.freqs = tuple(float(f) for f in np.linspace(0.0, f_max, max(int(n_freq), 2)))
        self.synchronous = coefficients == 'synchronous'
        self._reduced: LRU = LRU(64)               # per speed: bounded (hgb_core.lru)

    def _f(self, speed_rpm, whirl_hz) -> float:
        return float(speed_rpm) / 60.0 if self.synchronous else abs(float(whirl_hz))

    def __call__(self, speed_rpm: float, whirl_hz: float):
        c = self.model.operating_point(speed_rpm, self.feed, (self._f(speed_rpm, whirl_hz),), self.load).coefficients[0]
        return c.K, c.D

    def impedance(self, speed_rpm: float, s: complex) -> np.ndarray:
        """Z(s) (N/m, complex 2x2): the film's at complex s; synchronous: K + s D at the spin frequency."""
        if self.synchronous:
            K, D = self(speed_rpm, 0.0)
            return K + s * D
        return self.model.impedance(speed_rpm, self.feed, (s,), self.load)[0]

    def approx(self, speed_rpm: float, whirl_hz: float):
        f = self._f(speed_rpm, whirl_hz)
        key = round(float(speed_rpm), 6)
        if key not in self._reduced:
            self._reduced[key] = self.model.reduced_impedance(speed_rpm, self.feed, self.freqs, self.load)
        return self._reduced[key].coefficients(f)


def rig_system(rotor_file=None, bearing_file=None, strategy: str | None = None, pressures=None,  # noqa: PLR0913 - keyword options of a public entry point, each documented
               grid=None, injection_model: str | None = None, load=None,
               bearing_model: BearingModel | None = None, reduction: int | None = None,
               coefficients: str = 'whirl', rotor_data: dict | None = None) -> tuple[RotorModel, GasBearing | None]:
    """The rotor of ``rotor_file`` (default: the rig; or the rotor-file mapping
    ``rotor_data``) with its ``type: gas`` bearing modelled by the MRE bearing of
    ``bearing_file`` at the strategy or pressures, loaded with the rotor's static
    reaction there (:func:`~hgb_model.rotor.analysis.gas_bearing_load`; ``load``, N, x
    and y, overrides it)."""
    from hgb_model.film import DEFAULT_GRID
    bm = bearing_model or BearingModel.from_file(bearing_file, grid or DEFAULT_GRID, injection_model)
    if rotor_data is None:
        rotor_data, source = load_yaml(rotor_file, 'rig_rotor.yaml')
    else:
        source = str(rotor_file or 'rotor')
    if load is None:
        load = gas_bearing_load(rotor_data, source)
    gas = GasBearing(bm, feed_pressures(bm.bearing, strategy, pressures), load, coefficients=coefficients)
    rotor = Rotor.from_dict(rotor_data, source, gas_bearing=gas)
    used = any(b.kind == 'gas' for b in rotor.bearings)
    return RotorModel(rotor, reduction=reduction), gas if used else None


class Predictor:
    """What model_node predicts at an operating point: the gas bearing's K, D at the
    whirl frequencies (Hz) and the rotor-bearing modes, on one bearing model, with a
    rotor model per feed kept in a bounded cache (``rotors`` feeds; measured feeds vary)."""

    def __init__(self, bearing_model: BearingModel, rotor_file=None, reduction: int | None = 12, rotors: int = 16):
        self.model, self.rotor_file, self.reduction = bearing_model, rotor_file, reduction
        #: the film's load (N, x and y): the rotor's static reaction at the gas bearing
        self.load = gas_bearing_load(*load_yaml(rotor_file, 'rig_rotor.yaml'))
        self._rotors: LRU = LRU(rotors)

    def rotor(self, feed) -> RotorModel:
        key = tuple(np.round(feed, 1))
        model = self._rotors.get(key)
        if model is None:
            model = rig_system(self.rotor_file, pressures=list(feed), bearing_model=self.model,
                               reduction=self.reduction, load=self.load)[0]
            self._rotors[key] = model
        return model

    def bearing(self, speed_rpm: float, feed, whirl_hz):
        """The bearing's operating point (equilibrium, K and D at ``whirl_hz``)."""
        return self.model.operating_point(speed_rpm, feed, whirl_hz, self.load)

    def modes(self, speed_rpm: float, feed, count: int):
        return self.rotor(feed).modes(speed_rpm, count)
