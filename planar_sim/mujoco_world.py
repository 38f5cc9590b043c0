"""The trial's world in MuJoCo: :class:`MujocoEngine` steps the planar MJCF model of a trial.

MuJoCo is the second engine beneath the one trial definition of
:mod:`planar_sim.trial` (``engine="mujoco"``; :mod:`planar_sim.engine`). It needs
the ``mujoco`` package (the ``mujoco`` extra) and imports it only when a MuJoCo
world is built (:func:`import_mujoco`). The model itself, its bodies, joints,
contacts, masses and inertias, is :func:`mjcf` (:mod:`planar_sim.mujoco_model`,
whose names are importable from here too).
"""

from __future__ import annotations

import logging
import math
from typing import Any

from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError

from .engine import BODY_NAMES, Engine, MujocoSettings
from .mujoco_model import clamped_sheet_mjcf as clamped_sheet_mjcf
from .mujoco_model import mjcf, object_moment
from .objects import ObjectSpec, sheet_chain
from .protocol import TrialProtocol
from .world import MM, NEWTON, NEWTON_METRE, start_palm_height

__all__ = ["mjcf", "MujocoEngine", "import_mujoco", "object_moment"]

_FIELDS = ("angle", "x", "y", "vx", "vy", "w")
_LOADS = ("fx", "fy", "torque")


_log = logging.getLogger("planar_sim.mujoco")


def _warning_to_log(message: str) -> None:
    _log.debug("MuJoCo: %s", message)


def import_mujoco() -> Any:
    """The ``mujoco`` module, or a :class:`CrawlergripError` saying how to install it.

    Unless the process already set one, it installs a MuJoCo warning handler that sends
    MuJoCo's warnings to the ``planar_sim.mujoco`` logger (debug level). MuJoCo's own handler
    prints them to stderr and appends them to ``MUJOCO_LOG.TXT`` in the working directory; a
    trial reads the same warnings from its data (:meth:`MujocoEngine.health`) and reports the
    run invalid, so nothing is lost.
    """
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise CrawlergripError(
            "engine 'mujoco' needs the mujoco package: pip install 'crawlergrip[mujoco]' "
            f"(import failed: {e})"
        ) from None
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_warning_to_log)
    return mujoco


