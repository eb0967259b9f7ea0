"""The isolated nucleus against rigid tools: the bodies of the assays (indentation,
aspiration, transit), with no actin.

The nucleus (its shell and interior, :mod:`nucdeform.model.nucleus`) is meshed with its
meridian refined at both poles (``mesh.pole_size_um``), where the tools touch it, and
touches each tool (:mod:`nucdeform.mechanics.tools`) through a frictionless contact of
its outer surface (the slave) against the tool's analytic surface (the master):
``contact.formulation`` chooses node-to-segment or the mortar, as in the engulfment.
Every contact is augmented together at the end of each solve, so that no point of the
nucleus penetrates any tool by more than ``contact.penetration_tolerance_nm``.

Only u_r = 0 on the axis is prescribed. A nucleus between a substrate and an indenter is
held axially by nothing but the two contacts: the penalty's ramp gives a node at zero gap
a stiffness (eps/2 per unit area), so that even at first touch the rigid translation is
determined, and an approach of the tools is shared by both contacts as it should be.

Forces are the tools' reactions: the axial force the nucleus exerts on a tool is the sum
of the contact's gradient over the nucleus's axial dofs (the tool's own virtual work), so
action equals reaction by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..mechanics.contact import AugmentedLagrangianContact, SegmentContact, contact_augmentations
from ..mechanics.interior import IncompressibleFluid, bonded_core
from ..mechanics.linear import SaddleSolver
from ..mechanics.problem import Assembly, LinearConstraint, Problem
from ..mechanics.tools import RigidPlane, RigidSphere
from .analysis import shell_shape
from .nucleus import NucleusBodies, nucleus_bodies
from .parameters import Parameters

__all__ = ["AssayModel", "build_assay", "build_indentation", "TOOL_REACH_RADII", "centre_touching_fillet_z_um",
           "contact_radius_um"]  # fmt: skip


@dataclass
class AssayModel:
    """The nucleus, the rigid tools it touches (by name) and their contacts, and what
    every solve shares: the assembly, the prescribed dofs, the core's bonds, the
    augmentations and the linear solver."""

    parameters: Parameters
    bodies: NucleusBodies
    tools: dict
    contacts: dict
    assembly: Assembly
    fixed_dofs: np.ndarray
    bonds: list[LinearConstraint]
    augmentations: list
    tool_poles: dict = field(default_factory=dict)  # the pole each tool touches, "top" or "bottom"
    loads: list = field(default_factory=list)  # loads on the shell beside the contacts (the suction)
    linear: SaddleSolver = field(repr=False, default=None)

    def __post_init__(self) -> None:
        if self.linear is None:
            self.linear = SaddleSolver(self.parameters.solver.linear_solver)

    @property
    def nucleus(self):
        """The shell's body."""
        return self.bodies.shell

    def problem(self, set_load: Callable[[float], None], constraints=()) -> Problem:
        """The problem of one solve: the tools moved by ``set_load(t)``, optional linear
        ``constraints`` (a hold) beside the core's bonds."""
        fixed = self.fixed_dofs
        zeros = np.zeros(len(fixed))
        # exact multipliers step whole (measured with the mortar contact: the indentation
        # curve in 849 Newton iterations against 1020 with the damped steps, which stall as
        # the contact at the refined pole grows node by node; the aspiration curve to the
        # same draw-in, where the damped steps stop short of it)
        return Problem(self.assembly, fixed, lambda t: zeros, set_load, list(constraints) + self.bonds,
                       self.augmentations, contact_steps="whole")  # fmt: skip

    def nucleus_state(self, x: np.ndarray) -> np.ndarray:
        return x[self.assembly.slice(self.nucleus)]

    def stored_energy(self, x: np.ndarray) -> float:
        """The elastic energy of the shell and its core plus the fluid interior's (fJ)."""
        fluid = self.bodies.fluid
        stored = 0.0 if fluid is None else fluid.energy(*self.assembly.term_states(fluid, x))
        return float(sum(self.assembly.body_energies(x)) + stored)

    def tool_force_nN(self, name: str, x: np.ndarray) -> float:
        """The axial force (nN, +z) the nucleus exerts on the tool ``name``: the tool's reaction."""
        contact = self.contacts[name]
        (gradient,) = contact.gradient(*self.assembly.term_states(contact, x))
        return float(gradient[0::2].sum())

    def contact_radius_um(self, name: str, x: np.ndarray) -> float:
        """The radius of the nucleus's contact with the tool ``name`` (:func:`contact_radius_um`)."""
        contact = self.contacts[name]
        u = self.nucleus_state(x)
        radius = self.nucleus.deformed_points_rz(u)[contact.slave_nodes, 0]
        return contact_radius_um(radius, contact.pressure_kPa(u), self.tool_poles[name])

    def shape(self, x: np.ndarray) -> dict[str, float]:
        """The nucleus's semiaxes and c/a (:func:`~nucdeform.model.analysis.shell_shape`)."""
        return shell_shape(self.nucleus, self.nucleus_state(x))


