"""three.js's JSON object format and meshcat's wire commands: deterministic object builders,
matrices, the ``set_object`` / ``set_transform`` / ``set_property`` commands and the scene
tree meshcat's server keeps of them."""

from __future__ import annotations

import math
import uuid
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

_ROOT = "/meshcat"
_UUID_NAMESPACE = uuid.UUID("6c0a51d6-5d0e-4a36-9b1e-0d4c3f0a7e11")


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


def _meshcat() -> Any:
    try:
        with warnings.catch_warnings():  # meshcat 0.3 imports pyzmq's deprecated ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("hut_mj.viewer needs meshcat: pip install 'meshcat>=0.3.2,<0.4'") from exc
    return meshcat