class MujocoEngine(Engine):
    """The trial's world in MuJoCo (:class:`~planar_sim.engine.Engine` for ``engine="mujoco"``).

    The state of the seven bodies is computed after every step from MuJoCo's joint
    coordinates and rates (the planar chain's kinematics, in Pymunk's units), and the loads
    are applied as MuJoCo's Cartesian forces and torques at the bodies' centres of mass
    (``xfrc_applied``). MuJoCo steps velocities before positions (semi-implicit Euler).

    Parameters
    ----------
    design : GripperDesign
    obj : ObjectSpec
    protocol : TrialProtocol
    settings : MujocoSettings

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    xml : str
        The model's MJCF (:func:`mjcf`).
    """

    name = "mujoco"
    positions_first = False

    def __init__(
        self, design: GripperDesign, obj: ObjectSpec, protocol: TrialProtocol, settings: MujocoSettings
    ) -> None:
        mj = import_mujoco()
        self._mj = mj
        self.xml = mjcf(design, obj, protocol, settings)
        self.model = m = mj.MjModel.from_xml_string(self.xml)
        self.data = d = mj.MjData(m)
        self.settings = settings
        self._obj = obj
        self._movable = not protocol.static_object
        self._blocked = protocol.crawler_blocked
        self.y_palm0, self.tip_target = start_palm_height(design, obj, protocol)
        rho = design.tip_radius
        self.tip_centre = (design.l_D - rho) * MM
        self.belt_offset = self.tip_centre / 2
        # The disturbance's body: the object, or a sheet's middle segment (as in Pymunk).
        self._segment = sheet_chain(obj).segment_length if obj.kind == "sheet" else None
        moment = sheet_chain(obj).segment_moment if obj.kind == "sheet" else object_moment(obj)
        self.object_moment = moment * 1e9 if self._movable else 0.0  # g mm^2
        self._n_sub = settings.substeps
        self._h = protocol.dt / settings.substeps
        self._palm_z = self.y_palm0
        self._palm_v = 0.0
        th = design.theta_ofs
        self._c1 = th - math.pi / 2
        self._c2 = 1.5 * math.pi - th
        self._half = design.l_M / 2 * MM
        self._lP = design.l_P * MM
        self._lD = design.l_D * MM
        self.state = [0.0] * (6 * len(BODY_NAMES))
        self.load = [0.0] * (3 * len(BODY_NAMES))
        jid = {mj.mj_id2name(m, mj.mjtObj.mjOBJ_JOINT, i): i for i in range(m.njnt)}
        self._q_belt = int(m.jnt_qposadr[jid["belt"]]) if "belt" in jid else -1
        self._q_tip = int(m.jnt_qposadr[jid["belt_tip"]]) if "belt_tip" in jid else -1
        # Hinges and slides have one coordinate and one rate each, so qpos and qvel share indices.
        self._q_obj = int(m.jnt_qposadr[jid["obj_x"]]) if "obj_x" in jid else -1
        self._body_id = [mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, n) for n in BODY_NAMES]
        gid = {mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, i): i for i in range(m.ngeom)}
        self._object_geoms = frozenset(i for g, i in gid.items() if g == "object" or g.startswith("seg_"))
        self._ground_geom = gid.get("ground", -2)
        part_of = {}
        for g, i in gid.items():
            for part in ("palm", "PP1", "DP1", "PP2", "DP2"):
                if g == part or g == f"{part}_tip":
                    part_of[i] = part
            if g.startswith("belt_"):
                part_of[i] = "belt"
        self._part_of = part_of
        self._bad = [int(mj.mjtWarning.mjWARN_BADQACC), int(mj.mjtWarning.mjWARN_CNSTRFULL)]
        self._bad += [int(mj.mjtWarning.mjWARN_CONTACTFULL)]
        self._ids = self._body_id
        self._xfrc = d.xfrc_applied
        # Slide joints measure from the body's place in the model: the palm's from its start
        # height, the object's from its resting place.
        self._z0 = self.y_palm0 * MM
        self._o0 = (protocol.placement_offset * MM, obj.rest_height() * MM)
        mj.mj_forward(m, d)
        self._refresh()

    # -- the contract -------------------------------------------------------------------------

    def state_index(self, body: str, field: str) -> int:
        return BODY_NAMES.index(body) * 6 + _FIELDS.index(field)

    def load_index(self, body: str, field: str) -> int:
        return BODY_NAMES.index(body) * 3 + _LOADS.index(field)

    def step(self) -> None:
        ld = self.load
        xf = self._xfrc
        # Loads in Pymunk units -> N and N m, world axes; a torque counter-clockwise in the plane
        # is a torque about MuJoCo's -y axis.
        for k, b in enumerate(self._ids):
            fx, fy, tq = ld[3 * k], ld[3 * k + 1], ld[3 * k + 2]
            xf[b, 0] = fx / NEWTON
            xf[b, 2] = fy / NEWTON
            xf[b, 4] = -tq / NEWTON_METRE
        mj, m, d = self._mj, self.model, self.data
        qpos, qvel = d.qpos, d.qvel
        h = self._h
        v = self._palm_v * 1e-3
        for _ in range(self._n_sub):
            qpos[0] = self._palm_z - self.y_palm0
            qvel[0] = v
            mj.mj_step(m, d)
            self._palm_z += v * h
        self._refresh()

    def _refresh(self) -> None:
        """The seven bodies' planar state (Pymunk units) from the joint coordinates and rates."""
        d = self.data
        qp = d.qpos.tolist()
        qv = d.qvel.tolist()
        z, qM1, qI1, qM2, qI2 = self._z0 + qp[0] * MM, qp[1], qp[2], qp[3], qp[4]
        vz, vM1, vI1, vM2, vI2 = qv[0] * MM, qv[1], qv[2], qv[3], qv[4]
        if self._q_belt >= 0:
            s, ds = qp[5] * MM, qv[5] * MM
        else:
            s = ds = 0.0
        k = self._q_obj
        half, lP, lD = self._half, self._lP, self._lD
        aP1 = self._c1 - qM1
        aD1 = aP1 - qI1
        aP2 = self._c2 + qM2
        aD2 = aP2 + qI2
        wP1, wP2 = -vM1, vM2
        wD1, wD2 = wP1 - vI1, wP2 + vI2
        cP1, sP1, cD1, sD1 = math.cos(aP1), math.sin(aP1), math.cos(aD1), math.sin(aD1)
        cP2, sP2, cD2, sD2 = math.cos(aP2), math.sin(aP2), math.cos(aD2), math.sin(aD2)
        ip1x, ip1y = half + lP * cP1, z + lP * sP1
        ip2x, ip2y = -half + lP * cP2, z + lP * sP2
        vi1x, vi1y = -wP1 * lP * sP1, vz + wP1 * lP * cP1
        vi2x, vi2y = -wP2 * lP * sP2, vz + wP2 * lP * cP2
        rb = self.belt_offset + s
        st = self.state
        st[0:6] = (0.0, 0.0, z, 0.0, vz, 0.0)
        st[6:12] = (aP1, half, z, -wP1 * lP / 2 * sP1, vz + wP1 * lP / 2 * cP1, wP1)
        st[12:18] = (aD1, ip1x, ip1y, vi1x - wD1 * lD / 2 * sD1, vi1y + wD1 * lD / 2 * cD1, wD1)
        st[18:24] = (aP2, -half, z, -wP2 * lP / 2 * sP2, vz + wP2 * lP / 2 * cP2, wP2)
        st[24:30] = (aD2, ip2x, ip2y, vi2x - wD2 * lD / 2 * sD2, vi2y + wD2 * lD / 2 * cD2, wD2)
        st[30:36] = (
            aD2,
            ip2x + rb * cD2,
            ip2y + rb * sD2,
            vi2x - wD2 * rb * sD2 + ds * cD2,
            vi2y + wD2 * rb * cD2 + ds * sD2,
            wD2,
        )
        if self._movable:
            x0, y0 = self._o0
            ox, oy = x0 + qp[k] * MM, y0 + qp[k + 1] * MM
            st[36:42] = (qp[k + 2], ox, oy, qv[k] * MM, qv[k + 1] * MM, qv[k + 2])
        else:
            o = self.data.xpos[self._body_id[6]]
            st[36:42] = (0.0, o[0] * MM, o[2] * MM, 0.0, 0.0, 0.0)

    def place_belt(self, x: float, y: float) -> None:
        # The nominal place is the slide's zero; the trial has added the slide to theta_c.
        if self._q_belt >= 0:
            self.data.qpos[self._q_belt] = 0.0
            self.data.qpos[self._q_tip] = 0.0

    def set_palm_velocity(self, vy: float) -> None:
        self._palm_v = vy

    def tangential_tip(self, cx: float, cy: float, cd: float, sd: float, v: float) -> None:
        """Nothing to do: the belt's tip disc already runs the belt round the arc (module docstring)."""

    # -- the trial's questions ----------------------------------------------------------------

    def _object_contacts(self) -> list[tuple[int, str]]:
        d = self.data
        og = self._object_geoms
        out = []
        for i in range(d.ncon):
            c = d.contact[i]
            if c.dist > 0.0:
                continue
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in og or g2 in og:
                part = self._part_of.get(g2 if g1 in og else g1)
                if part is not None:
                    out.append((i, part))
        return out

    def touches_hand(self) -> bool:
        return bool(self._object_contacts())

    def contacts(self) -> tuple[list[str], dict[str, float]]:
        import numpy as np

        f6 = np.zeros(6)
        forces: dict[str, float] = {}
        for i, part in self._object_contacts():
            self._mj.mj_contactForce(self.model, self.data, i, f6)
            forces[part] = forces.get(part, 0.0) + abs(float(f6[0]))
        names = sorted(forces)
        return names, {k: forces[k] for k in names}

    def object_bottom(self) -> float:
        st = self.state
        a, oy = st[36], st[38]
        obj = self._obj
        if obj.kind == "cyl":
            return oy - obj.width / 2 * MM
        if obj.kind in ("box", "sheet"):  # a sheet: its middle segment, as Pymunk's pose shape
            w = obj.width if self._segment is None else self._segment
            return oy - (w / 2 * abs(math.sin(a)) + obj.thickness / 2 * abs(math.cos(a))) * MM
        c, s = math.cos(a), math.sin(a)
        return oy + min(x * s + y * c for x, y in obj.outline()) * MM

    def joint_gap(self, max_gap: float) -> tuple[float, str]:
        """Always 0: the joints are MuJoCo's reduced coordinates, they cannot come apart."""
        return 0.0, ""

    def ground_penetration(self) -> float:
        if self._ground_geom < 0:
            return 0.0
        b = self.object_bottom()
        return -b if b < 0.0 else 0.0

    def health(self) -> str:
        w = self.data.warning
        for i in self._bad:
            if w[i].number > 0:
                name = self._mj.mjtWarning(i).name
                return f"MuJoCo warning {name} (the solver reset or dropped constraints)"
        return ""
