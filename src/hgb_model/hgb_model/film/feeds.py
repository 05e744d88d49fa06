"""The feed restrictors of the hybrid bearing: the mass flow of one orifice from its
supply into the film, side by side behind one interface (ROS-free).

Every law gives, on the film cells an orifice covers, the nondimensional source
``s = 12 mu R_g T mdot / (p_a^2 C^3)`` (hgb_model.film.reynolds scales the MRE with it)
and its derivatives with respect to the film pressure P = p / p_a and film
thickness H = h / C, at feed pressure P_s = p_s / p_a.  The film cell's share of
the orifice is the weight of the parabolic profile over the cells (geometry.Grid).

``orifice``      (the rig's default) inherent/orifice restrictor: an isentropic
                 nozzle with discharge coefficient C_d through the smaller of the
                 bore area pi d^2 / 4 and the curtain area pi d h where the jet
                 enters the gap, choked below the critical pressure ratio
                 (2 / (k + 1))^(k / (k - 1)) = 0.528 for air:
                 ``mdot = C_d A p_s sqrt(2 k / ((k - 1) R_g T)) phi(p / p_s)``,
                 ``phi(r) = sqrt(r^(2/k) - r^((k+1)/k))`` (phi at the critical ratio below it).
``compressible`` isothermal compressible laminar flow in a feed pipe of length l:
                 ``mdot = pi d^4 (p_s^2 - p^2) / (256 mu R_g T l)``; S = beta (P_s^2 - P^2) / 2.
``paper``        the paper's Eq. 8: incompressible Hagen-Poiseuille flow in the feed
                 pipe at the film density, ``mdot = (p / R_g T) pi d^4 (p_s - p) / (128 mu l)``;
                 S = beta P (P_s - P), beta = 3 pi d^4 / (32 C^3 l).  Its flow grows with
                 the film pressure below p_s / 2 (dS/dP > 0): a negative feed
                 resistance, where the equilibrium need not be unique.  Kept as the
                 paper wrote it; :meth:`Feed.warning` says when a solution sits there.

Between the restrictor and the film an orifice may hold a pocket of gas (the bore
below the pin, ``Orifice.pocket_volume``); it stores ``V / (R_g T) dp/dt`` and
adds nothing at steady state: hgb_model.film.pockets puts it on the orifice's cells,
or, behind a throttle, on a pressure node of its own between :meth:`OrificeFeed.throttle`
and :meth:`OrificeFeed.curtain` (the reason both exist apart from :meth:`Feed.flow`).
"""
from __future__ import annotations

from typing import Union


import numpy as np

from .geometry import INJECTION_MODELS, Bearing, BearingError, Orifice, check_injection_model


#: A scalar or an array, as the restrictor laws take their pressures and areas.
Num = Union[float, np.ndarray]

class Feed:
    """One orifice's restrictor law: :meth:`flow` gives s, ds/dP, ds/dH on its cells."""

    name = ''

    def __init__(self, bearing: Bearing, orifice: Orifice):
        self.b, self.o = bearing, orifice
        C, mu = bearing.clearance, bearing.viscosity
        pa, RT = bearing.ambient_pressure, bearing.gas_constant * bearing.temperature
        #: s per (kg/s): s = mass_to_s * mdot
        self.mass_to_s = 12 * mu * RT / (pa ** 2 * C ** 3)

    def flow(self, P: np.ndarray, H: np.ndarray, Ps: float):
        raise NotImplementedError

    def scale(self, Ps: float) -> float:
        """A typical |s| of this feed at feed pressure Ps: sets the solver's residual scale."""
        return float(abs(np.asarray(self.flow(np.array([1.0]), np.array([1.0]), Ps)[0])[0]))

    def warning(self, P_orifice: float, Ps: float) -> str | None:
        """A message when the solution sits where the law is not physical; else None."""
        return None


class _PipeFeed(Feed):
    def __init__(self, bearing, orifice):
        super().__init__(bearing, orifice)
        if not orifice.feed_length > 0:
            raise BearingError(f'the {self.name} feed law needs each orifice\'s feed_length (m): '
                               f'orifice at {orifice.angle_deg:g} deg has none')
        self.beta = 3 * np.pi * orifice.diameter ** 4 / (32 * bearing.clearance ** 3 * orifice.feed_length)

    def scale(self, Ps: float):
        return self.beta * Ps ** 2


