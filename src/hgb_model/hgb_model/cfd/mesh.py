"""The blockMesh mesh of the injection zone: 16 hexahedral blocks (a half O-grid
around the orifice axis for the bore and the film below it, a ring out to a half
square of side 2 b, five blocks to the segment's edges), their cell counts and
gradings, the arc edges of the bore and the seven patches.  Axes as in the
package docstring; q0 -> q1 of every block runs along +z and q0 -> q3 along +x,
so that with y up each block is right-handed (checked as it is written)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hgb_core.errors import ModelError

from .foam import dictionary


class CaseError(ModelError):
    """A case that cannot be built; the message names the problem."""


#: The mesh's proportions (multiples of the orifice radius r0) and gradings.
INNER_HALF_SIDE = 0.5       # inner square of the O-grid, x r0
RING_HALF_SIDE = 3.0        # outer half square around the orifice, x r0
GRADING_RING = 4.0          # ring cells: outer / inner (at the bore's edge)
GRADING_OUTER = 6.0         # outer blocks: far / near the orifice
GRADING_FILM = 3.0          # film: mid-film / wall cell
GRADING_BORE = 5.0          # bore: inlet end / film end



@dataclass(frozen=True)
class Counts:
    """Cells along the mesh's edges: n1 along 45 deg of the bore's edge (90 deg
    take 2 n1), nr1 from the O-grid's square to the bore's edge, nr2 across the
    ring, nx and nz from the ring to the cyclic and outlet edges, ny through
    the film, nb up the bore."""

    n1: int
    nr1: int
    nr2: int
    nx: int
    nz: int
    ny: int
    nb: int

    @classmethod
    def scaled(cls, f: float) -> 'Counts':
        r = lambda base, low=2: max(low, int(round(base * f)))  # noqa: E731
        return cls(n1=r(3), nr1=r(3), nr2=r(6), nx=r(6), nz=r(6), ny=r(4, 4), nb=r(5, 3))

    @property
    def planform(self) -> int:
        n1 = self.n1
        disk = 2 * n1 * n1 + 4 * n1 * self.nr1
        return disk + 4 * n1 * self.nr2 + 2 * self.nx * n1 + 2 * n1 * self.nz + 2 * self.nx * self.nz

    @property
    def disk(self) -> int:
        return 2 * self.n1 * self.n1 + 4 * self.n1 * self.nr1

    @property
    def cells(self) -> int:
        return self.planform * self.ny + self.disk * self.nb

    @classmethod
    def factor_for(cls, counts: 'Counts') -> float:
        """The scale factor of :meth:`scaled` that gives ``counts`` (the search of
        :meth:`for_cells`: the first factor of the grid that gives them)."""
        for f in np.geomspace(0.3, 40, 600):
            if cls.scaled(float(f)) == counts:
                return float(f)
        raise CaseError(f'{counts} are not the counts of a scaled mesh')

    @classmethod
    def for_cells(cls, n: int) -> 'Counts':
        """The counts whose total is nearest ``n`` (cells grow about as f^3)."""
        if not (isinstance(n, int) and 500 <= n <= 5_000_000):
            raise CaseError(f'--cells must be an integer in 500..5000000, got {n!r}')
        best = None
        for f in np.geomspace(0.3, 40, 600):
            c = cls.scaled(float(f))
            if best is None or abs(c.cells - n) < abs(best.cells - n):
                best = c
        return best


# -- the blockMesh mesh ----------------------------------------------------------------------

def _planform(spec) -> dict[str, tuple[float, float]]:
    """Named points (x, z) of the planform (m)."""
    r = spec.orifice_diameter / 2
    a, b = INNER_HALF_SIDE * r, RING_HALF_SIDE * r
    X, Z = spec.half_width, spec.half_length
    if b >= min(X, Z):
        raise CaseError(f'the orifice (d = {spec.orifice_diameter} m) is too large for the segment')
    c = math.cos(math.pi / 4)
    return {'P0': (-a, 0), 'P1': (a, 0), 'P2': (a, a), 'P3': (-a, a),
            'C0': (-r, 0), 'C1': (r, 0), 'C2': (r * c, r * c), 'C3': (-r * c, r * c),
            'B0': (-b, 0), 'B1': (b, 0), 'B2': (b, b), 'B3': (-b, b),
            'E0': (-X, 0), 'E1': (X, 0), 'E2': (X, b), 'E3': (-X, b),
            'E4': (-X, Z), 'E5': (-b, Z), 'E6': (b, Z), 'E7': (X, Z)}


def _blocks(n: Counts) -> list[tuple[str, tuple[str, str, str, str], tuple[int, int], tuple[float, float], bool]]:
    """(name, planform quad q0..q3, cells along q0->q1 and q0->q3, their gradings,
    in the bore too).  q0->q1 runs along +z, q0->q3 along +x (checked in
    :func:`block_mesh_dict`): with y up, each block is right-handed."""
    gr, go = GRADING_RING, GRADING_OUTER
    return [
        ('square', ('P0', 'P3', 'P2', 'P1'), (n.n1, 2 * n.n1), (1, 1), True),
        ('diskLeft', ('C0', 'C3', 'P3', 'P0'), (n.n1, n.nr1), (1, 1), True),
        ('diskTop', ('P3', 'C3', 'C2', 'P2'), (n.nr1, 2 * n.n1), (1, 1), True),
        ('diskRight', ('P1', 'P2', 'C2', 'C1'), (n.n1, n.nr1), (1, 1), True),
        ('ringLeft', ('B0', 'B3', 'C3', 'C0'), (n.n1, n.nr2), (1, 1 / gr), False),
        ('ringTop', ('C3', 'B3', 'B2', 'C2'), (n.nr2, 2 * n.n1), (gr, 1), False),
        ('ringRight', ('C1', 'C2', 'B2', 'B1'), (n.n1, n.nr2), (1, gr), False),
        ('left', ('E0', 'E3', 'B3', 'B0'), (n.n1, n.nx), (1, 1 / go), False),
        ('right', ('B1', 'B2', 'E2', 'E1'), (n.n1, n.nx), (1, go), False),
        ('top', ('B3', 'E5', 'E6', 'B2'), (n.nz, 2 * n.n1), (go, 1), False),
        ('topLeft', ('E3', 'E4', 'E5', 'B3'), (n.nz, n.nx), (go, 1 / go), False),
        ('topRight', ('B2', 'E6', 'E7', 'E2'), (n.nz, n.nx), (go, go), False),
    ]


ARCS = (('C0', 'C3', 157.5), ('C3', 'C2', 90.0), ('C2', 'C1', 22.5))


def block_mesh_dict(spec) -> str:
    """system/blockMeshDict: vertices, blocks, arc edges and the seven patches."""
    pts = _planform(spec)
    h, top = spec.film_thickness, spec.film_thickness + spec.bore_length
    levels = (0.0, h, top)
    blocks = _blocks(spec.counts)
    bore_names = sorted({p for _, q, _, _, bore in blocks if bore for p in q})
    vid: dict[tuple[str, int], int] = {}
    verts = []
    for lev in range(3):
        for name, (x, z) in pts.items():
            if lev == 2 and name not in bore_names:
                continue
            vid[(name, lev)] = len(verts)
            verts.append((x, levels[lev], z))
    lines = ['convertToMeters 1;', '', 'vertices', '(']
    lines += [f'    ({x:.9e} {y:.9e} {z:.9e})' for x, y, z in verts]
    lines += [');', '', 'blocks', '(']
    film_grading = f'((0.5 0.5 {GRADING_FILM}) (0.5 0.5 {1 / GRADING_FILM:.9g}))'
    for name, q, (c1, c2), (g1, g2), bore in blocks:
        (x0, z0), (x1, z1), (x3, z3) = pts[q[0]], pts[q[1]], pts[q[3]]
        # q0->q1 along +z, q0->q3 along +x: (d1 x d2) . e_y = d1z d2x - d1x d2z > 0
        if (z1 - z0) * (x3 - x0) - (x1 - x0) * (z3 - z0) <= 0:
            raise AssertionError(f'block {name} is not right-handed')
        for lo, hi, n3, g3 in ((0, 1, spec.counts.ny, film_grading), (1, 2, spec.counts.nb, GRADING_BORE)):
            if lo == 1 and not bore:
                continue
            ids = [vid[(p, lo)] for p in q] + [vid[(p, hi)] for p in q]
            lines.append(f'    hex ({" ".join(map(str, ids))}) {name}{"Bore" if lo else ""} ({c1} {c2} {n3}) '
                         f'simpleGrading ({g1:.9g} {g2:.9g} {g3})')
    lines += [');', '', 'edges', '(']
    r = spec.orifice_diameter / 2
    for lev in range(3):
        for p0, p1, deg in ARCS:
            phi = math.radians(deg)
            lines.append(f'    arc {vid[(p0, lev)]} {vid[(p1, lev)]} '
                         f'({r * math.cos(phi):.9e} {levels[lev]:.9e} {r * math.sin(phi):.9e})')
    lines += [');', '', 'boundary', '(']
    for name, typ, faces, extra in _patches(spec, blocks, vid):
        lines += [f'    {name}', '    {', f'        type {typ};']
        lines += [f'        {k} {v};' for k, v in extra.items()]
        lines += ['        faces', '        (']
        lines += [f'            ({" ".join(map(str, f))})' for f in faces]
        lines += ['        );', '    }']
    lines += [');', '', 'mergePatchPairs', '(', ');']
    return dictionary('blockMeshDict', 'system', '\n'.join(lines) + '\n')


def _patches(spec, blocks, vid):
    """(name, type, faces as vertex quads, extra entries) of the seven patches."""
    pts = _planform(spec)
    X, Z = spec.half_width, spec.half_length
    side = {'inlet': [], 'outlet': [], 'symmetryPlane': [], 'cyc1': [], 'cyc2': [],
            'fixedWall': [], 'movingWall': []}
    arcs = {frozenset(a[:2]) for a in ARCS}
    for _, q, _, _, bore in blocks:
        side['movingWall'].append([vid[(p, 0)] for p in q])
        if bore:
            side['inlet'].append([vid[(p, 2)] for p in q])
        else:
            side['fixedWall'].append([vid[(p, 1)] for p in q])
        for i in range(4):
            p0, p1 = q[i], q[(i + 1) % 4]
            (x0, z0), (x1, z1) = pts[p0], pts[p1]
            spans = [(0, 1)] + ([(1, 2)] if bore else [])
            if z0 == 0 and z1 == 0:
                name = 'symmetryPlane'
            elif math.isclose(z0, Z) and math.isclose(z1, Z):
                name = 'outlet'
            elif math.isclose(x0, -X) and math.isclose(x1, -X):
                name = 'cyc1'
            elif math.isclose(x0, X) and math.isclose(x1, X):
                name = 'cyc2'
            elif frozenset((p0, p1)) in arcs and bore:
                name, spans = 'fixedWall', [(1, 2)]          # the bore's wall
            else:
                continue
            for lo, hi in spans:
                side[name].append([vid[(p0, lo)], vid[(p1, lo)], vid[(p1, hi)], vid[(p0, hi)]])
    sep = f'({2 * X:.9e} 0 0)'
    extra = {'cyc1': {'neighbourPatch': 'cyc2', 'transform': 'translational', 'separationVector': sep},
             'cyc2': {'neighbourPatch': 'cyc1', 'transform': 'translational',
                      'separationVector': f'({-2 * X:.9e} 0 0)'}}
    types = {'inlet': 'patch', 'outlet': 'patch', 'symmetryPlane': 'symmetryPlane', 'cyc1': 'cyclic',
             'cyc2': 'cyclic', 'fixedWall': 'wall', 'movingWall': 'wall'}
    return [(k, types[k], v, extra.get(k, {})) for k, v in side.items()]
