"""The page: a viser server that draws Bob, his ghost and the markers, with the controls.

ROS-free. The live node (bob_viewer.viewer_node) and bag playback (bob_viewer.playback)
hand it frames (bob_viewer.scene.Frame); the controls call a `Controls` (the node: topics
and services), never anything of their own, so what the page sends goes the way any
client's input goes (and is recorded, evaluated and refused the same way). The page does
not check what the user types beyond reading numbers: a NaN target or an unknown skill
is the graph's to refuse, and its REJECTED event shows in the page.

The status line (an element with id `bob-status`, its `data-t` the sim time drawn)
changes with every frame drawn: the browser check reads it.
"""
from __future__ import annotations

import html
import math
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable, Optional, Protocol

import numpy as np
import viser

from .config import ViewerConfig
from .scene import HIDDEN, KINDS, Frame, MarkerShape, marker_shape, place, robot_batches, root_link, unit_mesh

GHOST_PREFIX = "reference/"
# bob_interfaces/msg/TaskEvent's types by number (a test holds them to the message).
EVENT_NAMES = {1: "HIT", 2: "SUCCESS", 3: "FALL", 4: "RESET", 5: "REJECTED", 6: "TIMEOUT", 7: "SKILL_CHANGED",
               8: "GOAL_SET", 9: "FAILED", 10: "RESPAWN"}
LIMBS = ("right_foot", "left_foot", "right_hand", "left_hand")
GOAL_KINDS = {"strike target": "strike", "navigation goal": "navigate", "clear the goal": "clear"}
CLICK_MODES = ("fills the position", "sends the goal", "does nothing")


@dataclass(frozen=True)
class GoalRequest:
    kind: str                   # strike | navigate | clear
    position: tuple             # x, y, z as typed (NaN stays NaN: the simulator refuses it)
    radius: float
    limb: str
    timeout: float


class Controls(Protocol):
    def select_skill(self, name: str) -> None: ...
    def send_goal(self, goal: GoalRequest) -> None: ...
    def reset(self) -> None: ...


def parse_position(text: str) -> tuple[float, float, float]:
    """'x y z' (or comma-separated) as three floats; 'nan' and 'inf' read as such."""
    parts = text.replace(",", " ").split()
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise ValueError(f"position {text!r}: three numbers, x y z in metres (world frame)")
    return values


def floor_point(origin, direction) -> Optional[tuple[float, float]]:
    """Where a ray from the camera meets the floor (z = 0); None if it does not."""
    oz, dz = float(origin[2]), float(direction[2])
    if dz >= -1e-9 or oz <= 0:
        return None
    s = -oz / dz
    return float(origin[0] + s * direction[0]), float(origin[1] + s * direction[1])


