"""What a rotordynamicist looks at before a stability study (ROS-free): mode shapes and
their energy split, the Campbell diagram's modes tracked by MAC with their critical
speeds, the unbalance response (Bode, amplification factor, separation margin), the
static deflection under gravity and the undamped critical speed map.

Conventions: x horizontal, y vertical (gravity -y), z along the shaft from node 1;
DOFs per node ``(u, v, phi_x, phi_y)`` as :meth:`~hgb_model.rotor.fe.Rotor.matrices`;
responses ``q(t) = Re(X e^{i Omega t})`` as :meth:`RotorModel.unbalance_response`
(the twin's 1x).  SI units; speeds in rpm, frequencies in Hz.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from hgb_core.criticals import orbit_axes, peaks, required_margin, separation_margin  # noqa: F401 - the model's API
from hgb_core.modal import TWO_PI
from hgb_model.film import GRAVITY
from .fe import Rotor, RotorError
from .modes import Mode, RotorModel

#: Unit of unbalances: g mm in kg m (the twin's and the commands').
GMM = 1e-6


# --- mode shapes ------------------------------------------------------------------------
def lateral_shape(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x and y displacements at the nodes of a full-coordinate shape, scaled so that the
    largest orbit's semi-major axis is 1 and that node's dominant whirl component is
    real positive (complex, one per node)."""
    u, v = shape[0::4], shape[1::4]
    # u + i v = fwd e^{i w t} + conj(bwd) e^{-i w t}: the forward and backward whirl parts
    fwd, bwd = (u + 1j * v) / 2, (u - 1j * v) / 2
    major = np.abs(fwd) + np.abs(bwd)
    k = int(np.argmax(major))
    c = fwd[k] if abs(fwd[k]) >= abs(bwd[k]) else bwd[k]
    scale = (abs(c) / c if c != 0 else 1.0) / (major[k] if major[k] > 0 else 1.0)
    return u * scale, v * scale


def peak_instant(x: np.ndarray, y: np.ndarray) -> complex:
    """``e^{i theta}`` of the instant the largest orbit is at its semi-major axis: the
    shape times it, real part, is the shaft's deflected line then."""
    k = int(np.argmax(np.abs(x + 1j * y) + np.abs(x - 1j * y)))
    theta = np.linspace(0, np.pi, 361)
    r = np.hypot((x[k] * np.exp(1j * theta)).real, (y[k] * np.exp(1j * theta)).real)
    return complex(np.exp(1j * theta[int(np.argmax(r))]))


def log_decrement(mode: Mode) -> float:
    """Logarithmic decrement 2 pi zeta / sqrt(1 - zeta^2) = -2 pi Re(lambda) / Im(lambda)."""
    return float(-TWO_PI * mode.eigenvalue.real / abs(mode.eigenvalue.imag))


