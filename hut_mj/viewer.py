"""Meshcat viewing of hut_mj scenes: aircraft, radar and SAM zones, targets, trails and the
leader-follower ring, live in a browser and recorded as a self-contained animated HTML file.

```python
import hut_mj
from hut_mj.viewer import Ring, SceneView, Target, Zone

model = hut_mj.build_scene()
view = SceneView(model, zones=[Zone(800, 0, 400, "radar", 0.3), Zone(1500, 600, 250, "sam", 0.9)],
                 targets=[Target(2000, 0, "TL1")], rings=[Ring("MAV", 60, 150)])
print(view.url)                      # http://127.0.0.1:7000/static/ (headless; open it yourself)
for t, qpos in flight:               # e.g. data.time, data.qpos after each decision
    view.update(qpos, time=t)        # live + one animation frame
view.save_html("flight.html")        # plays offline in any browser
view.close()
```

Design choices (see docs/viewer.md):

* Aircraft are drawn from their own MJCF geoms (fuselage capsule, wing, tails, red nose, red left
  and green right wingtips, stores), so what you see is the airframe that flies. The body colour
  (the geoms' most common colour) is replaced by the aircraft's team colour (the paper's: MAV
  yellow, UAVz1 blue, UAVzd1 orange, UAVz2 green, UAVzd2 purple; others from a palette).
  They are drawn larger than life by default (``DEFAULT_SCALE``: MAV x4, UAVs x10) so that
  they can be seen at mission scale; ``scale=1`` draws them true to size.
* Zones are coloured by threat from yellow (0) to red (1): a radar zone is a translucent dome
  with a mast, a SAM zone a translucent flat-topped cylinder with a launcher.
* ``save_html`` writes the same document as meshcat's server ``static_html()`` (meshcat's
  ``main.min.js`` inlined, then the scene's drawing commands) built from the view's own record of
  the commands, plus one meshcat ``set_animation`` command holding the recorded frames. So it
  works without a server (``open_server=False``), and after ``close()``. The commands are
  decoded synchronously and in order (the server's export uses asynchronous ``fetch()`` calls),
  so the animation always binds to objects that exist.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import math
import os
import uuid
import warnings
import weakref
from collections import Counter, deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import mujoco
import numpy as np

from hut_mj.airframes import Aircraft, aircraft_in
from hut_mj.outputs import write_atomic

RGB = tuple[float, float, float]

#: Team colours of the paper (Fig. 9): MAV yellow, UAVz1 blue, UAVzd1 orange, UAVz2 green,
#: UAVzd2 purple.
PAPER_COLOURS: dict[str, RGB] = {
    "MAV": (1.0, 0.84, 0.0),
    "UAVz1": (0.12, 0.35, 0.95),
    "UAVzd1": (1.0, 0.5, 0.05),
    "UAVz2": (0.1, 0.7, 0.2),
    "UAVzd2": (0.55, 0.2, 0.8),
}
#: Colours of other aircraft, in order of appearance.
PALETTE: tuple[RGB, ...] = (
    (0.0, 0.75, 0.8), (0.9, 0.2, 0.6), (0.55, 0.35, 0.15), (0.95, 0.95, 0.95),
    (0.5, 0.8, 0.1), (0.3, 0.3, 0.3), (0.6, 0.6, 1.0), (1.0, 0.6, 0.6))
#: Default exaggeration of the drawn aircraft, by airframe (MAV span 11 m -> 44 m, UAV span
#: 2.9 m -> 29 m), so that aircraft stay visible over a mission area of a few kilometres.
DEFAULT_SCALE: dict[str, float] = {"mav": 4.0, "uav_z": 10.0, "uav_zd": 10.0}
#: Threat colour map end points: yellow at threat 0, red at threat 1.
THREAT_LOW: RGB = (1.0, 0.9, 0.15)
THREAT_HIGH: RGB = (0.85, 0.05, 0.05)
RING_COLOUR: RGB = (0.55, 0.95, 1.0)
GROUND_COLOUR: RGB = (0.34, 0.43, 0.29)

_ROOT = "/meshcat"
_CAMERA_FOV = 50.0  # degrees, vertical
_CAMERA_DIRECTION = np.array([-0.25, -0.75, 1.05])  # from the scene centre, world frame
_CAMERA_ASPECT = 1.25  # width / height assumed when fitting the view (800 x 600 is 1.33)
_SERVER_TIMEOUT_MS = 10_000  # a live command unanswered for this long stops the server
_MAX_TRAIL_CHUNKS = 120  # trail pieces per aircraft in the recorded animation
_UUID_NAMESPACE = uuid.UUID("6c0a51d6-5d0e-4a36-9b1e-0d4c3f0a7e11")


# ------------------------------------------------------------------------------- scene items

@dataclass(frozen=True)
class Zone:
    """A radar or SAM zone on the ground.

    Attributes:
        x, y: centre (world frame, m).
        radius: radius on the ground (m): the radar's detection range or the SAM's kill zone.
        kind: ``"radar"`` (drawn as a dome with a mast) or ``"sam"`` (a flat-topped cylinder
            with a launcher).
        threat: threat level in [0, 1], the colour from yellow (0) to red (1).
        height: height of the volume (m); None: the radius for a radar dome (a hemisphere),
            half the radius for a SAM cylinder.
    """

    x: float
    y: float
    radius: float
    kind: Literal["radar", "sam"]
    threat: float = 0.5
    height: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("radar", "sam"):
            raise ValueError(f"zone kind must be 'radar' or 'sam', not {self.kind!r}")
        if not all(math.isfinite(v) for v in (self.x, self.y, self.radius)) or self.radius <= 0:
            raise ValueError(f"a zone needs a finite centre and a positive radius: {self}")
        _check_threat(self.threat)
        if self.height is not None and not (math.isfinite(self.height) and self.height > 0):
            raise ValueError(f"zone height must be positive (or None): {self.height!r}")

    @property
    def top(self) -> float:
        """Height of the drawn volume (m)."""
        if self.height is not None:
            return float(self.height)
        return float(self.radius if self.kind == "radar" else self.radius / 2)


@dataclass(frozen=True)
class Target:
    """A critical target on the ground, drawn as a diamond on a pole (a wreck once destroyed)."""

    x: float
    y: float
    name: str
    destroyed: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x) and math.isfinite(self.y)):
            raise ValueError(f"a target needs a finite position: {self}")


@dataclass(frozen=True)
class Ring:
    """The flocking ring: the annulus [inner, outer] (m) around the named leader aircraft, drawn
    flat at the leader's altitude and following it."""

    leader: str
    inner: float
    outer: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.inner) and math.isfinite(self.outer)
                and 0 <= self.inner < self.outer):
            raise ValueError(f"a ring needs 0 <= inner < outer (m), got inner={self.inner!r}, "
                             f"outer={self.outer!r}")


