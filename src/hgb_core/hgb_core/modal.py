"""Modal conventions shared by the model (hgb_model) and the identification
(hgb_identification), so that what they compare is defined once.

For an eigenvalue lambda (1/s) with Im lambda > 0: natural frequency
|lambda| / 2 pi, damped frequency Im lambda / 2 pi (Hz), damping factor
-Re lambda / |lambda|.  Whirl: for a response q = shape e^{lambda t}, the disc's
z = x + i y has forward amplitude |u + i v| / 2 and backward |u - i v| / 2, with
u, v the shape's x and y amplitudes; forward (with the spin, +x towards +y) when
the forward part dominates.
"""
from __future__ import annotations

from numpy.typing import ArrayLike

import numpy as np
from .errors import CoreError

TWO_PI = 2 * np.pi


class EigenvalueMode:
    """Mixin: modal parameters of an ``eigenvalue`` attribute (complex, 1/s)."""

    eigenvalue: complex

    @property
    def frequency_hz(self) -> float:
        return abs(self.eigenvalue) / TWO_PI

    @property
    def damped_frequency_hz(self) -> float:
        return self.eigenvalue.imag / TWO_PI

    @property
    def damping_factor(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue)


def whirl_sense(u: ArrayLike, v: ArrayLike) -> float:
    """(forward - backward) / (forward + backward) power of x and y amplitudes (complex,
    scalars or arrays of nodes): +1 circular forward, -1 circular backward, 0 planar."""
    u, v = np.asarray(u), np.asarray(v)
    fwd = np.sum(np.abs(u + 1j * v) ** 2)
    bwd = np.sum(np.abs(u - 1j * v) ** 2)
    return float((fwd - bwd) / (fwd + bwd)) if fwd + bwd > 0 else 0.0


def whirl(u: ArrayLike, v: ArrayLike) -> str:
    """'forward' or 'backward' from x and y amplitudes (complex, scalars or arrays of nodes)."""
    return 'forward' if whirl_sense(u, v) >= 0 else 'backward'


#: Which member of a split pair a measured natural frequency stands for, when the
#: measurement gives one number and no whirl (the paper's Tables 3-4): the mode
#: nearest it in frequency of either whirl, or of the named whirl; or, by the
#: probes' and the feed's orientation alone (not by the measured number), ``vertical``:
#: the lowest mode whose orbit is vertically polarised (``vertical_ratio``, the norm of
#: its y amplitudes over its x amplitudes, at least 1; else the most vertical one):
#: the mode the vertical probes and the vertical feed pair see.
MEASURED_MODES = ('nearest', 'forward', 'backward', 'vertical')
#: The default rule (docs/fidelity.md says why): it assumes nothing of the rig's
#: probes and method, which the paper does not describe.
DEFAULT_MEASURED_MODE = 'nearest'


def measured_mode(candidates, frequency_hz: float, rule: str = DEFAULT_MEASURED_MODE):
    """The candidate (anything with ``frequency_hz`` and ``whirl``, 'forward' or
    'backward', as attributes or keys; ``vertical_ratio`` for the vertical rule) a
    measured frequency stands for under ``rule`` (:data:`MEASURED_MODES`):
    the nearest in frequency, among the rule's whirl when any candidate has it.
    ValueError for an unknown rule or no candidates.  The one rule of the calibration,
    ``hgb-model report``, the campaign report and model_node's comparison (an
    identified mode, whose whirl the probes see, is paired by the rule of its whirl)."""
    if rule not in MEASURED_MODES:
        raise CoreError(f'unknown measured-mode rule {rule!r} (known: {", ".join(MEASURED_MODES)})')
    pool = list(candidates)
    if not pool:
        raise CoreError('no mode to compare the measurement with')
    def get(m, key):
        return m[key] if isinstance(m, dict) else getattr(m, key)
    if rule == 'vertical':
        try:
            ratio = [float(get(m, 'vertical_ratio')) for m in pool]
        except (KeyError, AttributeError):
            raise CoreError('the vertical rule needs each mode\'s vertical_ratio (its shape)') from None
        vertical = [m for m, r in zip(pool, ratio) if r >= 1.0]
        if vertical:
            return min(vertical, key=lambda m: get(m, 'frequency_hz'))
        return pool[int(np.argmax(ratio))]
    if rule != 'nearest':
        pool = [m for m in pool if get(m, 'whirl') == rule] or pool
    return min(pool, key=lambda m: abs(get(m, 'frequency_hz') - frequency_hz))
