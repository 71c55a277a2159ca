"""The self-contained HTML export of a recorded scene: meshcat's static page with the drawing
commands inlined, and the recorded frames as one meshcat ``set_animation`` command (aircraft
poses, labels, rings, zone colours, target states and the trail pieces)."""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hut_mj.viewer.items import (RGB, RING_COLOUR, THREAT_HIGH, THREAT_LOW, Target, Zone,
                                 _zone_opacity, threat_colour)
from hut_mj.viewer.meshes import _line_object
from hut_mj.viewer.three import _ROOT, _hex, _meshcat, _set_object, _set_property

_MAX_TRAIL_CHUNKS = 120  # trail pieces per aircraft in the recorded animation


@dataclass(frozen=True)
class _Recording:
    """What a ``SceneView`` recorded, as its animation and legend need it.

    Attributes:
        names, colours: the aircraft and their team colours, in model order.
        times: simulation time of each frame (s).
        positions, quaternions: per frame, the aircraft positions (n x 3) and unit quaternions
            (n x 4, w x y z).
        label_lifts: height of each aircraft's label above it (m); None without labels.
        ring_leaders: index of each ring's leader aircraft.
        zones, zone_changes: the zones and their recorded (time, threats) changes.
        targets, target_changes: the targets and their recorded (time, destroyed flags)
            changes.
        trail_length: frames a trail piece stays visible; None: the whole flight.
    """

    names: Sequence[str]
    colours: Sequence[RGB]
    times: Sequence[float]
    positions: Sequence[np.ndarray]
    quaternions: Sequence[np.ndarray]
    label_lifts: Sequence[float] | None
    ring_leaders: Sequence[int]
    zones: Sequence[Zone]
    zone_changes: Sequence[tuple[float, tuple[float, ...]]]
    targets: Sequence[Target]
    target_changes: Sequence[tuple[float, tuple[bool, ...]]]
    trail_length: int | None


def _animation(recording: _Recording, speed: float, repetitions: int,
               play: bool) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The recording as meshcat commands: the trail pieces (``set_object``, then their final
    visibility) and the lowered ``set_animation`` command of all the clips.

    Args:
        recording: at least two frames, the last later than the first.
        speed: simulated seconds per second of animation.
        repetitions: times the animation plays.
        play: start playing on load.

    Returns:
        The trail-piece commands and the animation command.
    """
    from meshcat.animation import Animation, AnimationClip
    from meshcat.commands import SetAnimation
    from meshcat.path import Path as MeshcatPath

    r = recording
    t0 = r.times[0]
    times = [(t - t0) / speed for t in r.times]
    end = times[-1]
    pos = np.stack(r.positions)     # (F, n, 3)
    quat = np.stack(r.quaternions)  # (F, n, 4) w x y z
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

    for i, name in enumerate(r.names):
        keys(f"{_ROOT}/aircraft/{name}", "position", "vector3", times, pos[:, i].tolist())
        keys(f"{_ROOT}/aircraft/{name}", "quaternion", "quaternion", times,
             quat[:, i][:, [1, 2, 3, 0]].tolist())
        if r.label_lifts is not None:
            lp = np.stack([p[i] + np.array([0.0, 0.0, r.label_lifts[i]]) for p in pos])
            keys(f"{_ROOT}/labels/{name}", "position", "vector3", times, lp.tolist())
    for i, leader in enumerate(r.ring_leaders):
        keys(f"{_ROOT}/rings/{i}", "position", "vector3", times, pos[:, leader].tolist())
    if r.zone_changes:
        zt, zv = _change_keys(r.zone_changes, tuple(z.threat for z in r.zones), t0, speed, end)
        for i, zone in enumerate(r.zones):
            colours = [list(threat_colour(v[i])) for v in zv]
            keys(f"{_ROOT}/zones/{i}/volume/<object>", "material.color", "color", zt, colours)
            keys(f"{_ROOT}/zones/{i}/volume/<object>", "material.opacity", "number", zt,
                 [_zone_opacity(zone.kind, v[i]) for v in zv])
            keys(f"{_ROOT}/zones/{i}/edge/<object>", "material.color", "color", zt, colours)
    if r.target_changes:
        tt, tv = _change_keys(r.target_changes, tuple(t.destroyed for t in r.targets), t0, speed,
                              end)
        for i in range(len(r.targets)):
            keys(f"{_ROOT}/targets/{i}/alive", "visible", "boolean", tt,
                 [not v[i] for v in tv])
            keys(f"{_ROOT}/targets/{i}/destroyed", "visible", "boolean", tt,
                 [bool(v[i]) for v in tv])
    # trails: the path cut into pieces, each shown from the time the aircraft has flown
    # it until it is trail_length frames old
    frames = len(times)
    step = max(1, math.ceil((frames - 1) / _MAX_TRAIL_CHUNKS))
    chunks: list[dict[str, Any]] = []
    for i, name in enumerate(r.names):
        for k, s in enumerate(range(0, frames - 1, step)):
            e = min(s + step, frames - 1)
            path = f"{_ROOT}/trails/{name}/{k}"
            chunks.append(_set_object(path, _line_object(pos[s:e + 1, i], r.colours[i],
                                                         path)))
            ts, vs = [0.0], [False]
            if times[e] > 0:
                ts.append(times[e])
                vs.append(True)
            else:
                vs[0] = True
            if r.trail_length is not None and e + r.trail_length < frames:
                ts.append(times[e + r.trail_length])
                vs.append(False)
            if ts[-1] < end:
                ts.append(end)
                vs.append(vs[-1])
            keys(path, "visible", "boolean", ts, vs)
            chunks.append(_set_property(path, "visible", vs[-1]))
    return chunks, SetAnimation(anim, play=play, repetitions=repetitions).lower()


def _change_keys(changes: Sequence[tuple[float, tuple[Any, ...]]], initial: tuple[Any, ...],
                 t0: float, speed: float, end: float) -> tuple[list[float], list[tuple[Any, ...]]]:
    """Key times (s of animation, within [0, end]) and values of recorded (time, values)
    changes, the last held to ``end``; before the first change, ``initial`` from 0."""
    times = [min(max((t - t0) / speed, 0.0), end) for t, _ in changes] + [end]
    values = [v for _, v in changes] + [changes[-1][1]]
    if times[0] > 0:
        times.insert(0, 0.0)
        values.insert(0, initial)
    return times, values


def _legend(recording: _Recording) -> str:
    """The legend over the page: team colours, threat colours, ring, recorded span."""
    r = recording
    rows = "".join(
        f'<div><span class="sw" style="background:{_css(c)}"></span>{html.escape(n)}</div>'
        for n, c in zip(r.names, r.colours))
    shapes = {"radar": "radar dome", "sam": "SAM cylinder"}
    kinds = " / ".join(shapes[k] for k in sorted({z.kind for z in r.zones}))
    if kinds:
        rows += ('<div><span class="sw" style="background:linear-gradient(90deg,'
                 f'{_css(THREAT_LOW)},{_css(THREAT_HIGH)})"></span>threat 0 &rarr; 1 '
                 f'({kinds})</div>')
    if r.ring_leaders:
        rows += (f'<div><span class="sw" style="background:{_css(RING_COLOUR)}"></span>'
                 'ring</div>')
    span = (f"{r.times[-1] - r.times[0]:.1f} s recorded, {len(r.times)} frames"
            if r.times else "no frames recorded")
    return f'<div id="hut-legend"><b>hut-mj</b> &middot; {span}{rows}</div>'


def _css(rgb: Sequence[float]) -> str:
    return "#{:06x}".format(_hex(rgb))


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
