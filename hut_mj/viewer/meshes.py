"""What each thing looks like, as three.js objects: the aircraft converted from its MJCF geoms,
zones, targets, rings, trails and the ground grid."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from hut_mj.airframes import Aircraft
from hut_mj.viewer.items import (GROUND_COLOUR, RGB, RING_COLOUR, Ring, Target, Zone, _zone_opacity,
                                 threat_colour)
from hut_mj.viewer.three import _RX90, _matrix, _rot_y, _rot_z, _ThreeObject


def _aircraft_object(model: mujoco.MjModel, aircraft: Aircraft, colour: RGB, scale: float,
                     key: str) -> tuple[dict[str, Any], float]:
    """The aircraft drawn from its MJCF geoms (body frame), the body colour replaced by
    ``colour``. Returns the lowered object and the drawn span (m)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rb = data.xmat[aircraft.body].reshape(3, 3)
    pb = data.xpos[aircraft.body]
    geoms = [g for g in range(model.ngeom)
             if model.body_rootid[model.geom_bodyid[g]] == aircraft.body
             and model.geom_rgba[g][3] > 0]
    if not geoms:
        raise ValueError(f"aircraft {aircraft.name!r} has no visible geoms to draw")
    body_rgba = Counter(tuple(np.round(model.geom_rgba[g], 3)) for g in geoms).most_common(1)[0][0]
    obj = _ThreeObject(key)
    parts = []
    span = 0.0
    for g in geoms:
        size = model.geom_size[g]
        rot = rb.T @ data.geom_xmat[g].reshape(3, 3)
        pos = rb.T @ (data.geom_xpos[g] - pb)
        pose = _matrix(rot, pos)
        rgba = model.geom_rgba[g]
        rgb = colour if tuple(np.round(rgba, 3)) == body_rgba else tuple(rgba[:3])
        material = obj.material(rgb, float(rgba[3]))
        gtype = mujoco.mjtGeom(int(model.geom_type[g]))
        span = max(span, 2 * (abs(pos[1]) + float(np.max(size))))
        if gtype == mujoco.mjtGeom.mjGEOM_BOX:
            geom = obj.geometry("BoxGeometry", width=2 * size[0], height=2 * size[1],
                                depth=2 * size[2])
            parts.append(obj.mesh(geom, material, pose))
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            geom = obj.geometry("SphereGeometry", radius=size[0], widthSegments=16,
                                heightSegments=12)
            parts.append(obj.mesh(geom, material, pose))
        elif gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            geom = obj.geometry("SphereGeometry", radius=1.0, widthSegments=16,
                                heightSegments=12)
            parts.append(obj.mesh(geom, material, pose @ _matrix(scale=size)))
        elif gtype in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            capsule = gtype == mujoco.mjtGeom.mjGEOM_CAPSULE
            radius, half = float(size[0]), float(size[1])
            geom = obj.geometry("CylinderGeometry", radiusTop=radius, radiusBottom=radius,
                                height=2 * half, radialSegments=16, openEnded=capsule)
            parts.append(obj.mesh(geom, material, pose @ _matrix(_RX90)))
            if capsule:
                cap = obj.geometry("SphereGeometry", radius=radius, widthSegments=16,
                                   heightSegments=12)
                for end in (-half, half):
                    parts.append(obj.mesh(cap, material, pose @ _matrix(translation=(0, 0, end))))
        # planes, meshes, height fields: not used by the airframes; not drawn
    return obj.lower(obj.group(parts, _matrix(scale=scale))), span * scale


def _line_object(points: np.ndarray, rgb: Sequence[float], key: str) -> dict[str, Any]:
    obj = _ThreeObject(key)
    geom = obj.lines(points)
    return obj.lower(obj.mesh(geom, obj.material(rgb, kind="LineBasicMaterial"), kind="Line"))


def _label_object(text: str, key: str) -> dict[str, Any]:
    """A name drawn as a sprite of constant size on screen."""
    label = _ThreeObject(key)
    return label.lower(label.sprite(label.text_material(text), 0.07))