class PaperFeed(_PipeFeed):
    name = 'paper'

    def flow(self, P: np.ndarray, H: np.ndarray, Ps: float):
        b = self.beta
        return b * P * (Ps - P), b * (Ps - 2 * P), 0 * P

    def warning(self, P_orifice: float, Ps: float):
        if P_orifice < Ps / 2:
            return (f'paper feed law: orifice at {self.o.angle_deg:g} deg sits at {P_orifice:.3f} p_a, below half '
                    f'its feed ({Ps / 2:.3f} p_a), where the law\'s flow grows with film pressure (negative '
                    'feed resistance; the equilibrium may not be unique)')
        return None


class CompressibleFeed(_PipeFeed):
    name = 'compressible'

    def flow(self, P: np.ndarray, H: np.ndarray, Ps: float):
        b = self.beta
        return 0.5 * b * (Ps ** 2 - P ** 2), -b * P, 0 * P


class OrificeFeed(Feed):
    """Isentropic orifice with discharge coefficient, choked flow, area min(pi d^2/4, pi d h),
    behind the orifice's throttle when it has one (``Orifice.throttle_area``: a
    second isentropic nozzle in series upstream, the pin's annular gap).
    Reverse flow (film above feed) is treated symmetrically; a straight line to zero
    flow within 0.5% of equal pressures keeps the flow differentiable."""

    name = 'orifice'
    r_lin = 0.995

    def __init__(self, bearing, orifice):
        super().__init__(bearing, orifice)
        k = bearing.heat_capacity_ratio
        self.k = k
        self.rc = (2 / (k + 1)) ** (k / (k - 1))
        self.coef = np.sqrt(2 * k / ((k - 1) * bearing.gas_constant * bearing.temperature))

    def phi(self, r: Num):
        k = self.k
        r = np.clip(r, self.rc, 1.0)
        return np.sqrt(np.maximum(r ** (2 / k) - r ** ((k + 1) / k), 0.0))

    def dphi(self, r: Num):
        k = self.k
        inside = (r > self.rc) & (r < 1)
        rr = np.clip(r, self.rc, 1.0)
        v = np.sqrt(np.maximum(rr ** (2 / k) - rr ** ((k + 1) / k), 1e-300))
        dv = ((2 / k) * rr ** (2 / k - 1) - ((k + 1) / k) * rr ** (1 / k)) / (2 * v)
        return np.where(inside, dv, 0.0)

    def nozzle(self, up: Num, down: Num, A: Num):
        """Forward flow (up >= down, pressures / p_a) through effective area A (m^2,
        discharge coefficient included): m (kg/s), dm/d(up), dm/d(down)."""
        pa = self.b.ambient_pressure
        r = down / up
        lin = r > self.r_lin
        phi_l = self.phi(np.array(self.r_lin))
        ph = np.where(lin, phi_l * (1 - r) / (1 - self.r_lin), self.phi(r))
        dph = np.where(lin, -phi_l / (1 - self.r_lin), self.dphi(r))
        g = A * pa * self.coef
        return g * up * ph, g * (ph - dph * r), g * dph

    def series(self, up: Num, down: Num, A1: Num, A2: Num, iterations: int = 44):
        """Two nozzles in series, A1 upstream: the pressure between them solves
        m1(up, Pm) = m2(Pm, down) (m1 falls and m2 rises with Pm: one root in
        [down, up], found by bisection and a last Newton step).  Returns m and its derivatives with respect
        to up, down, A1, A2 (implicit differentiation)."""
        lo, hi = np.array(down, float), np.array(up, float)
        for _ in range(iterations):
            Pm = 0.5 * (lo + hi)
            more = self.nozzle(up, Pm, A1)[0] > self.nozzle(Pm, down, A2)[0]
            lo, hi = np.where(more, Pm, lo), np.where(more, hi, Pm)
        Pm = 0.5 * (lo + hi)
        for polish in (True, False):                      # one Newton step to round-off, then the values
            m1, m1_up, m1_dn = self.nozzle(up, Pm, A1)
            m2, m2_up, m2_dn = self.nozzle(Pm, down, A2)
            g_Pm = m1_dn - m2_up                          # < 0
            if polish:
                Pm = np.clip(Pm - (m1 - m2) / g_Pm, lo, hi)
        dPm = lambda g_x: -g_x / g_Pm                      # noqa: E731
        m = 0.5 * (m1 + m2)
        return (m, m2_up * dPm(m1_up), m2_up * dPm(-m2_dn) + m2_dn,
                m2_up * dPm(m1 / A1), m2_up * dPm(-m2 / A2) + m2 / A2)

    def two_way(self, Pa: Num, Pb: Num, A: Num):
        """Flow from a to b (kg/s, negative from b to a) through effective area A (m^2)
        at pressures Pa, Pb (/ p_a), and its derivatives with respect to Pa, Pb and A."""
        fwd = Pa >= Pb
        m, m_up, m_dn = self.nozzle(np.where(fwd, Pa, Pb), np.where(fwd, Pb, Pa), A)
        sign = np.where(fwd, 1.0, -1.0)
        return sign * m, np.where(fwd, m_up, -m_dn), np.where(fwd, m_dn, -m_up), sign * m / A

    def curtain_area(self, H: np.ndarray):
        """Effective area (m^2) where the jet enters the film: C_d min(pi d^2 / 4, pi d h), and d/dH."""
        b, d = self.b, self.o.diameter
        area_o = np.pi * d ** 2 / 4
        area_c = np.pi * d * H * b.clearance
        use_c = area_c < area_o
        Cd = b.discharge_coefficient
        return Cd * np.where(use_c, area_c, area_o), Cd * np.where(use_c, np.pi * d * b.clearance, 0.0)

    def curtain(self, P: np.ndarray, H: np.ndarray, Pm: Num):
        """The curtain alone, fed at Pm (/ p_a) into film cells at P, H: s and its
        derivatives with respect to P, H and Pm (the throttled orifice's pocket node,
        hgb_model.film.pockets)."""
        A, dA_dH = self.curtain_area(H)
        m, m_Pm, m_P, m_A = self.two_way(Pm, P, A)
        s = self.mass_to_s
        return s * m, s * m_P, s * m_A * dA_dH, s * m_Pm

    def throttle(self, Ps: float, Pm: Num):
        """The throttle alone, from the feed at Ps into the pocket at Pm (/ p_a): s and ds/dPm."""
        m, _, m_Pm, _ = self.two_way(Ps, Pm, self.o.throttle_area)
        return self.mass_to_s * m, self.mass_to_s * m_Pm

    def scale(self, Ps: float):
        if self.o.throttle_area > 0:                  # the throttle's own flow into ambient bounds it
            return float(abs(self.throttle(Ps, 1.0)[0]))
        return super().scale(Ps)

    def flow(self, P: np.ndarray, H: np.ndarray, Ps: float):
        """The whole restrictor at film pressure P: the curtain, behind the throttle
        in series when there is one (its pocket quasi-static, one per film point;
        hgb_model.film.reynolds gives a throttled orifice its pocket node instead)."""
        A, dA_dH = self.curtain_area(H)
        At = self.o.throttle_area
        if At > 0:
            fwd = P <= Ps
            up, down = np.where(fwd, Ps, P), np.where(fwd, P, Ps)
            # forward: throttle then curtain; reverse (film above feed): curtain then throttle
            m, m_up, m_dn, m_1, m_2 = self.series(up, down, np.where(fwd, At, A), np.where(fwd, A, At))
            sign = np.where(fwd, 1.0, -1.0)
            m, m_P, m_A = sign * m, np.where(fwd, m_dn, -m_up), sign * np.where(fwd, m_2, m_1)
        else:
            m, _, m_P, m_A = self.two_way(Ps, P, A)
        s = self.mass_to_s
        return s * m, s * m_P, s * m_A * dA_dH

FEEDS = {cls.name: cls for cls in (OrificeFeed, CompressibleFeed, PaperFeed)}
assert tuple(FEEDS) == INJECTION_MODELS


def make_feed(model: str, bearing: Bearing, orifice: Orifice) -> Feed:
    check_injection_model(model)
    return FEEDS[model](bearing, orifice)
