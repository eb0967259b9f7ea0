"""Structured bi-quadratic meshes of the two bodies in the r-z half plane.

Coordinates
-----------
Users see points as (r, z): ``BodyMesh.points_rz[:, 0]`` is the radius,
``[:, 1]`` the axial coordinate. FElupe's axisymmetric field takes the
*second* coordinate as the radius (its component 0 is axial, component 1
radial), so the mesh handed to FElupe has the columns swapped:
``BodyMesh.felupe_points = points_rz[:, ::-1]`` = (z, r). Displacement
vectors inside the solver are in FElupe order, node by node (u_z, u_r); use
:func:`BodyMesh.to_rz` to read them as (u_r, u_z).

Elements are 9-node Lagrange quadrilaterals in VTK node order (corners
counter-clockwise, then edge midpoints, then the centre), oriented so that
their Jacobian is positive in FElupe's (z, r) coordinates.

Named boundaries are ordered chains of 3-node edges (start, middle, end):

- nucleus: ``outer``, ``inner``, ``axis`` (both polar cuts, r = 0);
- core (a solid interior): ``outer`` (the shell's inner nodes), ``axis``
  (its nodes on r = 0, as degenerate "edges" (n, n, n): a node set, not a chain);
- tube: ``inner`` (r = R_i), ``outer``, ``base`` (z = L, on the bead),
  ``free_edge`` (z = 0), and ``lumen``, the free edge from the outer corner
  inwards followed by the inner surface (the contact surface of a path).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = [
    "BodyMesh",
    "Boundary",
    "EdgeQuadrature",
    "arc_elements",
    "meridian_angles",
    "shell_mesh",
    "core_mesh",
    "core_nodes",
    "tube_mesh",
    "graded_coordinates",
    "node_dofs",
    "FINE_ZONE_RADII",
    "fine_zone_half_length_um",
]


class Nucleus(Protocol):
    """The shell's radii (um); :class:`nucdeform.model.parameters.Nucleus` is one."""

    inner_radius_um: float
    outer_radius_um: float


class Actin(Protocol):
    """The tube's shape (um); :class:`nucdeform.model.parameters.Actin` is one."""

    inner_radius_um: float
    thickness_um: float
    length_um: float
    free_edge_radius_um: float


class MeshSettings(Protocol):
    """The resolution; :class:`nucdeform.model.parameters.MeshSettings` is one."""

    size_um: float
    nucleus_wall_elements: int
    actin_wall_elements: int
    actin_grading: float


@dataclass(frozen=True)
class Boundary:
    """An ordered chain of quadratic edges.

    ``edges[k] = (start, middle, end)`` node indices; ``nodes`` are the distinct
    nodes in chain order.
    """

    name: str
    edges: np.ndarray

    @property
    def nodes(self) -> np.ndarray:
        chain = self.edges.ravel()
        _, first = np.unique(chain, return_index=True)
        return chain[np.sort(first)]


@dataclass(frozen=True)
class BodyMesh:
    """Nodes (r, z) in um, 9-node cells, and named boundaries."""

    name: str
    points_rz: np.ndarray
    cells: np.ndarray
    boundaries: dict[str, Boundary] = field(default_factory=dict)

    @property
    def npoints(self) -> int:
        return len(self.points_rz)

    @property
    def felupe_points(self) -> np.ndarray:
        """Points in FElupe's axisymmetric order (z, r)."""
        return np.ascontiguousarray(self.points_rz[:, ::-1])

    @staticmethod
    def to_rz(values_felupe: np.ndarray) -> np.ndarray:
        """(npoints, 2) values in FElupe order (z, r) -> (r, z)."""
        return np.asarray(values_felupe).reshape(-1, 2)[:, ::-1]

    def boundary_nodes(self, name: str) -> np.ndarray:
        return self.boundaries[name].nodes

    def dofs(self, boundary: str, component: str) -> np.ndarray:
        """The ``component`` ("r" or "z") dofs of a boundary's nodes (:func:`node_dofs`)."""
        return node_dofs(self.boundary_nodes(boundary), component)