def energy_shares(model: RotorModel, speed_rpm: float, mode: Mode) -> dict:
    """The mode's strain energy in the shaft against that in the bearings' springs
    (``1/2 Re(q^H K q)``, the bearings' K at the mode's whirl frequency).  The bearings
    carry no mass: at the mode's peak the rotor's kinetic energy is these two, so the
    shares are also how its kinetic energy is stored (a bearing mode: bearings near 1).
    Full coordinates; ``{'rotor': share, 'bearings': share}``."""
    q = mode.shape
    _, Ks, _ = model.rotor.matrices()
    u_rotor = float(np.real(np.conj(q) @ Ks @ q)) / 2
    u_bear = 0.0
    f = abs(mode.eigenvalue.imag) / TWO_PI
    for b in model.rotor.bearings:
        K, _ = b.coefficients(speed_rpm, f)
        i = 4 * (b.node - 1)
        d = q[i:i + 2]
        u_bear += float(np.real(np.conj(d) @ ((K + K.T) / 2) @ d)) / 2
    total = u_rotor + u_bear
    return {'rotor': u_rotor / total, 'bearings': u_bear / total} if total > 0 else {'rotor': None, 'bearings': None}


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion of two complex shapes (0..1)."""
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(abs(np.vdot(a, b)) ** 2 / den) if den > 0 else 0.0


# --- Campbell: modes tracked over speed --------------------------------------------------
@dataclass
class Track:
    """One mode followed over speed: per speed index its Mode (None where lost)."""

    modes: list

    def values(self, fn) -> np.ndarray:
        return np.array([np.nan if m is None else fn(m) for m in self.modes])


def track_modes(results: list[list[Mode]], min_mac: float = 0.5) -> list[Track]:
    """Link each speed's modes to the previous speed's by MAC of their lateral shapes
    (an assignment that maximises MAC + frequency closeness; not by sort order, so a
    crossing or veering pair keeps its identity).  A mode that matches nothing at
    ``min_mac`` starts a track of its own."""
    tracks: list[Track] = []
    n = len(results)
    for k, ms in enumerate(results):
        shapes = [np.concatenate(lateral_shape(m.shape)) for m in ms]
        live = [t for t in tracks if t.modes[k - 1] is not None] if k else []
        for t in tracks:
            t.modes.append(None)
        if live and ms:
            prev = [np.concatenate(lateral_shape(t.modes[k - 1].shape)) for t in live]
            score = np.zeros((len(live), len(ms)))
            for i, t in enumerate(live):
                f0 = t.modes[k - 1].frequency_hz
                for j, m in enumerate(ms):
                    score[i, j] = mac(prev[i], shapes[j]) - abs(m.frequency_hz - f0) / max(f0, 1e-9)
            rows, cols = linear_sum_assignment(-score)
            used = set()
            for i, j in zip(rows, cols):
                if mac(prev[i], shapes[j]) >= min_mac:
                    live[i].modes[k] = ms[j]
                    used.add(j)
        else:
            used = set()
        for j, m in enumerate(ms):
            if j not in used:
                tracks.append(Track([None] * k + [m]))
    for t in tracks:
        t.modes += [None] * (n - len(t.modes))
    return tracks


def critical_speeds(speeds_rpm, tracks: list[Track], orders=(1, 2)) -> list[dict]:
    """Where a tracked mode's damped frequency crosses ``order`` x the running speed
    (linear between the speeds): ``{speed_rpm, mode (track index), whirl, order,
    frequency_hz}``, ascending by speed."""
    sp = np.asarray(speeds_rpm, float)
    out = []
    for ti, t in enumerate(tracks):
        fd = t.values(lambda m: abs(m.damped_frequency_hz))
        for order in orders:
            g = fd - order * sp / 60
            for k in range(sp.size - 1):
                if not (np.isfinite(g[k]) and np.isfinite(g[k + 1])) or g[k] * g[k + 1] > 0 or g[k] == g[k + 1]:
                    continue
                if g[k + 1] == 0 and k + 2 < sp.size:
                    continue                              # counted at the next interval
                s = sp[k] + (sp[k + 1] - sp[k]) * g[k] / (g[k] - g[k + 1])
                near = t.modes[k] if abs(s - sp[k]) <= abs(s - sp[k + 1]) else t.modes[k + 1]
                out.append({'speed_rpm': float(s), 'mode': ti, 'whirl': near.whirl, 'order': int(order),
                            'frequency_hz': float(order * s / 60)})
    return sorted(out, key=lambda c: c['speed_rpm'])


# --- unbalance response ------------------------------------------------------------------
@dataclass
class Unbalance:
    """An unbalance ``U = m e`` (kg m) at a node, at ``phase`` (rad) from the shaft's
    angle zero."""

    node: int
    kgm: float
    phase: float = 0.0


def unbalance_sweep(model: RotorModel, speeds_rpm, unbalances: list[Unbalance], progress=None) -> np.ndarray:
    """Complex amplitudes X of every DOF (full coordinates) at each speed, the
    unbalances' responses summed (the model is linear): shape (speeds, n_dof)."""
    out = []
    for i, s in enumerate(speeds_rpm):
        X = sum(model.unbalance_response(float(s), u.node, u.kgm, u.phase) for u in unbalances)
        out.append(X)
        if progress:
            progress(i + 1, len(speeds_rpm))
    return np.array(out)