def _ground_object(centre: np.ndarray, extent: float) -> dict[str, Any]:
    """A square ground slab ``extent`` (m) wide under ``centre``, its top at height 0."""
    ground = _ThreeObject("ground")
    box = ground.geometry("BoxGeometry", width=extent, height=extent, depth=extent / 500)
    return ground.lower(ground.mesh(box, ground.material(GROUND_COLOUR),
                                    _matrix(translation=(centre[0], centre[1], -extent / 1000))))


def _grid_object(centre: np.ndarray, extent: float, radius: float) -> dict[str, Any]:
    raw = radius / 3
    base = 10 ** math.floor(math.log10(raw))
    step = min((m * base for m in (1, 2, 5, 10)), key=lambda s: abs(s - raw))
    half = step * math.ceil(extent / 2 / step)
    x0, y0 = (round(c / step) * step for c in centre[:2])
    ticks = np.arange(-half, half + step / 2, step)
    seg = []
    for t in ticks:
        seg += [(x0 + t, y0 - half, 0), (x0 + t, y0 + half, 0),
                (x0 - half, y0 + t, 0), (x0 + half, y0 + t, 0)]
    obj = _ThreeObject("grid")
    geom = obj.lines(np.asarray(seg, float) + (0, 0, max(0.5, extent / 5000)))
    material = obj.material(tuple(min(1.0, c * 1.25) for c in GROUND_COLOUR),
                            kind="LineBasicMaterial")
    return obj.lower(obj.mesh(geom, material, kind="LineSegments"))


def _zone_objects(zone: Zone, marker: float, key: str) -> dict[str, dict[str, Any]]:
    """The zone's translucent volume, ground edge and centre icon, in the zone's frame."""
    rgb = threat_colour(zone.threat)
    r, h = float(zone.radius), zone.top
    volume = _ThreeObject(f"{key}/volume")
    material = volume.material(rgb, _zone_opacity(zone.kind, zone.threat))
    if zone.kind == "radar":
        geom = volume.geometry("SphereGeometry", radius=1.0, widthSegments=48, heightSegments=16,
                               phiStart=0, phiLength=2 * math.pi, thetaStart=0,
                               thetaLength=math.pi / 2)
        matrix = _matrix(_RX90, scale=(r, h, r))
    else:
        geom = volume.geometry("CylinderGeometry", radiusTop=r, radiusBottom=r, height=h,
                               radialSegments=48, openEnded=False)
        # base just above the ground (a cap in the ground's plane would z-fight with it)
        matrix = _matrix(_RX90, translation=(0, 0, h / 2 + max(0.5, r / 500)))
    out = {"volume": volume.lower(volume.mesh(geom, material, matrix))}
    edge = _ThreeObject(f"{key}/edge")
    ring = edge.geometry("RingGeometry", innerRadius=0.97 * r, outerRadius=r, thetaSegments=64,
                         phiSegments=1, thetaStart=0, thetaLength=2 * math.pi)
    # the opaque outline: a radar's range on the ground, a SAM cylinder's top
    lift = _matrix(translation=(0, 0, max(0.5, r / 500) + (0 if zone.kind == "radar" else h)))
    out["edge"] = edge.lower(edge.mesh(ring, edge.material(rgb), lift))
    icon = _ThreeObject(f"{key}/icon")
    m = marker
    if zone.kind == "radar":
        mast = icon.geometry("CylinderGeometry", radiusTop=m / 20, radiusBottom=m / 10,
                             height=1.5 * m, radialSegments=8)
        dish = icon.geometry("SphereGeometry", radius=m / 2, widthSegments=16, heightSegments=8,
                             phiStart=0, phiLength=2 * math.pi, thetaStart=0,
                             thetaLength=math.pi / 3)
        white = icon.material((0.92, 0.92, 0.92))
        parts = [icon.mesh(mast, white, _matrix(_RX90, translation=(0, 0, 0.75 * m))),
                 icon.mesh(dish, white, _matrix(_rot_y(math.radians(60)) @ _RX90,
                                                translation=(0, 0, 1.5 * m)))]
    else:
        base = icon.geometry("BoxGeometry", width=m, height=0.6 * m, depth=0.25 * m)
        tube = icon.geometry("CylinderGeometry", radiusTop=0.08 * m, radiusBottom=0.08 * m,
                             height=1.1 * m, radialSegments=8)
        olive, white = icon.material((0.3, 0.33, 0.2)), icon.material((0.92, 0.92, 0.92))
        tilt = _rot_y(math.radians(-40)) @ _RX90
        parts = [icon.mesh(base, olive, _matrix(translation=(0, 0, 0.125 * m)))]
        parts += [icon.mesh(tube, white, _matrix(tilt, translation=(0, dy, 0.55 * m)))
                  for dy in (-0.15 * m, 0.15 * m)]
    out["icon"] = icon.lower(icon.group(parts))
    return out