def centre_touching_fillet_z_um(radius_um: float, bore_radius_um: float, fillet_radius_um: float) -> float:
    """The centre's height of a sphere of ``radius_um`` on the axis resting on a bore's
    rounded mouth: the fillet's circle centred at (R_b + rho, rho) with radius rho, the
    mouth plane at z = 0 (the pipette's lip, the channel's entrance)."""
    rho = fillet_radius_um
    return rho - math.sqrt((radius_um + rho) ** 2 - (bore_radius_um + rho) ** 2)


def contact_radius_um(radius_um: np.ndarray, pressure_kPa: np.ndarray, pole: str) -> float:
    """The outer radius of the contact from the pressures at the nucleus's outer nodes (in
    chain order, from the +z pole) on the ``pole``'s half of the chain ("top": from the
    first node, "bottom": from the last): the largest r that carries pressure. A shell
    whose cap dimples under the tool touches it in a ring; its outer edge is the radius.

    Between the outermost loaded node and the next the edge is placed where p^2,
    extrapolated linearly in r^2 from the two outermost loaded nodes, reaches zero
    (Hertz's pressure, p^2 ~ a^2 - r^2, is exactly linear there), within that element:
    the contact radius is then resolved below the node spacing. 0 where nothing on that
    half carries pressure."""
    r, p = np.asarray(radius_um, float), np.asarray(pressure_kPa, float)
    half = len(r) // 2 + 1
    r, p = (r[:half], p[:half]) if pole == "top" else (r[::-1][:half], p[::-1][:half])
    loaded = np.flatnonzero(p > 0)
    if len(loaded) == 0:
        return 0.0
    k = int(loaded[-1])
    if k == 0 or k == half - 1 or p[k - 1] <= 0:
        return float(r[k])
    slope = (p[k - 1] ** 2 - p[k] ** 2) / (r[k] ** 2 - r[k - 1] ** 2)
    if slope <= 0:
        return float(r[k])
    return float(np.clip(np.sqrt(r[k] ** 2 + p[k] ** 2 / slope), r[k], r[k + 1]))


def build_assay(
    parameters: Parameters,
    tools: dict,
    poles: dict,
    centre_z_um: float,
    fine_arcs_um: tuple[float, float] = (0.0, 0.0),
    terms: tuple = (),
) -> AssayModel:
    """The nucleus of ``parameters`` centred on the axis at ``centre_z_um`` (refined at its
    poles by ``mesh.pole_size_um``, within ``fine_arcs_um`` of them), in contact with each
    rigid tool of ``tools`` (name -> tool); ``poles`` says which pole each tool touches
    (for its contact radius); ``terms``: loads on the nucleus's shell beside the contacts."""
    bodies = nucleus_bodies(parameters, centre_z_um, parameters.mesh.pole_size_um, fine_arcs_um)
    shell, core, fluid = bodies.shell, bodies.core, bodies.fluid
    settings = parameters.contact
    contacts = {}
    common = (settings.penalty_kPa_per_um, settings.smoothing_um, 1.0, parameters.solver.state_cache)
    for name, tool in tools.items():
        if settings.formulation == "segment_to_segment":
            contacts[name] = SegmentContact(
                shell, "outer", tool, *common, settings.points_per_edge, settings.multipliers
            )
        else:
            contacts[name] = AugmentedLagrangianContact(shell, "outer", tool, *common)
    loads = [term(shell) for term in terms]
    every_term = list(contacts.values()) + ([fluid] if fluid is not None else []) + loads
    assembly = Assembly([shell] + ([core] if core is not None else []), every_term)
    fixed = [shell.mesh.dofs("axis", "r")]
    if core is not None:
        fixed.append(assembly.slice(core).start + core.mesh.dofs("axis", "r"))
    fixed_dofs = np.unique(np.concatenate(fixed))
    bonds = [] if core is None else bonded_core(assembly, shell, core, fixed_dofs)
    augmentations = contact_augmentations(contacts.values(), assembly, settings)
    if isinstance(fluid, IncompressibleFluid):
        augmentations.append(fluid.augmentation(assembly, settings.max_augmentations))
    return AssayModel(parameters, bodies, dict(tools), contacts, assembly, fixed_dofs, bonds, augmentations,
                      tool_poles=dict(poles), loads=loads)  # fmt: skip


# the substrate and a flat indenter reach this many nuclear radii from the axis: wider than
# any nucleus pressed flat to the depths allowed (indenter.max_depth_um <= R_o)
TOOL_REACH_RADII = 4.0


def build_indentation(parameters: Parameters) -> tuple[AssayModel, Callable[[float], None]]:
    """The nucleus between the substrate and the indenter, and ``place(depth)``, which moves
    the indenter to that depth (um) from first touch."""
    radius = parameters.nucleus.outer_radius_um
    indenter = parameters.indenter
    reach = TOOL_REACH_RADII * radius
    substrate = RigidPlane(0.0, reach, "above")
    top = 2.0 * radius
    if indenter.shape == "sphere":
        tool = RigidSphere(indenter.radius_um, top + indenter.radius_um, "outside")

        def place(depth: float) -> None:
            tool.move_to(top + indenter.radius_um - depth)
    else:
        tool = RigidPlane(top, reach, "below")

        def place(depth: float) -> None:
            tool.move_to(top - depth)

    tools = {"indenter": tool, "substrate": substrate}
    model = build_assay(parameters, tools, {"indenter": "top", "substrate": "bottom"}, radius)
    return model, place