class Page:
    """The viewer's page. `controls` None: a page to look at only (bag playback)."""

    def __init__(self, config: ViewerConfig, host: str = "127.0.0.1", port: int = 8080,
                 controls: Optional[Controls] = None, title: str = "Bob"):
        self.config = config
        self.controls = controls
        self.server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        self.port = self.server.get_port()
        self.url = f"http://{'localhost' if host in ('0.0.0.0', '') else host}:{self.port}"
        self._lock = threading.Lock()
        self._events: deque[str] = deque(maxlen=config.events)
        self._batches = []
        self._handles: dict[tuple[str, str], object] = {}     # (robot, kind) -> batched mesh
        self._markers: dict[tuple, tuple[MarkerShape, object]] = {}
        self._meshes = {kind: unit_mesh(kind) for kind in KINDS}
        self._skill_buttons: list = []
        self._latest: Optional[Frame] = None
        self._sent: deque[float] = deque(maxlen=64)
        self.frames_drawn = 0
        self.skill = ""
        # Following Bob moves the world under the cameras, not the cameras (each page's user
        # orbits his own): every scene node hangs under /world, shifted by -`shift`.
        self.shift = np.zeros(2)
        self._look: Optional[np.ndarray] = None
        self._root = "pelvis"
        self._build_scene()
        self._build_gui()

    # -- building ------------------------------------------------------------------
    def _build_scene(self) -> None:
        c, scene = self.config, self.server.scene
        scene.set_up_direction("+z")
        self.server.gui.configure_theme(show_share_button=False, control_width="medium")
        cam = self.server.initial_camera
        cam.position, cam.look_at = tuple(c.camera_position), tuple(c.camera_look_at)
        cam.up, cam.fov = (0.0, 0.0, 1.0), math.radians(c.camera_fov_deg)
        self._world = scene.add_frame("/world", show_axes=False)
        scene.add_grid("/world/floor", width=c.floor_size, height=c.floor_size, plane="xy", cell_size=0.5,
                       section_size=1.0, infinite_grid=True, plane_color=(226, 229, 233), plane_opacity=1.0,
                       shadow_opacity=0.2)
        if self.controls is not None:
            scene.on_click()(self._on_floor_click)

    def _build_gui(self) -> None:
        gui = self.server.gui
        self._status = gui.add_html(self._status_html(None))
        if self.controls is not None:
            with gui.add_folder("Skill") as self._skills_folder:
                self._skills_note = gui.add_markdown("*waiting for the policy node's skills ...*")
                self._skill_text = gui.add_text("by name", "")
                gui.add_button("select by name").on_click(lambda _: self._select(self._skill_text.value))
            with gui.add_folder("Goal"):
                c = self.config
                self._goal_kind = gui.add_dropdown("goal", tuple(GOAL_KINDS), initial_value="strike target")
                self._limb = gui.add_dropdown("limb", LIMBS, initial_value=LIMBS[0])
                self._position = gui.add_text("position", f"0.6 0.0 {c.strike_height:g}",
                                              hint="x y z in metres, world frame; clicking the floor fills it")
                self._radius = gui.add_number("radius", c.strike_radius, min=0.0, step=0.05)
                self._timeout = gui.add_number("timeout", c.goal_timeout, min=0.0, step=0.5,
                                               hint="s of simulated time; 0: none")
                self._click_mode = gui.add_dropdown("floor click", CLICK_MODES, initial_value=CLICK_MODES[0])
                gui.add_button("send goal").on_click(lambda _: self._send_goal())
            with gui.add_folder("Run"):
                gui.add_button("reset Bob").on_click(lambda _: self._call(self.controls.reset))
        with gui.add_folder("View"):
            self._show_bob = gui.add_checkbox("Bob", True)
            self._show_ghost = gui.add_checkbox("ghost", True, hint="the reference the running skill imitates")
            for box in (self._show_bob, self._show_ghost):
                box.on_update(lambda _: self._set_visible())
            self._follow_bob = gui.add_checkbox("follow Bob", True, hint="keep Bob in the middle of the view")
            self._freeze = gui.add_checkbox("freeze", False, hint="hold the view on this frame; the app runs on")
            self._freeze.on_update(lambda _: self._unfreeze())
        with gui.add_folder("Events"):
            self._events_html = gui.add_html(self._events_markup())

    def set_robot(self, urdf: str) -> None:
        """(Re)build Bob and the ghost from a URDF (a new /robot_description)."""
        batches, self._root = robot_batches(urdf), root_link(urdf)
        with self.server.atomic():
            for handle in self._handles.values():
                handle.remove()
            self._handles.clear()
            for robot, prefix in (("bob", ""), ("ghost", GHOST_PREFIX)):
                for b in batches:
                    verts, faces = self._meshes[b.kind]
                    n = len(b.links)
                    ghost = robot == "ghost"
                    self._handles[(robot, b.kind)] = self.server.scene.add_batched_meshes_simple(
                        f"/world/{robot}/{b.kind}", verts, faces,
                        batched_wxyzs=np.tile((1.0, 0.0, 0.0, 0.0), (n, 1)),
                        batched_positions=np.tile(HIDDEN, (n, 1)), batched_scales=b.scales,
                        batched_colors=np.tile(self.config.ghost_rgb, (n, 1)) if ghost else b.colors,
                        opacity=self.config.ghost_opacity if ghost else None, lod="off",
                        cast_shadow=not ghost, receive_shadow=not ghost,
                        visible=(self._show_ghost if ghost else self._show_bob).value)
        self._batches = batches
        if self._latest is not None:
            self.show(self._latest)

    def set_skills(self, names: list[str], note: str = "") -> None:
        """The running policy set's skills as buttons (none: `note` says why)."""
        if self.controls is None:
            return
        with self.server.atomic():
            for b in self._skill_buttons:
                b.remove()
            self._skill_buttons = []
            self._skills_note.content = note or ("" if names else "*no skills*")
            with self._skills_folder:
                for i, name in enumerate(names):
                    button = self.server.gui.add_button(name, order=self._skills_note.order + 0.01 * (i + 1))
                    button.on_click(lambda _, n=name: self._select(n))
                    self._skill_buttons.append(button)

    # -- frames --------------------------------------------------------------------
    def show(self, frame: Frame) -> bool:
        """Draw a frame (unless frozen); False when it was not drawn."""
        self._latest = frame
        if self._freeze.value or not self._batches:
            return False
        with self.server.atomic():
            for robot, prefix in (("bob", ""), ("ghost", GHOST_PREFIX)):
                if robot == "ghost" and not self._show_ghost.value:
                    continue
                for b, (positions, orientations) in zip(self._batches, place(self._batches, frame.poses, prefix)):
                    handle = self._handles[(robot, b.kind)]
                    handle.batched_positions = positions
                    handle.batched_wxyzs = orientations
            self._show_markers(frame)
            self._follow(frame)
            now = time.monotonic()
            self._sent.append(now)
            self.frames_drawn += 1
            self._status.content = self._status_html(frame.t)
        self.server.flush()
        return True

    def _show_markers(self, frame: Frame) -> None:
        shapes = {key: marker_shape(mk, frame.poses) for key, mk in frame.markers.items()}
        shapes = {k: s for k, s in shapes.items() if s is not None}
        for key in list(self._markers):
            shape, handle = self._markers[key]
            if key not in shapes or shapes[key].look != shape.look:
                handle.remove()
                del self._markers[key]
        for key, shape in shapes.items():
            if key in self._markers:
                old, handle = self._markers[key]
                if (old.position, old.wxyz) != (shape.position, shape.wxyz):
                    handle.position, handle.wxyz = shape.position, shape.wxyz
                self._markers[key] = (shape, handle)
                continue
            verts, faces = self._meshes[shape.kind]
            handle = self.server.scene.add_mesh_simple(
                f"/world/markers/{key[0] or '_'}/{key[1]}", verts, faces, color=shape.rgb,
                opacity=shape.opacity if shape.opacity < 1.0 else None, scale=shape.scale,
                position=shape.position, wxyz=shape.wxyz, cast_shadow=False)
            self._markers[key] = (shape, handle)

    def _follow(self, frame: Frame) -> None:
        """Keep Bob in view, smoothed as `./bob view` does: the world moves under the
        cameras by where he is, so whatever angle a user orbited to stays."""
        root = frame.poses.get(self._root)
        if root is None or not self._follow_bob.value:
            return
        target = root[:2, 3]
        self._look = target.copy() if self._look is None else 0.7 * self._look + 0.3 * target
        if float(np.abs(self._look - self.shift).max()) > 1e-3:
            self.shift = self._look.copy()
            self._world.position = (-self.shift[0], -self.shift[1], 0.0)

    def _status_html(self, t: Optional[float]) -> str:
        if t is None:
            text, data = "waiting for /robot_description and /tf ...", ""
        else:
            rate = self.rate()
            text = (f"t {t:.3f} s" + (f" &middot; skill {html.escape(self.skill)}" if self.skill else "")
                    + (f" &middot; {rate:.0f} frames/s" if rate else ""))
            data = f' data-t="{t:.6f}"'
            data += ' data-shift="{:.4f} {:.4f}"'.format(*self.shift)
        return f'<div style="padding: 0 0.75em; font-size: 0.9em"><b>Bob</b> <span id="bob-status"{data}>{text}</span></div>'

    def rate(self) -> float:
        """Frames drawn a second, over the last second."""
        now = time.monotonic()
        recent = [s for s in self._sent if now - s <= 1.0]
        return (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 2 else 0.0

    def _set_visible(self) -> None:
        with self.server.atomic():
            for (robot, _), handle in self._handles.items():
                handle.visible = (self._show_ghost if robot == "ghost" else self._show_bob).value
            if self._show_ghost.value and self._latest is not None:
                self.show(self._latest)        # the ghost is not moved while hidden
        self.server.flush()

    def _unfreeze(self) -> None:
        if not self._freeze.value and self._latest is not None:
            self.show(self._latest)

    # -- events --------------------------------------------------------------------
    def add_event(self, t: float, kind: str, text: str) -> None:
        """An event of the run (HIT, FALL, REJECTED and why ...), newest first."""
        self._add_line(f'<code>{t:7.2f}</code> <b>{html.escape(kind)}</b> {html.escape(text)}')

    def note(self, text: str) -> None:
        """The page's own message (a form it could not read, a service that did not answer)."""
        self._add_line(f"<i>page:</i> {html.escape(text)}")

    def clear_events(self) -> None:
        with self._lock:
            self._events.clear()
            self._events_html.content = self._events_markup()

    def _add_line(self, line: str) -> None:
        with self._lock:
            self._events.appendleft(line)
            self._events_html.content = self._events_markup()

    def _events_markup(self) -> str:
        lines = "".join(f"<div>{line}</div>" for line in self._events) or "<div><i>none yet</i></div>"
        return f'<div id="bob-events" style="padding: 0 0.75em; font-size: 0.85em">{lines}</div>'

    # -- controls ------------------------------------------------------------------
    def _call(self, action: Callable, *args) -> None:
        try:
            action(*args)
        except Exception as exc:      # a closed node, a bad value rclpy refuses: say so, keep the page
            self.note(f"not sent: {exc}")

    def _select(self, name: str) -> None:
        self._call(self.controls.select_skill, name.strip())

    def goal_request(self) -> GoalRequest:
        kind = GOAL_KINDS[self._goal_kind.value]
        return GoalRequest(kind, parse_position(self._position.value) if kind != "clear" else (0.0, 0.0, 0.0),
                           float(self._radius.value), self._limb.value, float(self._timeout.value))

    def _send_goal(self) -> None:
        try:
            goal = self.goal_request()
        except ValueError as exc:
            self.note(str(exc))
            return
        self._call(self.controls.send_goal, goal)

    def _on_floor_click(self, event) -> None:
        if self._click_mode.value == CLICK_MODES[2]:
            return
        hit = floor_point(event.ray_origin, event.ray_direction)
        if hit is None:
            return
        hit = (hit[0] + self.shift[0], hit[1] + self.shift[1])     # the view's floor -> the world's
        c = self.config
        navigate = GOAL_KINDS[self._goal_kind.value] == "navigate"
        self._position.value = f"{hit[0]:.2f} {hit[1]:.2f} {0.0 if navigate else c.strike_height:g}"
        if navigate and abs(self._radius.value - c.strike_radius) < 1e-9:
            self._radius.value = c.navigate_radius
        if self._click_mode.value == CLICK_MODES[1]:
            self._send_goal()

    def close(self) -> None:
        self.server.stop()


