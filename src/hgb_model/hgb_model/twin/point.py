"""The twin's modal model at one operating point (ROS-free): the modes' eigenvalues,
shapes at the probes (the disc) and the gas bearing, their participations of forces
there and at the other unbalance planes, the 1x responses per kg m of unbalance, and
what the modes' spectra give (:mod:`hgb_model.twin.model` computes the points)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hgb_core.modal import TWO_PI


@dataclass
class ModalPoint:
    """The twin's modal model at one operating point (speed, feed pressures)."""

    speed_rpm: float
    pressures: tuple[float, ...]
    lam: np.ndarray            # (r,) eigenvalues (1/s)
    disc: np.ndarray           # (r, 2) shape at the disc, x and y (m per unit modal coordinate)
    bearing: np.ndarray        # (r, 2) shape at the gas bearing
    g_disc: np.ndarray         # (r, 2) participation of a force at the disc, x and y
    g_bearing: np.ndarray      # (r, 2) participation of a force at the gas bearing
    unb_disc: np.ndarray       # (2,) 1x response at the disc per kg m of unbalance (complex)
    unb_bearing: np.ndarray    # (2,) 1x response at the gas bearing per kg m
    e0: np.ndarray             # (2,) static journal centre (m)
    modes: list = field(default_factory=list)      # the rotor Modes (hgb_model.rotor.modes.Mode)
    #: the other unbalance planes (TwinModel's ``planes``, nodes of the rotor): per mode the
    #: participation of a force at each, (r, P, 2), and the 1x response per kg m at each,
    #: (P, 4): at the disc x, y and at the gas bearing x, y
    g_planes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2), complex))
    unb_planes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), complex))
    #: :func:`interpolate`'s own: this point's fields stacked, and its mode matches to others
    memo: dict = field(default_factory=dict, repr=False, compare=False)

    def modal_unbalance(self, g: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The 1x response per kg m of unbalance at the disc (or where a force has the
        participation ``g``, (r, 2)): x, y at the disc and at the gas bearing (complex, m
        per kg m) that this point's modes alone give: the force ``Re(F e^{i Omega t})``,
        ``F = Omega^2 (1, -i)``, through
        ``X = sum_r phi_r (g_r . F) / (i Omega - lambda_r) + conj(phi_r) (conj(g_r) . F) / (i Omega - conj(lambda_r))``."""
        g = self.g_disc if g is None else g
        w = TWO_PI * self.speed_rpm / 60
        F = w ** 2 * np.array([1.0, -1j])
        a = (g @ F) / (1j * w - self.lam)
        b = (np.conj(g) @ F) / (1j * w - np.conj(self.lam))
        return a @ self.disc + b @ np.conj(self.disc), a @ self.bearing + b @ np.conj(self.bearing)

    def modal_unbalance_planes(self) -> np.ndarray:
        """:meth:`modal_unbalance` for each other plane, (P, 4): disc x, y, bearing x, y."""
        P = self.unb_planes.shape[0]
        out = np.zeros((P, 4), complex)
        for k in range(P):
            out[k, :2], out[k, 2:] = self.modal_unbalance(self.g_planes[:, k, :])
        return out

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """The per-mode fields as one (r, 9 + 2P) complex array (lam, disc, bearing, g_disc,
        g_bearing, each other plane's g) and the per-point ones as one (6 + 4P,): the 1x
        response less its modal part (:meth:`modal_unbalance`; smooth in speed where the
        response itself peaks at a critical speed) at the disc and the bearing, e0, and
        each other plane's 1x response less its modal part."""
        if 'stacked' not in self.memo:
            md, mb = self.modal_unbalance()
            r = self.lam.size
            self.memo['stacked'] = (np.column_stack([self.lam, self.disc, self.bearing, self.g_disc, self.g_bearing,
                                                     self.g_planes.reshape(r, -1)]).astype(complex),
                                    np.concatenate([self.unb_disc - md, self.unb_bearing - mb, self.e0,
                                                    (self.unb_planes - self.modal_unbalance_planes()).ravel()
                                                    ]).astype(complex))
        return self.memo['stacked']

    def with_stacked(self, speed_rpm: float, modal: np.ndarray, static: np.ndarray) -> 'ModalPoint':
        """A point at ``speed_rpm`` from fields in :meth:`stacked`'s layout (an interpolation
        of points' fields): its 1x responses the modes' own plus the rest given."""
        from dataclasses import replace
        r, P = modal.shape[0], (modal.shape[1] - 9) // 2
        out = replace(self, speed_rpm=float(speed_rpm), lam=modal[:, 0], disc=modal[:, 1:3], bearing=modal[:, 3:5],
                      g_disc=modal[:, 5:7], g_bearing=modal[:, 7:9], g_planes=modal[:, 9:].reshape(r, P, 2),
                      e0=static[4:6].real, memo={})
        md, mb = out.modal_unbalance()
        out.unb_disc, out.unb_bearing = md + static[0:2], mb + static[2:4]
        out.unb_planes = out.modal_unbalance_planes() + static[6:].reshape(P, 4)
        return out

    def probe_psd(self, freqs_hz, forcing: float, modes=None) -> np.ndarray:
        """One-sided PSD (m^2/Hz) of the disc's x and y, shape (len(freqs_hz), 2), under
        the ambient force at the disc (white, ``forcing`` N/sqrt(Hz) one-sided per axis),
        from the modes listed in ``modes`` (default all): the transfer from F to x is
        ``sum_r phi_rx g_r / (i w - lambda_r) + conj(phi_rx g_r) / (i w - conj(lambda_r))``."""
        w = TWO_PI * np.atleast_1d(np.asarray(freqs_hz, float))[:, None]
        out = np.zeros((w.shape[0], 2))
        for ch in range(2):
            T = np.zeros((w.shape[0], 2), complex)
            for r in (range(self.lam.size) if modes is None else modes):
                a = self.disc[r, ch] * self.g_disc[r]
                T += a / (1j * w - self.lam[r]) + np.conj(a) / (1j * w - np.conj(self.lam[r]))
            out[:, ch] = forcing ** 2 * np.sum(np.abs(T) ** 2, axis=1)
        return out

    def visibility(self, forcing: float, noise_m: float, fs: float) -> np.ndarray:
        """Per mode, how far its peak stands out of the probe spectrum: its own PSD at
        its frequency over the probe noise's (``2 noise_m^2 / fs``) plus the other
        modes' there, the larger of x and y.  Below about 1 no record shows it."""
        out = np.zeros(self.lam.size)
        for r in range(self.lam.size):
            f = abs(self.lam[r].imag) / TWO_PI
            own = self.probe_psd([f], forcing, [r])[0]
            rest = self.probe_psd([f], forcing, [q for q in range(self.lam.size) if q != r])[0]
            out[r] = float(np.max(own / (2 * noise_m ** 2 / fs + rest)))
        return out