def node_dofs(nodes: np.ndarray, component: str) -> np.ndarray:
    """The dofs of ``nodes`` for one displacement component, in FElupe's order (node n:
    2n is u_z, 2n + 1 is u_r, the axisymmetric (z, r) order), so that no module spells
    the arithmetic.

    Examples
    --------
    >>> node_dofs(np.array([0, 3]), "r").tolist(), node_dofs(np.array([0, 3]), "z").tolist()
    ([1, 7], [0, 6])
    """
    offsets = {"z": 0, "r": 1}
    if component not in offsets:
        raise ValueError(f"component {component!r}: 'r' or 'z'")
    return 2 * np.asarray(nodes) + offsets[component]


# the zone of fine tube elements reaches this many of the nucleus's radii either side of
# its centre: the elongated nucleus's poles stay inside it up to c/a ~ 2.6 at a = 0.6 R_n
FINE_ZONE_RADII = 1.6


def fine_zone_half_length_um(nucleus: Nucleus) -> float:
    """Half the length of the tube's fine zone around the nucleus's centre (um)."""
    return FINE_ZONE_RADII * nucleus.outer_radius_um


# --------------------------------------------------------------------------- helpers
_GAUSS_XI = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_GAUSS_W = np.array([5.0, 8.0, 5.0]) / 9.0


def quadratic_edge_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A quadratic edge's shape functions N and dN/dxi (3 nodes x points) at ``xi`` in
    [-1, 1], the nodes in the edge's order (end, middle, end)."""
    xi = np.asarray(xi, dtype=float)
    return np.stack([xi * (xi - 1) / 2, 1 - xi**2, xi * (xi + 1) / 2]), np.stack([xi - 0.5, -2 * xi, xi + 0.5])


class EdgeQuadrature:
    """Quadratic edge shape functions at 3 Gauss points (exact for the polynomials of
    degree <= 5 the edge integrals of loads and contact produce): N (3 nodes x 3 points), dN/dxi."""

    xi = _GAUSS_XI
    weights = _GAUSS_W
    N, dN = quadratic_edge_functions(_GAUSS_XI)


def graded_coordinates(
    start: float, stop: float, fine_start: float, fine_stop: float, size: float, grading: float
) -> np.ndarray:
    """Element edge coordinates on [start, stop]: uniform ``size`` on the fine
    zone, growing geometrically by ``grading`` per element outside it."""
    fine_start, fine_stop = max(start, fine_start), min(stop, fine_stop)
    n_fine = max(1, math.ceil((fine_stop - fine_start) / size - 1e-9))
    fine = np.linspace(fine_start, fine_stop, n_fine + 1)
    h = (fine_stop - fine_start) / n_fine

    def outward(length: float) -> np.ndarray:
        # offsets of element edges with lengths h g, h g^2, ... filling `length`
        if length <= 1e-12:
            return np.zeros(0)
        sizes: list[float] = []
        current = h
        while sum(sizes) + current * grading < length - 1e-12:
            current *= grading
            sizes.append(current)
        rest = length - sum(sizes)
        if sizes and rest < 0.5 * sizes[-1]:
            sizes[-1] += rest
        else:
            sizes.append(rest)
        return np.cumsum(sizes)

    below = fine_start - outward(fine_start - start)[::-1]
    above = fine_stop + outward(stop - fine_stop)
    return np.unique(np.concatenate([below, fine, above]).round(12))


def _quadratic_nodes(edges: np.ndarray) -> np.ndarray:
    """Element edge coordinates -> node coordinates with midpoints."""
    mid = 0.5 * (edges[:-1] + edges[1:])
    out = np.empty(2 * len(edges) - 1)
    out[0::2], out[1::2] = edges, mid
    return out