# --- static deflection ---------------------------------------------------------------------
def static_deflection(model: RotorModel, speed_rpm: float) -> dict:
    """The shaft's deflection under its own weight (consistent mass, discs included) on
    the bearings' static stiffness (K at whirl 0, the gas film's at the speed): full
    model.  Returns the node displacements x, y (m) and each bearing's reaction (N)."""
    r = model.rotor
    M, Ks, _ = r.matrices()
    K = Ks.copy()
    Kb = []
    for b in r.bearings:
        Kc, _ = b.coefficients(speed_rpm, 0.0)
        i = 4 * (b.node - 1)
        K[i:i + 2, i:i + 2] += Kc
        Kb.append((b, Kc))
    ey = np.zeros(r.n_dof)
    ey[1::4] = 1.0                                        # a unit translation in y of every node
    F = -GRAVITY * (M @ ey)
    q = np.linalg.solve(K, F)
    reactions = []
    for b, Kc in Kb:
        i = 4 * (b.node - 1)
        reactions.append({'node': b.node, 'kind': b.kind, 'force_n': (-(Kc @ q[i:i + 2])).tolist()})
    return {'x': q[0::4], 'y': q[1::4], 'weight_n': float(-F.sum()), 'reactions': reactions}


def gas_bearing_load(rotor_data: dict, source: str = '') -> tuple[float, float]:
    """The load the rotor of a rotor-file mapping puts on its ``type: gas`` bearing (N,
    x and y; gravity along -y): minus that bearing's static reaction under the rotor's
    weight (:func:`static_deflection`), the one definition every model with a rotor
    loads the film with.  On two bearings the reactions are statics alone (moment
    balance), whatever the bearings' stiffness, so the gas bearing stands in as a stiff
    spring; on more they are those of stiff supports.  (0, 0) without a gas bearing."""
    def stiff(speed_rpm, whirl_hz):
        return np.eye(2) * 1e9, np.zeros((2, 2))
    rotor = Rotor.from_dict(rotor_data, source, gas_bearing=stiff)
    if not any(b.kind == 'gas' for b in rotor.bearings):
        return 0.0, 0.0
    try:
        reactions = static_deflection(RotorModel(rotor), 0.0)['reactions']
    except np.linalg.LinAlgError:
        raise RotorError(f'{source or "rotor"}: its bearings do not hold the rotor up (no static equilibrium '
                         'under its weight: the load on the gas bearing is undefined)') from None
    gas = next(r['force_n'] for r in reactions if r['kind'] == 'gas')
    return -float(gas[0]), -float(gas[1])


# --- undamped critical speed map ---------------------------------------------------------------
def ucs(rotor, stiffnesses, count: int = 4) -> np.ndarray:
    """The first ``count`` undamped natural frequencies (Hz) of the non-rotating rotor
    with every bearing an isotropic spring k, for each k of ``stiffnesses`` (N/m): the
    undamped critical speed map (gyroscopics and damping left out, as ROSS's
    ``run_ucs`` by default).  Shape (len(stiffnesses), count)."""
    M, Ks, _ = rotor.matrices()
    x = np.sort(np.r_[np.arange(0, rotor.n_dof, 4), np.arange(2, rotor.n_dof, 4)])    # the x plane: u, phi_x
    Mx, Kx = M[np.ix_(x, x)], Ks[np.ix_(x, x)]
    pos = {int(d): k for k, d in enumerate(x)}
    out = []
    for k in np.atleast_1d(stiffnesses):
        K = Kx.copy()
        for b in rotor.bearings:
            j = pos[4 * (b.node - 1)]
            K[j, j] += float(k)
        w2 = sla.eigh(K, Mx, eigvals_only=True, subset_by_index=[0, count - 1])
        out.append(np.sqrt(np.maximum(w2, 0.0)) / TWO_PI)
    return np.array(out)