def threat_colour(threat: float) -> RGB:
    """Colour of a threat level: yellow at 0 through orange to red at 1.

    Raises:
        ValueError: threat outside [0, 1] or not finite.
    """
    _check_threat(threat)
    return tuple(float(lo + (hi - lo) * threat)
                 for lo, hi in zip(THREAT_LOW, THREAT_HIGH))  # type: ignore[return-value]


def _check_threat(threat: float) -> None:
    if not (isinstance(threat, (int, float, np.floating)) and math.isfinite(threat)
            and 0.0 <= threat <= 1.0):
        raise ValueError(f"threat must be a number in [0, 1], got {threat!r}")


def _zone_opacity(zone_kind: str, threat: float) -> float:
    return (0.16 if zone_kind == "radar" else 0.22) + 0.3 * threat


# ------------------------------------------------------------------ three.js JSON primitives

def _hex(rgb: Sequence[float]) -> int:
    r, g, b = (min(255, max(0, int(round(255 * c)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _matrix(rotation: np.ndarray | None = None, translation: Sequence[float] = (0, 0, 0),
            scale: Sequence[float] | float = 1.0) -> np.ndarray:
    """4x4 homogeneous matrix T(translation) R(rotation) S(scale)."""
    m = np.eye(4)
    r = np.eye(3) if rotation is None else np.asarray(rotation, float)
    m[:3, :3] = r @ np.diag(np.broadcast_to(np.asarray(scale, float), (3,)))
    m[:3, 3] = translation
    return m


_RX90 = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # three.js y axis -> world z axis


def _colmajor(m: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(m, float).T.reshape(-1)]


class _ThreeObject:
    """Builds one object in three.js's JSON object format 4.5 (read by meshcat's ObjectLoader),
    with UUIDs derived from ``key`` so that the output is deterministic."""

    def __init__(self, key: str) -> None:
        self._key = key
        self._n = 0
        self.geometries: list[dict[str, Any]] = []
        self.materials: list[dict[str, Any]] = []
        self.textures: list[dict[str, Any]] = []

    def _uuid(self) -> str:
        self._n += 1
        return str(uuid.uuid5(_UUID_NAMESPACE, f"{self._key}#{self._n}"))

    def geometry(self, kind: str, **params: Any) -> str:
        uid = self._uuid()
        self.geometries.append({"uuid": uid, "type": kind, **params})
        return uid

    def lines(self, points: np.ndarray) -> str:
        """A BufferGeometry of 3-D points (N x 3), for Line / LineSegments / LineLoop."""
        from meshcat.geometry import pack_numpy_array

        pts = np.ascontiguousarray(np.asarray(points, np.float32).T)
        return self.geometry("BufferGeometry",
                             data={"attributes": {"position": pack_numpy_array(pts)}})

    def material(self, rgb: Sequence[float], opacity: float = 1.0,
                 kind: str = "MeshLambertMaterial", **params: Any) -> str:
        uid = self._uuid()
        translucent = opacity < 1.0
        entry = {"uuid": uid, "type": kind, "color": _hex(rgb), "opacity": float(opacity),
                 "transparent": translucent, "side": 2}
        if translucent:
            entry["depthWrite"] = False
        entry.update(params)
        self.materials.append(entry)
        return uid

    def text_material(self, text: str) -> str:
        """A SpriteMaterial showing ``text`` (meshcat's ``_text`` canvas texture), drawn at a
        constant size on screen."""
        tex = self._uuid()
        self.textures.append({"uuid": tex, "type": "_text", "text": text, "font_size": 96,
                              "font_face": "sans-serif"})
        uid = self._uuid()
        self.materials.append({"uuid": uid, "type": "SpriteMaterial", "map": tex,
                               "transparent": True, "sizeAttenuation": False,
                               "depthTest": False})
        return uid

    def mesh(self, geometry: str, material: str, matrix: np.ndarray | None = None,
             kind: str = "Mesh") -> dict[str, Any]:
        return {"uuid": self._uuid(), "type": kind, "geometry": geometry, "material": material,
                "matrix": _colmajor(np.eye(4) if matrix is None else matrix)}

    def group(self, children: Sequence[dict[str, Any]],
              matrix: np.ndarray | None = None) -> dict[str, Any]:
        return {"uuid": self._uuid(), "type": "Group", "children": list(children),
                "matrix": _colmajor(np.eye(4) if matrix is None else matrix)}

    def sprite(self, material: str, size: float) -> dict[str, Any]:
        return {"uuid": self._uuid(), "type": "Sprite", "material": material,
                "matrix": _colmajor(_matrix(scale=size))}

    def lower(self, root: dict[str, Any]) -> dict[str, Any]:
        out = {"metadata": {"version": 4.5, "type": "Object"}, "geometries": self.geometries,
               "materials": self.materials, "object": root}
        if self.textures:
            out["textures"] = self.textures
        return out


def _set_object(path: str, obj: dict[str, Any]) -> dict[str, Any]:
    return {"type": "set_object", "object": obj, "path": path}


def _set_transform(path: str, matrix: np.ndarray) -> dict[str, Any]:
    return {"type": "set_transform", "path": path, "matrix": _colmajor(matrix)}


def _set_property(path: str, key: str, value: Any) -> dict[str, Any]:
    return {"type": "set_property", "path": path, "property": key, "value": value}


class _Raw:
    """A command already lowered to meshcat's wire format (for ``ViewerWindow.send``)."""

    __slots__ = ("command",)

    def __init__(self, command: dict[str, Any]) -> None:
        self.command = command

    def lower(self) -> dict[str, Any]:
        return self.command


@dataclass
class _Node:
    """What meshcat's server keeps per scene path (meshcat.servers.tree.TreeNode): the last
    object, the last transform, the properties (the last value of each, set after the
    object)."""

    object: dict[str, Any] | None = None
    transform: dict[str, Any] | None = None
    properties: dict[str, dict[str, Any]] | None = None

    def commands(self) -> list[dict[str, Any]]:
        out = [self.object] if self.object is not None else []
        out += list((self.properties or {}).values())
        if self.transform is not None:
            out.append(self.transform)
        return out


def _apply(nodes: dict[str, _Node], command: dict[str, Any]) -> None:
    node = nodes.setdefault(command["path"], _Node())
    kind = command["type"]
    if kind == "set_object":
        node.object = command
        node.properties = {}
    elif kind == "set_transform":
        node.transform = command
    elif kind == "set_property":
        if node.properties is None:
            node.properties = {}
        node.properties.pop(command["property"], None)
        node.properties[command["property"]] = command
    else:  # pragma: no cover - internal misuse
        raise ValueError(f"unsupported command {kind!r}")


# ----------------------------------------------------------------------- aircraft primitives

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


# --------------------------------------------------------------------------------- the view

class SceneView:
    """A meshcat scene of a compiled hut_mj model (``load_airframe`` / ``build_scene``).

    Scene paths (under ``/meshcat``): ``aircraft/<name>``, ``labels/<name>``,
    ``trails/<name>``, ``zones/<i>/{volume,edge,icon}``, ``targets/<i>/{alive,destroyed,label}``,
    ``rings/<i>``, ``ground``, ``grid``.

    Args:
        model: the compiled model; its aircraft are found with ``hut_mj.aircraft_in``.
        zones: radar and SAM zones.
        targets: critical targets.
        rings: flocking rings, each around a named leader.
        trail_length: frames of each aircraft's trail (the last ``trail_length`` updates);
            None keeps the whole flight.
        open_server: start meshcat's server (a subprocess serving on 127.0.0.1 only) and push
            every change to it; False records without a server (``save_html`` still works).
        scale: drawn size of the aircraft relative to life: a number for all of them, or a
            mapping from aircraft name or airframe to a number; None uses ``DEFAULT_SCALE``.
        colours: team colour (r, g, b in [0, 1]) by aircraft name, overriding
            ``PAPER_COLOURS`` and ``PALETTE``.
        marker_size: size of target and zone-centre markers (m); None: 3 % of the extent of
            the zones and targets (10 to 200 m; 30 m without any).
        labels: draw the aircraft and target names.
        auto_camera: aim the camera at the whole scene on the first ``update`` (and in every
            saved HTML, over the whole recording).

    Raises:
        ValueError: no aircraft in the model, a ring around an unknown leader (the message
            lists the aircraft), a bad scale, colour or trail length.
        ImportError: meshcat is not installed.
        RuntimeError: the meshcat server did not start on 127.0.0.1.
    """

    def __init__(self, model: mujoco.MjModel, *, zones: Sequence[Zone] = (),
                 targets: Sequence[Target] = (), rings: Sequence[Ring] = (),
                 trail_length: int | None = 300, open_server: bool = True,
                 scale: float | Mapping[str, float] | None = None,
                 colours: Mapping[str, Sequence[float]] | None = None,
                 marker_size: float | None = None, labels: bool = True,
                 auto_camera: bool = True) -> None:
        _meshcat()  # fail early, with the install hint
        self._model = model
        self._aircraft = aircraft_in(model)
        if not self._aircraft:
            raise ValueError("the model has no aircraft (build it with hut_mj.load_airframe "
                             "or hut_mj.build_scene)")
        self._names = [a.name for a in self._aircraft]
        self._zones = [_typed(z, Zone, "zones") for z in zones]
        self._targets = [_typed(t, Target, "targets") for t in targets]
        self._rings = [_typed(r, Ring, "rings") for r in rings]
        for ring in self._rings:
            if ring.leader not in self._names:
                raise ValueError(f"ring leader {ring.leader!r} is not an aircraft of the model; "
                                 f"choose one of {', '.join(self._names)}")
        self._leaders = [self._names.index(r.leader) for r in self._rings]
        if trail_length is not None and (not isinstance(trail_length, (int, np.integer))
                                         or trail_length < 1):
            raise ValueError(f"trail_length must be a positive integer or None: {trail_length!r}")
        self._trail_length = None if trail_length is None else int(trail_length)
        self._scales = [_scale_of(a, scale) for a in self._aircraft]
        self._colours = _colours_of(self._names, colours)
        self._labels = bool(labels)
        self._auto_camera = bool(auto_camera)
        self._marker = _marker_size(marker_size, self._zones, self._targets)
        self._threats = [z.threat for z in self._zones]
        self._destroyed = [t.destroyed for t in self._targets]
        self._nq = model.nq

        self._nodes: dict[str, _Node] = {}
        self._window = None
        self._finalizer = None
        self._web_url: str | None = None
        # state and recording
        self._positions: np.ndarray | None = None   # (n, 3) latest
        self._trail: deque[np.ndarray] = deque(maxlen=self._trail_length)
        self._times: list[float] = []
        self._frames_pos: list[np.ndarray] = []
        self._frames_quat: list[np.ndarray] = []
        self._zone_keys: list[tuple[float, tuple[float, ...]]] = []
        self._target_keys: list[tuple[float, tuple[bool, ...]]] = []
        self._updates = 0

        self._spans: list[float] = []
        if open_server:
            self._start_server()
        try:
            self._draw_static()
        except BaseException:
            self.close()
            raise

    # ----------------------------------------------------------------------- server
    def _start_server(self) -> None:
        meshcat = _meshcat()
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
            vis = meshcat.Visualizer()
        window = vis.window
        proc = window.server_proc
        # a dead server must not hang us on the request-reply socket
        window.zmq_socket.setsockopt(_zmq().RCVTIMEO, _SERVER_TIMEOUT_MS)
        window.zmq_socket.setsockopt(_zmq().SNDTIMEO, _SERVER_TIMEOUT_MS)
        self._window = window
        self._finalizer = weakref.finalize(self, _shutdown, proc, window.zmq_socket)
        self._web_url = window.web_url
        for url in (window.web_url, window.zmq_url):
            if "127.0.0.1" not in url:
                self.close()
                raise RuntimeError(f"the meshcat server is not bound to 127.0.0.1: {url}")

    @property
    def url(self) -> str | None:
        """The live viewer's web address (``http://127.0.0.1:<port>/static/``), or None
        without a server (``open_server=False``, or after ``close``)."""
        return self._web_url if self._window is not None else None

    @property
    def aircraft(self) -> list[Aircraft]:
        """The aircraft drawn, in model order."""
        return list(self._aircraft)

    @property
    def frame_count(self) -> int:
        """Number of animation frames recorded (``update`` calls with a time)."""
        return len(self._times)

    @property
    def colours(self) -> dict[str, RGB]:
        """Team colour of each aircraft."""
        return dict(zip(self._names, self._colours))

    def close(self) -> None:
        """Stop the meshcat server (if any). The view still records and saves HTML."""
        if self._finalizer is not None:
            self._finalizer()
        self._finalizer = None
        self._window = None

    def __enter__(self) -> SceneView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _emit(self, command: dict[str, Any]) -> None:
        _apply(self._nodes, command)
        if self._window is not None:
            try:
                self._window.send(_Raw(command))
            except _zmq().Again as exc:
                url = self._web_url
                self.close()
                raise RuntimeError(f"the meshcat server at {url} did not answer within "
                                   f"{_SERVER_TIMEOUT_MS / 1000:g} s; it was stopped (the view "
                                   "keeps recording without it)") from exc

    # ------------------------------------------------------------------ static scene
    def _draw_static(self) -> None:
        # meshcat's defaults are sized for a 1 m robot: hide its 20 m grid and 0.5 m axes,
        # light from above
        self._emit(_set_property("/Grid", "visible", False))
        self._emit(_set_property("/Axes", "visible", False))
        self._emit(_set_property("/Lights/FillLight/<object>", "position", [-0.5, -0.8, 1.0]))
        self._emit(_set_property("/Lights/FillLight/<object>", "intensity", 0.55))
        self._emit(_set_property("/Lights/AmbientLight/<object>", "intensity", 0.55))
        self._spans = []
        for i, (a, colour, scale) in enumerate(zip(self._aircraft, self._colours, self._scales)):
            obj, span = _aircraft_object(self._model, a, colour, scale, f"aircraft/{a.name}")
            self._spans.append(span)
            self._emit(_set_object(f"{_ROOT}/aircraft/{a.name}", obj))
            if self._labels:
                label = _ThreeObject(f"labels/{a.name}")
                self._emit(_set_object(f"{_ROOT}/labels/{a.name}",
                                       label.lower(label.sprite(label.text_material(a.name),
                                                                0.07))))
        for i, zone in enumerate(self._zones):
            for part, obj in _zone_objects(zone, self._marker, f"zones/{i}").items():
                self._emit(_set_object(f"{_ROOT}/zones/{i}/{part}", obj))
            self._emit(_set_transform(f"{_ROOT}/zones/{i}", _matrix(translation=(zone.x, zone.y,
                                                                                  0))))
        for i, target in enumerate(self._targets):
            for part, obj in _target_objects(target, self._marker, f"targets/{i}",
                                             self._labels).items():
                self._emit(_set_object(f"{_ROOT}/targets/{i}/{part}", obj))
            self._emit(_set_transform(f"{_ROOT}/targets/{i}",
                                      _matrix(translation=(target.x, target.y, 0))))
            self._emit_target_state(i)
        for i, ring in enumerate(self._rings):
            self._emit(_set_object(f"{_ROOT}/rings/{i}", _ring_object(ring, f"rings/{i}")))
        for cmd in self._frame_commands(self._points(None)):
            self._emit(cmd)

    def _emit_target_state(self, i: int) -> None:
        destroyed = self._destroyed[i]
        self._emit(_set_property(f"{_ROOT}/targets/{i}/alive", "visible", not destroyed))
        self._emit(_set_property(f"{_ROOT}/targets/{i}/destroyed", "visible", destroyed))

    # --------------------------------------------------------------------- updates
    def update(self, qpos: np.ndarray, time: float | None = None) -> None:
        """Move everything to a state: each aircraft to its free joint's pose, rings to their
        leaders, trails extended by one point. Live: pushed to the server.

        Args:
            qpos: the model's ``data.qpos`` (length ``model.nq``).
            time: simulation time (s); given, the state is also recorded as an animation
                frame for ``save_html``. Times must not decrease.

        Raises:
            ValueError: wrong length, a non-finite or zero-quaternion aircraft state (the
                message names the aircraft), or a time that is not finite or decreases.
        """
        q = np.asarray(qpos, dtype=float)
        if q.shape != (self._nq,):
            raise ValueError(f"qpos must have shape ({self._nq},) for this model, got "
                             f"{q.shape}")
        poses = np.stack([q[a.qpos:a.qpos + 7] for a in self._aircraft])
        bad = [n for n, p in zip(self._names, poses) if not np.isfinite(p).all()]
        if bad:
            raise ValueError(f"non-finite state of aircraft {', '.join(bad)}")
        norms = np.linalg.norm(poses[:, 3:], axis=1)
        if (norms < 1e-9).any():
            raise ValueError("zero quaternion of aircraft "
                             f"{', '.join(n for n, s in zip(self._names, norms) if s < 1e-9)}")
        if time is not None:
            time = self._check_time(time)
        positions = poses[:, :3].copy()
        quats = poses[:, 3:] / norms[:, None]
        self._positions = positions
        self._trail.append(positions)
        if time is not None:
            self._times.append(time)
            self._frames_pos.append(positions)
            self._frames_quat.append(quats)
        for i, name in enumerate(self._names):
            rot = _quat_to_mat(quats[i])
            self._emit(_set_transform(f"{_ROOT}/aircraft/{name}", _matrix(rot, positions[i])))
            if self._labels:
                self._emit(_set_transform(f"{_ROOT}/labels/{name}",
                                          _matrix(translation=self._label_position(i,
                                                                                   positions))))
        for i, leader in enumerate(self._leaders):
            self._emit(_set_transform(f"{_ROOT}/rings/{i}",
                                      _matrix(translation=positions[leader])))
        if self._window is not None:
            for cmd in self._trail_commands():
                self._emit(cmd)
        self._updates += 1
        if self._updates == 1 and self._auto_camera:
            self.fit_camera()

    def update_zones(self, threats: Sequence[float], time: float | None = None) -> None:
        """Recolour the zones by new threat levels (one per zone, in [0, 1]).

        Args:
            threats: threat of each zone, in the order given to the view.
            time: simulation time (s); given, the colours are recorded in the animation.

        Raises:
            ValueError: wrong count, a threat outside [0, 1], or a bad time.
        """
        values = [float(v) for v in threats]
        if len(values) != len(self._zones):
            raise ValueError(f"expected {len(self._zones)} threat levels, got {len(values)}")
        for v in values:
            _check_threat(v)
        if time is not None:
            self._zone_keys.append((self._check_time(time), tuple(values)))
        self._threats = values
        for i, (zone, threat) in enumerate(zip(self._zones, values)):
            rgb = list(threat_colour(threat))
            self._emit(_set_property(f"{_ROOT}/zones/{i}/volume", "color",
                                     rgb + [_zone_opacity(zone.kind, threat)]))
            self._emit(_set_property(f"{_ROOT}/zones/{i}/edge", "color", rgb + [1.0]))

    def update_targets(self, destroyed: Sequence[bool] | Mapping[str, bool],
                       time: float | None = None) -> None:
        """Mark targets destroyed (drawn as wrecks) or intact.

        Args:
            destroyed: one flag per target, or a mapping from target name to flag (targets
                not named keep their state).
            time: simulation time (s); given, the change is recorded in the animation.

        Raises:
            ValueError: wrong count, an unknown target name, or a bad time.
        """
        flags = list(self._destroyed)
        names = [t.name for t in self._targets]
        if isinstance(destroyed, Mapping):
            for name, flag in destroyed.items():
                if name not in names:
                    raise ValueError(f"no target {name!r}; targets are {', '.join(names)}")
                flags[names.index(name)] = bool(flag)
        else:
            values = list(destroyed)
            if len(values) != len(flags):
                raise ValueError(f"expected {len(flags)} flags, got {len(values)}")
            flags = [bool(v) for v in values]
        if time is not None:
            self._target_keys.append((self._check_time(time), tuple(flags)))
        self._destroyed = flags
        for i in range(len(flags)):
            self._emit_target_state(i)

    def _check_time(self, time: float) -> float:
        t = float(time)
        if not math.isfinite(t):
            raise ValueError(f"time must be finite, got {time!r}")
        latest = max(self._times[-1:] + [k[0] for k in self._zone_keys[-1:]]
                     + [k[0] for k in self._target_keys[-1:]], default=-math.inf)
        if t < latest:
            raise ValueError(f"times must not decrease: {t:g} s after {latest:g} s")
        return t

    def _label_position(self, i: int, positions: np.ndarray) -> np.ndarray:
        return positions[i] + np.array([0.0, 0.0, 0.35 * self._spans[i]])

    # ---------------------------------------------------------------------- trails
    def _trail_commands(self) -> list[dict[str, Any]]:
        if len(self._trail) < 2:
            return []
        points = np.stack(self._trail)  # (frames, n, 3)
        return [_set_object(f"{_ROOT}/trails/{name}",
                            _line_object(points[:, i], self._colours[i], f"trails/{name}"))
                for i, name in enumerate(self._names)]

    # ---------------------------------------------------------------------- camera
    def _points(self, positions: np.ndarray | None) -> np.ndarray:
        """Points outlining the scene (M x 3): zone outlines, targets, aircraft positions
        (``positions``: any shape ending in (n_aircraft, 3)) and the rings around them."""
        theta = np.linspace(0, 2 * math.pi, 17)[:-1]
        circle = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=1)
        pts = [np.zeros((0, 3))]
        for z in self._zones:
            outline = circle * (z.radius, z.radius, 0) + (z.x, z.y, 0)
            pts += [outline, outline + (0, 0, z.top if z.kind == "sam" else 0),
                    np.array([[z.x, z.y, z.top]])]
        for t in self._targets:
            pts.append(np.array([[t.x, t.y, 0], [t.x, t.y, 2.5 * self._marker]]))
        if positions is not None and positions.size:
            p = positions.reshape(-1, len(self._names), 3)
            if len(p) > 400:  # enough to outline a flight
                p = p[np.linspace(0, len(p) - 1, 400).round().astype(int)]
            reach = np.asarray(self._spans)[None, :, None] / 2  # the drawn aircraft's size
            for axis in range(3):
                step = np.zeros(3)
                step[axis] = 1.0
                pts += [(p + reach * step).reshape(-1, 3), (p - reach * step).reshape(-1, 3)]
            for ring, leader in zip(self._rings, self._leaders):
                centres = p[:, leader]
                if len(centres) > 50:
                    centres = centres[np.linspace(0, len(centres) - 1, 50).round().astype(int)]
                pts.append((centres[:, None, :] + ring.outer * circle[None]).reshape(-1, 3))
        out = np.concatenate(pts)
        if not len(out):
            return np.array([[-100.0, -100.0, 0.0], [100.0, 100.0, 100.0]])
        return out

    def _frame_commands(self, points: np.ndarray) -> list[dict[str, Any]]:
        """Camera aimed at the centre of ``points`` and far enough to see them all, ground and
        grid under them."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 30.0)
        centre, distance = _fit_view(points)
        offset = distance * _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
        camera = "/Cameras/default/rotated/<object>"
        # meshcat's orbit controls always look at the browser's world origin, so the scene
        # (everything under /meshcat) is shifted to put its centre there; the camera lives in
        # meshcat's y-up frame "rotated" (Rx(90 deg) of the world)
        local = [float(offset[0]), float(offset[2]), float(-offset[1])]
        extent = max(6 * radius, 1000.0)
        out = [_set_transform(_ROOT, _matrix(translation=-centre)),
               _set_transform("/Cameras/default", np.eye(4)),
               _set_property(camera, "position", local),
               _set_property(camera, "fov", _CAMERA_FOV),
               _set_property(camera, "near", distance / 200),
               _set_property(camera, "far", distance + 8 * radius)]
        ground = _ThreeObject("ground")
        box = ground.geometry("BoxGeometry", width=extent, height=extent, depth=extent / 500)
        out.append(_set_object(f"{_ROOT}/ground", ground.lower(ground.mesh(
            box, ground.material(GROUND_COLOUR),
            _matrix(translation=(centre[0], centre[1], -extent / 1000))))))
        out.append(_set_object(f"{_ROOT}/grid", _grid_object(centre, extent, radius)))
        return out

    def fit_camera(self) -> None:
        """Aim the camera (and lay the ground) so that the whole scene is in view: zones,
        targets, and the aircraft's trails and rings."""
        positions = np.stack(self._trail) if self._trail else None
        for cmd in self._frame_commands(self._points(positions)):
            self._emit(cmd)

    # ----------------------------------------------------------------------- export
    def save_html(self, path: str | os.PathLike, *, speed: float = 1.0,
                  repetitions: int = 1, play: bool = True) -> Path:
        """Write a self-contained HTML file of the scene and its recorded animation; a browser
        plays it offline (meshcat's controls: Open Controls > Animations).

        Args:
            path: the file to write (atomically).
            speed: playback speed (simulated seconds per second of animation).
            repetitions: times the animation plays.
            play: start playing on load.

        Returns:
            The path written.

        Raises:
            ValueError: speed not positive, repetitions < 1.
        """
        return write_atomic(path, self.html(speed=speed, repetitions=repetitions, play=play))

    def html(self, *, speed: float = 1.0, repetitions: int = 1, play: bool = True) -> str:
        """The document ``save_html`` writes (see there)."""
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be positive, got {speed!r}")
        if int(repetitions) < 1:
            raise ValueError(f"repetitions must be at least 1, got {repetitions!r}")
        nodes = dict(self._nodes)
        recorded = len(self._times) >= 2 and self._times[-1] > self._times[0]
        if recorded:
            positions = np.stack(self._frames_pos)
        else:
            positions = np.stack(self._trail) if self._trail else None
        if self._auto_camera:
            for cmd in self._frame_commands(self._points(positions)):
                _apply(nodes, cmd)
        for key in [k for k in nodes if k.startswith(f"{_ROOT}/trails/")]:
            del nodes[key]
        commands = [c for node in nodes.values() for c in node.commands()]
        animation = None
        if recorded:
            chunks, animation = self._animation(speed, int(repetitions), play)
            commands += chunks
        elif len(self._trail) >= 2:
            commands += self._trail_commands()
        return _document(commands, animation, self._legend())

    def _animation(self, speed: float, repetitions: int,
                   play: bool) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        from meshcat.animation import Animation, AnimationClip
        from meshcat.commands import SetAnimation
        from meshcat.path import Path as MeshcatPath

        t0 = self._times[0]
        times = [(t - t0) / speed for t in self._times]
        end = times[-1]
        pos = np.stack(self._frames_pos)    # (F, n, 3)
        quat = np.stack(self._frames_quat)  # (F, n, 4) w x y z
        anim = Animation(default_framerate=1)  # key times in seconds

        def clip(path: str) -> AnimationClip:
            key = MeshcatPath(tuple(p for p in path.split("/") if p))
            return anim.clips.setdefault(key, AnimationClip(fps=1))

        def keys(path: str, prop: str, jstype: str, ts: Sequence[float],
                 values: Sequence[Any]) -> None:
            c = clip(path)
            track = c.tracks.get(prop)
            if track is None:
                c.set_property(ts[0], prop, jstype, values[0])
                track = c.tracks[prop]
                ts, values = ts[1:], values[1:]
            track.frames.extend(ts)
            track.values.extend(values)

        for i, name in enumerate(self._names):
            keys(f"{_ROOT}/aircraft/{name}", "position", "vector3", times, pos[:, i].tolist())
            keys(f"{_ROOT}/aircraft/{name}", "quaternion", "quaternion", times,
                 quat[:, i][:, [1, 2, 3, 0]].tolist())
            if self._labels:
                lp = np.stack([self._label_position(i, p) for p in pos])
                keys(f"{_ROOT}/labels/{name}", "position", "vector3", times, lp.tolist())
        for i, leader in enumerate(self._leaders):
            keys(f"{_ROOT}/rings/{i}", "position", "vector3", times, pos[:, leader].tolist())
        if self._zone_keys:
            zt = [min(max((t - t0) / speed, 0.0), end) for t, _ in self._zone_keys] + [end]
            zv = [v for _, v in self._zone_keys] + [self._zone_keys[-1][1]]
            if zt[0] > 0:  # before the first change: the zones' initial threats
                zt.insert(0, 0.0)
                zv.insert(0, tuple(z.threat for z in self._zones))
            for i, zone in enumerate(self._zones):
                colours = [list(threat_colour(v[i])) for v in zv]
                keys(f"{_ROOT}/zones/{i}/volume/<object>", "material.color", "color", zt, colours)
                keys(f"{_ROOT}/zones/{i}/volume/<object>", "material.opacity", "number", zt,
                     [_zone_opacity(zone.kind, v[i]) for v in zv])
                keys(f"{_ROOT}/zones/{i}/edge/<object>", "material.color", "color", zt, colours)
        if self._target_keys:
            tt = [min(max((t - t0) / speed, 0.0), end) for t, _ in self._target_keys] + [end]
            tv = [v for _, v in self._target_keys] + [self._target_keys[-1][1]]
            if tt[0] > 0:  # before the first change: the targets' initial states
                tt.insert(0, 0.0)
                tv.insert(0, tuple(t.destroyed for t in self._targets))
            for i in range(len(self._targets)):
                keys(f"{_ROOT}/targets/{i}/alive", "visible", "boolean", tt,
                     [not v[i] for v in tv])
                keys(f"{_ROOT}/targets/{i}/destroyed", "visible", "boolean", tt,
                     [bool(v[i]) for v in tv])
        # trails: the path cut into pieces, each shown from the time the aircraft has flown
        # it until it is trail_length frames old
        frames = len(times)
        step = max(1, math.ceil((frames - 1) / _MAX_TRAIL_CHUNKS))
        chunks: list[dict[str, Any]] = []
        for i, name in enumerate(self._names):
            for k, s in enumerate(range(0, frames - 1, step)):
                e = min(s + step, frames - 1)
                path = f"{_ROOT}/trails/{name}/{k}"
                chunks.append(_set_object(path, _line_object(pos[s:e + 1, i], self._colours[i],
                                                             path)))
                ts, vs = [0.0], [False]
                if times[e] > 0:
                    ts.append(times[e])
                    vs.append(True)
                else:
                    vs[0] = True
                if self._trail_length is not None and e + self._trail_length < frames:
                    ts.append(times[e + self._trail_length])
                    vs.append(False)
                if ts[-1] < end:
                    ts.append(end)
                    vs.append(vs[-1])
                keys(path, "visible", "boolean", ts, vs)
                chunks.append(_set_property(path, "visible", vs[-1]))
        return chunks, SetAnimation(anim, play=play, repetitions=repetitions).lower()

    def _legend(self) -> str:
        rows = "".join(
            f'<div><span class="sw" style="background:{_css(c)}"></span>{html.escape(n)}</div>'
            for n, c in zip(self._names, self._colours))
        shapes = {"radar": "radar dome", "sam": "SAM cylinder"}
        kinds = " / ".join(shapes[k] for k in sorted({z.kind for z in self._zones}))
        if kinds:
            rows += ('<div><span class="sw" style="background:linear-gradient(90deg,'
                     f'{_css(THREAT_LOW)},{_css(THREAT_HIGH)})"></span>threat 0 &rarr; 1 '
                     f'({kinds})</div>')
        if self._rings:
            rows += (f'<div><span class="sw" style="background:{_css(RING_COLOUR)}"></span>'
                     'ring</div>')
        span = (f"{self._times[-1] - self._times[0]:.1f} s recorded, {len(self._times)} frames"
                if self._times else "no frames recorded")
        return f'<div id="hut-legend"><b>hut-mj</b> &middot; {span}{rows}</div>'


# -------------------------------------------------------------------------- scene objects

def _view_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors towards the camera, to the screen's right and up (world frame)."""
    back = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    return back, right, np.cross(back, right)


def _fit_view(points: np.ndarray, margin: float = 1.1) -> tuple[np.ndarray, float]:
    """Orbit centre (at the points' mean height) and camera distance along
    ``_CAMERA_DIRECTION`` at which ``points`` (M x 3) fill the view, centred: vertical field
    ``_CAMERA_FOV``, horizontal for a width / height of ``_CAMERA_ASPECT``."""
    back, right, up = _view_axes()
    ahead = np.array([-back[0], -back[1], 0.0]) / np.hypot(back[0], back[1])  # on the ground
    tan_v = math.tan(math.radians(_CAMERA_FOV) / 2)
    tan_h = tan_v * _CAMERA_ASPECT
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    for _ in range(4):  # fit, then move the centre to the middle of the projected extents
        rel = points - centre
        depth = rel @ back
        need = np.maximum(depth + np.abs(rel @ up) / tan_v, depth + np.abs(rel @ right) / tan_h)
        distance = margin * max(10.0, float(need.max()))
        z = distance - depth
        su, sv = (rel @ right) / z, (rel @ up) / z
        mid_u, mid_v = (su.max() + su.min()) / 2, (sv.max() + sv.min()) / 2
        centre = centre + right * (mid_u * distance) + ahead * (mid_v * distance / (ahead @ up))
    rel = points - centre
    depth = rel @ back
    need = np.maximum(depth + np.abs(rel @ up) / tan_v, depth + np.abs(rel @ right) / tan_h)
    return centre, margin * max(10.0, float(need.max()))


def _line_object(points: np.ndarray, rgb: Sequence[float], key: str) -> dict[str, Any]:
    obj = _ThreeObject(key)
    geom = obj.lines(points)
    return obj.lower(obj.mesh(geom, obj.material(rgb, kind="LineBasicMaterial"), kind="Line"))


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


# ----------------------------------------------------------------------------------- helpers

def _document(commands: list[dict[str, Any]], animation: dict[str, Any] | None,
              legend: str) -> str:
    """meshcat's static-HTML page (servers/zmqserver.py ``get_scene``) with the commands
    decoded synchronously, in order, and the animation last."""
    import umsgpack

    blobs = [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in commands]
    if animation is not None:  # floats of the frames in single precision: half the size
        blobs.append(base64.b64encode(umsgpack.packb(
            animation, force_float_precision="single")).decode("ascii"))
    script = _main_js()
    data = ",\n".join(f'"{b}"' for b in blobs)
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>hut-mj flight</title>
<style>
body {{margin: 0;}}
#meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}
#hut-legend {{position: absolute; left: 8px; top: 8px; padding: 6px 8px; font: 12px sans-serif;
  background: rgba(255,255,255,0.8); border-radius: 4px; line-height: 1.5;}}
#hut-legend .sw {{display: inline-block; width: 14px; height: 10px; margin-right: 6px;
  border: 1px solid #333;}}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<div id="hut-status" hidden></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{data}
  ];
  var status = document.getElementById("hut-status");
  var done = 0;
  try {{
    for (var i = 0; i < commands.length; i++) {{
      var text = atob(commands[i]);
      var bytes = new Uint8Array(text.length);
      for (var j = 0; j < text.length; j++) bytes[j] = text.charCodeAt(j);
      viewer.handle_command_bytearray(bytes);
      done++;
    }}
  }} catch (err) {{
    status.dataset.error = String(err);
    console.error(err);
  }}
  status.dataset.commands = done;
  status.dataset.animations = viewer.animator.actions.length;
  status.dataset.duration = viewer.animator.duration;
}})();
</script>
</body>
</html>
"""


def _main_js() -> str:
    meshcat = _meshcat()
    path = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    text = path.read_text(encoding="utf-8")
    if "</script" in text.lower():  # pragma: no cover - would break the inlined script
        raise RuntimeError(f"{path} contains '</script' and cannot be inlined")
    return text


def _meshcat() -> Any:
    try:
        with warnings.catch_warnings():  # meshcat 0.3 imports pyzmq's deprecated ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("hut_mj.viewer needs meshcat: pip install 'meshcat>=0.3.2,<0.4'") from exc
    return meshcat


def _zmq() -> Any:
    """pyzmq (a meshcat dependency)."""
    import zmq

    return zmq


def _shutdown(proc: Any, socket: Any) -> None:
    """Stop a meshcat server subprocess and close our socket to it."""
    try:
        socket.close(linger=0)
    finally:
        if proc is not None:
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=10)
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()


def _typed(item: Any, kind: type, what: str) -> Any:
    if not isinstance(item, kind):
        raise ValueError(f"{what} must be {kind.__name__} instances, got {item!r}")
    return item


def _scale_of(aircraft: Aircraft, scale: float | Mapping[str, float] | None) -> float:
    if scale is None:
        value: Any = DEFAULT_SCALE.get(aircraft.airframe, 1.0)
    elif isinstance(scale, Mapping):
        value = scale.get(aircraft.name, scale.get(aircraft.airframe,
                                                   DEFAULT_SCALE.get(aircraft.airframe, 1.0)))
    else:
        value = scale
    if not isinstance(value, (int, float, np.floating)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"scale of {aircraft.name!r} must be a positive number, got {value!r}")
    return float(value)


def _colours_of(names: Sequence[str],
                colours: Mapping[str, Sequence[float]] | None) -> list[RGB]:
    out: list[RGB] = []
    spare = iter(PALETTE * (1 + len(names) // len(PALETTE)))
    for name in names:
        if colours is not None and name in colours:
            c = tuple(float(v) for v in colours[name])
            if len(c) != 3 or not all(0.0 <= v <= 1.0 for v in c):
                raise ValueError(f"colour of {name!r} must be (r, g, b) in [0, 1], got "
                                 f"{colours[name]!r}")
            out.append(c)  # type: ignore[arg-type]
        elif name in PAPER_COLOURS:
            out.append(PAPER_COLOURS[name])
        else:
            out.append(next(spare))
    if colours is not None:
        unknown = sorted(set(colours) - set(names))
        if unknown:
            raise ValueError(f"colours for unknown aircraft {unknown}; the model has "
                             f"{', '.join(names)}")
    return out


def _marker_size(marker: float | None, zones: Sequence[Zone], targets: Sequence[Target]) -> float:
    if marker is not None:
        if not (math.isfinite(marker) and marker > 0):
            raise ValueError(f"marker_size must be positive, got {marker!r}")
        return float(marker)
    pts = [(z.x - z.radius, z.y - z.radius) for z in zones]
    pts += [(z.x + z.radius, z.y + z.radius) for z in zones]
    pts += [(t.x, t.y) for t in targets]
    if len(pts) < 2:
        return 30.0
    arr = np.asarray(pts)
    extent = float(np.max(arr.max(axis=0) - arr.min(axis=0)))
    return float(np.clip(0.03 * extent, 10.0, 200.0))


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, float))
    return m.reshape(3, 3)


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _css(rgb: Sequence[float]) -> str:
    return "#{:06x}".format(_hex(rgb))


def record_flight(model: mujoco.MjModel, frames: Sequence[np.ndarray], times: Sequence[float],
                  path: str | os.PathLike, *, speed: float = 1.0,
                  **scene_kwargs: Any) -> Path:
    """Write a recorded flight as a self-contained animated HTML file, without a server.

    Args:
        model: the compiled model the states belong to.
        frames: ``qpos`` of each frame.
        times: simulation time of each frame (s), not decreasing.
        path: the HTML file to write.
        speed: playback speed (simulated seconds per second).
        **scene_kwargs: passed to ``SceneView`` (zones, targets, rings, trail_length, scale,
            ...; ``open_server`` is always False).

    Returns:
        The path written.

    Raises:
        ValueError: frames and times of different lengths, no frames, or any error of
            ``SceneView`` / ``SceneView.update``.
    """
    frames = list(frames)
    times = [float(t) for t in times]
    if len(frames) != len(times):
        raise ValueError(f"{len(frames)} frames but {len(times)} times")
    if not frames:
        raise ValueError("no frames to record")
    scene_kwargs["open_server"] = False
    view = SceneView(model, **scene_kwargs)
    try:
        for qpos, t in zip(frames, times):
            view.update(qpos, time=t)
        return view.save_html(path, speed=speed)
    finally:
        view.close()


__all__ = ["DEFAULT_SCALE", "PALETTE", "PAPER_COLOURS", "Ring", "SceneView", "Target", "Zone",
           "record_flight", "threat_colour"]