def _structured_quad9(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Cells of an (2nx+1) x (2ny+1) node grid, node id = i * (2ny+1) + j.

    Returns cells (nx*ny, 9) and the grid of node ids (2nx+1, 2ny+1).
    """
    ids = np.arange((2 * nx + 1) * (2 * ny + 1)).reshape(2 * nx + 1, 2 * ny + 1)
    cells = []
    for a in range(nx):
        for b in range(ny):
            i, j = 2 * a, 2 * b
            cells.append(
                [
                    ids[i, j],
                    ids[i + 2, j],
                    ids[i + 2, j + 2],
                    ids[i, j + 2],
                    ids[i + 1, j],
                    ids[i + 2, j + 1],
                    ids[i + 1, j + 2],
                    ids[i, j + 1],
                    ids[i + 1, j + 1],
                ]
            )
    return np.array(cells, dtype=np.int64), ids


def _orient(cells: np.ndarray, points_felupe: np.ndarray) -> np.ndarray:
    """Flip cells whose Jacobian is negative in FElupe's (z, r) coordinates."""
    x = points_felupe[cells[:, :4]]
    # signed area of the corner quadrilateral (shoelace)
    area = 0.5 * np.sum(
        x[:, :, 0] * np.roll(x[:, :, 1], -1, axis=1) - np.roll(x[:, :, 0], -1, axis=1) * x[:, :, 1], axis=1
    )
    flip = area < 0
    flipped = cells.copy()
    # reverse the orientation: swap corners 1<->3 and edge midpoints 4<->7, 5<->6
    flipped[flip] = cells[flip][:, [0, 3, 2, 1, 7, 6, 5, 4, 8]]
    return flipped


def _chain(ids_line: np.ndarray) -> np.ndarray:
    """Node ids along a grid line (odd length) -> (n, 3) quadratic edges."""
    n = (len(ids_line) - 1) // 2
    return np.stack([ids_line[0 : 2 * n : 2], ids_line[1 : 2 * n : 2], ids_line[2::2]], axis=1)


# --------------------------------------------------------------------------- bodies
def meridian_angles(
    nucleus: Nucleus,
    settings: MeshSettings,
    pole_size_um: float | None = None,
    fine_arcs_um: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """The polar angles (rad, from the +z pole) of the 2 n + 1 nodes along the shell's
    meridian, every element's middle node half way between its ends.

    Without ``pole_size_um``: ``ceil(pi R_o / size_um)`` equal elements (at least 8).
    With it (the assays, where a rigid tool touches the nucleus): the elements are
    ``pole_size_um`` long on the outer surface within ``fine_arcs_um`` (arc lengths from
    the +z and the -z pole; 0: the pole's element only), then grow by ``POLE_GRADING``
    per element up to ``size_um``, the rest of the meridian divided equally, so that a
    contact of a few fine elements is resolved."""
    radius = nucleus.outer_radius_um
    half_turn = math.pi * radius
    if pole_size_um is None or pole_size_um >= settings.size_um:
        n = max(8, math.ceil(half_turn / settings.size_um))
        lengths = np.full(n, half_turn / n)
    else:
        ramps = []
        for fine in fine_arcs_um:
            ramp = [pole_size_um] * max(1, math.ceil(min(fine, 0.45 * half_turn) / pole_size_um - 1e-9))
            while ramp[-1] * POLE_GRADING < settings.size_um and sum(ramp) + ramp[-1] * POLE_GRADING < 0.45 * half_turn:
                ramp.append(ramp[-1] * POLE_GRADING)
            ramps.append(ramp)
        middle = half_turn - sum(ramps[0]) - sum(ramps[1])
        n_middle = max(1, math.ceil(middle / settings.size_um - 1e-9))
        lengths = np.concatenate([ramps[0], np.full(n_middle, middle / n_middle), ramps[1][::-1]])
    ends = np.concatenate([[0.0], np.cumsum(lengths)]) / radius
    ends[-1] = math.pi
    angles = np.empty(2 * len(lengths) + 1)
    angles[0::2] = ends
    angles[1::2] = 0.5 * (ends[:-1] + ends[1:])
    return angles


# the growth of the elements' length from a refined pole towards the equator (per element):
# gentle enough that neighbouring elements differ by a fifth
POLE_GRADING = 1.2


def arc_elements(nucleus: Nucleus, settings: MeshSettings, pole_size_um: float | None = None,
                 fine_arcs_um: tuple[float, float] = (0.0, 0.0)) -> int:  # fmt: skip
    """Elements along the shell's meridian, pole to pole (:func:`meridian_angles`)."""
    return (len(meridian_angles(nucleus, settings, pole_size_um, fine_arcs_um)) - 1) // 2


def _arc_points(radius: float, angles: np.ndarray, start: int, stop: int, centre_z_um: float) -> np.ndarray:
    """The nodes ``start..stop`` (of the meridian's ``angles``, from the +z pole) on a
    meridian of the given radius, (r, z); r is exactly 0 at the poles. Shell and core
    compute their shared nodes with this one function, so they coincide to the last bit."""
    theta = angles[start : stop + 1]
    r = radius * np.sin(theta)
    index = np.arange(start, stop + 1)
    r[(index == 0) | (index == len(angles) - 1)] = 0.0
    return np.stack([r, centre_z_um + radius * np.cos(theta)], axis=1)


def shell_mesh(
    nucleus: Nucleus,
    settings: MeshSettings,
    centre_z_um: float = 0.0,
    pole_size_um: float | None = None,
    fine_arcs_um: tuple[float, float] = (0.0, 0.0),
) -> BodyMesh:
    """The nuclear shell as a half annulus in the r-z plane.

    Polar angle theta in [0, pi] from the +z pole; the poles lie on the axis
    (r = 0). The elements along the arc as :func:`meridian_angles` places them
    (``pole_size_um``, ``fine_arcs_um``: refined at the poles), ``nucleus_wall_elements``
    through the wall.
    """
    angles = meridian_angles(nucleus, settings, pole_size_um, fine_arcs_um)
    n_arc = (len(angles) - 1) // 2
    n_wall = settings.nucleus_wall_elements
    radii = np.linspace(nucleus.inner_radius_um, nucleus.outer_radius_um, 2 * n_wall + 1)
    points = np.concatenate([_arc_points(radius, angles, 0, 2 * n_arc, centre_z_um) for radius in radii])
    cells, ids = _structured_quad9(n_wall, n_arc)
    cells = _orient(cells, points[:, ::-1])
    boundaries = {
        "outer": Boundary("outer", _chain(ids[-1, :])),
        "inner": Boundary("inner", _chain(ids[0, :])),
        "axis": Boundary("axis", np.concatenate([_chain(ids[:, 0]), _chain(ids[:, -1])])),
    }
    return BodyMesh("nucleus", points, cells, boundaries)


# the core's central block spans this fraction of its radius (the rest is three blocks
# between it and the meridian): near the middle, so that no element is much smaller
# or more distorted than the others
CORE_BLOCK_FRACTION = 0.5


def _core_divisions(nucleus: Nucleus, settings: MeshSettings, pole_size_um: float | None = None,
                    fine_arcs_um: tuple[float, float] = (0.0, 0.0)):  # fmt: skip
    """The core's divisions: the meridian's angles, the elements of each cap and of the
    band along it, and the block's radial coordinates zeta (0 at the rectangle, 1 at the
    meridian; refined towards the meridian where the poles are)."""
    angles = meridian_angles(nucleus, settings, pole_size_um, fine_arcs_um)
    n_arc = (len(angles) - 1) // 2
    n_cap = max(1, round(n_arc / 4))
    arc_size = math.pi * nucleus.inner_radius_um / n_arc
    depth = (1 - CORE_BLOCK_FRACTION) * nucleus.inner_radius_um
    if pole_size_um is None:
        n_radial = max(1, math.ceil(depth / arc_size - 1e-9))
        zeta = np.linspace(0.0, 1.0, 2 * n_radial + 1)
    else:
        # under a pole the stress of a small contact reaches a contact radius deep: the
        # core's elements next to the shell as thick as the shell's, growing inwards
        size = max(arc_size, settings.size_um)
        ramp = [(nucleus.outer_radius_um - nucleus.inner_radius_um) / settings.nucleus_wall_elements]
        while ramp[-1] * POLE_GRADING < size and sum(ramp) + ramp[-1] * POLE_GRADING < depth:
            ramp.append(ramp[-1] * POLE_GRADING)
        rest = depth - sum(ramp)
        n_rest = max(1, math.ceil(rest / size - 1e-9))
        lengths = np.concatenate([np.full(n_rest, rest / n_rest), ramp[::-1]]) / depth
        ends = np.concatenate([[0.0], np.cumsum(lengths)])
        ends[-1] = 1.0
        zeta = np.empty(2 * len(lengths) + 1)
        zeta[0::2], zeta[1::2] = ends, 0.5 * (ends[:-1] + ends[1:])
    return angles, n_cap, n_arc - 2 * n_cap, zeta


def core_nodes(nucleus: Nucleus, settings: MeshSettings, pole_size_um: float | None = None,
               fine_arcs_um: tuple[float, float] = (0.0, 0.0)) -> int:  # fmt: skip
    """The number of nodes :func:`core_mesh` makes, without meshing: the four blocks'
    grids less the nodes they share (inclusion-exclusion over their common sides)."""
    _, n_cap, n_band, zeta = _core_divisions(nucleus, settings, pole_size_um, fine_arcs_um)
    radial, cap, band = len(zeta), 2 * n_cap + 1, 2 * n_band + 1
    blocks = 2 * radial * cap + radial * band + cap * band
    return blocks - (2 * radial + 2 * cap + band) + 2


def core_mesh(
    nucleus: Nucleus,
    settings: MeshSettings,
    centre_z_um: float = 0.0,
    pole_size_um: float | None = None,
    fine_arcs_um: tuple[float, float] = (0.0, 0.0),
) -> BodyMesh:
    """A solid core filling the shell's cavity: the half disc r <= R_i, meshed to the
    axis without degenerate elements.

    A rectangle on the axis (its corners at ``CORE_BLOCK_FRACTION`` R_i, at the polar
    angles where the caps end) and three blocks between it and the meridian: the
    two polar caps (a quarter of the meridian's elements each) and the equatorial
    band. Each block's nodes blend from the rectangle's side to the meridian. The
    meridian carries the shell's inner nodes (same count, same places, chain ``outer``
    from the +z pole), so the core can be bonded node by node; ``axis`` holds the
    nodes on r = 0. ``pole_size_um``: the shell's meridian refined at the poles
    (:func:`meridian_angles`), and the core's elements next to it as thick as the
    shell's.
    """
    if fine_arcs_um[0] != fine_arcs_um[1]:
        raise ValueError(f"a core's blocks are symmetric about the equator: fine arcs {fine_arcs_um} must be equal")
    angles, n_cap, n_band, zeta_nodes = _core_divisions(nucleus, settings, pole_size_um, fine_arcs_um)
    n_arc = n_cap * 2 + n_band
    radius = nucleus.inner_radius_um
    corner_angle = float(angles[2 * n_cap])
    width = CORE_BLOCK_FRACTION * radius * math.sin(corner_angle)
    height = CORE_BLOCK_FRACTION * radius * math.cos(corner_angle)
    zeta = zeta_nodes[:, None, None]

    def line(start, stop, n):
        s = np.linspace(0.0, 1.0, 2 * n + 1)[:, None]
        return (1 - s) * np.asarray(start, float) + s * np.asarray(stop, float) + [0.0, centre_z_um]

    def block(side: np.ndarray, arc: np.ndarray) -> np.ndarray:
        return (1 - zeta) * side[None] + zeta * arc[None]  # (radial nodes, nodes, 2)

    top = block(line((0, height), (width, height), n_cap), _arc_points(radius, angles, 0, 2 * n_cap, centre_z_um))
    band = block(
        line((width, height), (width, -height), n_band),
        _arc_points(radius, angles, 2 * n_cap, 2 * (n_cap + n_band), centre_z_um),
    )
    bottom = block(
        line((width, -height), (0, -height), n_cap),
        _arc_points(radius, angles, 2 * (n_cap + n_band), 2 * n_arc, centre_z_um),
    )
    rr, zz = np.meshgrid(np.linspace(0.0, width, 2 * n_cap + 1), np.linspace(height, -height, 2 * n_band + 1))
    rectangle = np.stack([rr.T, zz.T + centre_z_um], axis=-1)  # (2 n_cap + 1, 2 n_band + 1, 2)
    grids = [top, band, bottom, rectangle]
    points, cells, ids, offset = [], [], [], 0
    for grid in grids:
        block_cells, block_ids = _structured_quad9((grid.shape[0] - 1) // 2, (grid.shape[1] - 1) // 2)
        points.append(grid.reshape(-1, 2))
        cells.append(block_cells + offset)
        ids.append(block_ids + offset)
        offset += block_ids.size
    points = np.concatenate(points)
    # the blocks share their sides: one node per place (integer keys, so that -0.0 == 0.0)
    keys = np.rint(points * 1e9).astype(np.int64)
    _, first, merged = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    merged = merged.ravel()
    points = points[first]
    cells = _orient(merged[np.concatenate(cells)], points[:, ::-1])
    meridian = np.concatenate([merged[ids[0][-1, :]], merged[ids[1][-1, 1:]], merged[ids[2][-1, 1:]]])
    on_axis = np.flatnonzero(points[:, 0] == 0.0)
    boundaries = {
        "outer": Boundary("outer", _chain(meridian)),
        "axis": Boundary("axis", np.stack([on_axis, on_axis, on_axis], axis=1)),
    }
    return BodyMesh("core", points, cells, boundaries)


def _free_edge_curve(s: np.ndarray, inner: float, thickness: float, radius: float) -> np.ndarray:
    """The rounded free edge at wall coordinate s in [0, 1], uniform in arc length:
    a quarter circle of ``radius`` at each corner, flat (z = 0) between them."""
    quarter = 0.5 * np.pi * radius
    flat = thickness - 2 * radius
    arc = s * (2 * quarter + flat)
    phi = np.clip(arc / radius, 0.0, 0.5 * np.pi)  # inner fillet, centre (inner + radius, radius)
    inner_fillet = np.stack([inner + radius * (1 - np.cos(phi)), radius * (1 - np.sin(phi))], axis=-1)
    psi = np.clip((arc - quarter - flat) / radius, 0.0, 0.5 * np.pi)  # outer fillet
    outer_fillet = np.stack([inner + thickness - radius * (1 - np.sin(psi)), radius * (1 - np.cos(psi))], axis=-1)
    straight = np.stack([inner + radius + (arc - quarter), np.zeros_like(arc)], axis=-1)
    where = lambda mask: mask[..., None]
    return np.where(where(arc <= quarter), inner_fillet, np.where(where(arc >= quarter + flat), outer_fillet, straight))


def _round_free_edge(rr, zz, inner, thickness, radius, z_edges):
    """Map the rectangle's nodes below the first element edge at z >= 2 radius so that
    the free edge follows :func:`_free_edge_curve` (a linear blend towards that edge)."""
    z_blend = float(z_edges[np.searchsorted(z_edges, 2 * radius - 1e-12)])
    s = (rr - inner) / thickness
    edge = _free_edge_curve(s, inner, thickness, radius)
    eta = zz / z_blend
    below = zz < z_blend
    r_new = np.where(below, (1 - eta) * edge[..., 0] + eta * rr, rr)
    z_new = np.where(below, (1 - eta) * edge[..., 1] + eta * z_blend, zz)
    return r_new, z_new


def tube_mesh(
    actin: Actin,
    settings: MeshSettings,
    fine_zone_um: tuple[float, float] | None = None,
    inner_radius_um: float | None = None,
    thickness_um: float | None = None,
) -> BodyMesh:
    """The actin tube as a rectangle R_i <= r <= R_o, 0 <= z <= L, its free edge
    optionally rounded (``actin.free_edge_radius_um``).

    z = 0 is the free edge, z = L the base on the bead. Elements of size
    ``size_um`` along z inside ``fine_zone_um`` (default: the whole tube),
    growing by ``actin_grading`` outside it; ``actin_wall_elements`` through
    the wall. ``inner_radius_um`` and ``thickness_um`` override the actin's
    (used by growth paths, where the tube is meshed in a stress-free state
    that clears the nucleus).
    """
    inner = actin.inner_radius_um if inner_radius_um is None else inner_radius_um
    thickness = actin.thickness_um if thickness_um is None else thickness_um
    length = actin.length_um
    z0, z1 = fine_zone_um if fine_zone_um is not None else (0.0, length)
    z_edges = graded_coordinates(0.0, length, z0, z1, settings.size_um, settings.actin_grading)
    n_wall = settings.actin_wall_elements
    r_nodes = np.linspace(inner, inner + thickness, 2 * n_wall + 1)
    z_nodes = _quadratic_nodes(z_edges)
    rr, zz = np.meshgrid(r_nodes, z_nodes, indexing="ij")
    if actin.free_edge_radius_um > 0:
        rr, zz = _round_free_edge(rr, zz, inner, thickness, actin.free_edge_radius_um, z_edges)
    points = np.stack([rr.ravel(), zz.ravel()], axis=1)
    cells, ids = _structured_quad9(n_wall, len(z_edges) - 1)
    cells = _orient(cells, points[:, ::-1])
    boundaries = {
        "inner": Boundary("inner", _chain(ids[0, :])),
        "outer": Boundary("outer", _chain(ids[-1, :])),
        "free_edge": Boundary("free_edge", _chain(ids[:, 0])),
        "base": Boundary("base", _chain(ids[:, -1])),
        # the free edge from the outer corner to the inner one, then the inner surface:
        # what a nucleus leaving or entering the tube can touch
        "lumen": Boundary("lumen", np.concatenate([_chain(ids[::-1, 0]), _chain(ids[0, :])])),
    }
    return BodyMesh("actin", points, cells, boundaries)