def _target_objects(target: Target, marker: float, key: str,
                    labels: bool) -> dict[str, dict[str, Any]]:
    m = marker
    alive = _ThreeObject(f"{key}/alive")
    red = alive.material((0.95, 0.1, 0.45))
    diamond = alive.geometry("OctahedronGeometry", radius=0.5 * m, detail=0)
    pole = alive.geometry("CylinderGeometry", radiusTop=m / 25, radiusBottom=m / 25, height=m,
                          radialSegments=6)
    base = alive.geometry("RingGeometry", innerRadius=0.55 * m, outerRadius=0.8 * m,
                          thetaSegments=32, phiSegments=1, thetaStart=0,
                          thetaLength=2 * math.pi)
    out = {"alive": alive.lower(alive.group([
        alive.mesh(diamond, red, _matrix(translation=(0, 0, 1.3 * m), scale=(1, 1, 1.4))),
        alive.mesh(pole, alive.material((0.2, 0.2, 0.2)), _matrix(_RX90,
                                                                  translation=(0, 0, m / 2))),
        alive.mesh(base, red, _matrix(translation=(0, 0, max(0.5, m / 50))))]))}
    wreck = _ThreeObject(f"{key}/destroyed")
    dark = wreck.material((0.15, 0.15, 0.15))
    slab = wreck.geometry("BoxGeometry", width=1.2 * m, height=0.8 * m, depth=0.15 * m)
    bar = wreck.geometry("BoxGeometry", width=1.4 * m, height=0.15 * m, depth=0.2 * m)
    out["destroyed"] = wreck.lower(wreck.group([
        wreck.mesh(slab, dark, _matrix(translation=(0, 0, 0.075 * m))),
        wreck.mesh(bar, wreck.material((0.05, 0.05, 0.05)),
                   _matrix(_rot_z(math.pi / 4), translation=(0, 0, 0.2 * m))),
        wreck.mesh(bar, wreck.material((0.05, 0.05, 0.05)),
                   _matrix(_rot_z(-math.pi / 4), translation=(0, 0, 0.2 * m)))]))
    if labels:
        label = _ThreeObject(f"{key}/label")
        out["label"] = label.lower(label.group(
            [label.sprite(label.text_material(target.name), 0.07)],
            _matrix(translation=(0, 0, 2.2 * m))))
    return out


def _ring_object(ring: Ring, key: str) -> dict[str, Any]:
    obj = _ThreeObject(key)
    band = obj.geometry("RingGeometry", innerRadius=ring.inner, outerRadius=ring.outer,
                        thetaSegments=96, phiSegments=1, thetaStart=0, thetaLength=2 * math.pi)
    line = obj.material(RING_COLOUR, kind="LineBasicMaterial")
    theta = np.linspace(0, 2 * math.pi, 97)[:-1]
    circles = []
    for radius in (ring.inner, ring.outer):
        if radius > 0:
            pts = np.stack([radius * np.cos(theta), radius * np.sin(theta),
                            np.zeros_like(theta)], axis=1)
            circles.append(obj.mesh(obj.lines(pts), line, kind="LineLoop"))
    return obj.lower(obj.group([obj.mesh(band, obj.material(RING_COLOUR, 0.22))] + circles))
