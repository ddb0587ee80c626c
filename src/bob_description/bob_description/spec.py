"""Bob's body specification: config/bob.yaml read into typed, validated dataclasses.

This is the single source of truth for Bob's model; `urdf.py` and `mjcf.py` only
translate it. Left links are mirrored from right ones here, so the two outputs
can never disagree about symmetry.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import yaml

from .paths import share_path

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
        "-x": (-1.0, 0.0, 0.0), "-y": (0.0, -1.0, 0.0), "-z": (0.0, 0.0, -1.0)}
SHAPES = {"capsule", "sphere", "box"}


class SpecError(ValueError):
    """The body specification is inconsistent; the message names the link."""


@dataclass(frozen=True)
class Hinge:
    name: str                      # e.g. "right_hip_y"
    axis: tuple[float, float, float]
    axis_name: str                 # "x", "y", "z", "-y", ...
    range: tuple[float, float]     # radians


@dataclass(frozen=True)
class PDGains:
    kp: float                      # N m / rad
    kd: float                      # N m s / rad
    torque: float                  # N m, actuator force limit


@dataclass(frozen=True)
class Shape:
    type: str                      # capsule | sphere | box
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)    # sphere/box centre
    frm: tuple[float, float, float] = (0.0, 0.0, 0.0)    # capsule end points
    to: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    half: tuple[float, float, float] = (0.0, 0.0, 0.0)   # box half sizes


@dataclass(frozen=True)
class Link:
    name: str
    parent: Optional[str]
    joint_name: Optional[str]      # None for the floating base
    joint_pos: tuple[float, float, float]
    fixed: bool
    hinges: tuple[Hinge, ...]
    pd: Optional[PDGains]
    mass: float
    material: str
    shapes: tuple[Shape, ...]


@dataclass(frozen=True)
class BobSpec:
    name: str
    links: tuple[Link, ...]
    materials: dict[str, tuple[float, float, float, float]]
    armature: float
    damping: float
    friction: tuple[float, float, float]
    total_mass_check: tuple[float, float]
    source: str = ""
    _by_name: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def hinges(self) -> list[Hinge]:
        """Actuated hinges in canonical order (link order, then hinge order)."""
        return [h for link in self.links for h in link.hinges]

    @property
    def joint_names(self) -> list[str]:
        return [h.name for h in self.hinges]

    @property
    def link_names(self) -> list[str]:
        return [link.name for link in self.links]

    @property
    def total_mass(self) -> float:
        return sum(link.mass for link in self.links)

    def link(self, name: str) -> Link:
        if not self._by_name:
            self._by_name.update({link.name: link for link in self.links})
        try:
            return self._by_name[name]
        except KeyError:
            raise SpecError(f"no link named {name!r}; links: {self.link_names}") from None


def default_spec_path() -> Path:
    return share_path("bob_description", "config", "bob.yaml", source_root=Path(__file__).resolve().parent.parent)


def load_spec(path: Optional[Path] = None) -> BobSpec:
    path = Path(path) if path else default_spec_path()
    data = yaml.safe_load(path.read_text())
    return parse_spec(data, source=str(path))


def _vec(value, n: int, where: str) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise SpecError(f"{where}: expected {n} numbers, got {value!r}")
    out = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise SpecError(f"{where}: non-finite value in {value!r}")
    return out


def _parse_link(raw: dict) -> Link:
    name = raw.get("name")
    if not name:
        raise SpecError(f"a link has no name: {raw!r}")
    joint = raw.get("joint") or {}
    parent = raw.get("parent")
    if parent is not None and not joint.get("name"):
        raise SpecError(f"link {name}: a child link needs joint.name")
    fixed = bool(joint.get("fixed", False))
    hinges = []
    for i, h in enumerate(raw.get("hinges") or []):
        axis_name = str(h.get("axis"))
        if axis_name not in AXES:
            raise SpecError(f"link {name}: hinge {i} axis {axis_name!r} not in {sorted(AXES)}")
        lo, hi = _vec(h.get("range"), 2, f"link {name} hinge {axis_name} range")
        if not lo < hi:
            raise SpecError(f"link {name}: hinge {axis_name} range {lo}..{hi} is empty")
        # One-hinge joints (knees, elbows) keep the joint's name; three-hinge joints
        # name each hinge by its axis: right_hip_y, right_hip_x, right_hip_z.
        n_hinges = len(raw.get("hinges") or [])
        hname = joint["name"] if n_hinges == 1 else f"{joint['name']}_{axis_name.lstrip('-')}"
        hinges.append(Hinge(name=hname, axis=AXES[axis_name],
                            axis_name=axis_name, range=(math.radians(lo), math.radians(hi))))
    if parent is not None and not fixed and not hinges:
        raise SpecError(f"link {name}: joint {joint['name']} is neither fixed nor has hinges")
    if fixed and hinges:
        raise SpecError(f"link {name}: a fixed joint cannot have hinges")
    pd = None
    if hinges:
        if "pd" not in raw:
            raise SpecError(f"link {name}: actuated joint needs pd gains")
        pd = PDGains(float(raw["pd"]["kp"]), float(raw["pd"]["kd"]), float(raw["pd"]["torque"]))
    shapes = []
    for s in raw.get("shapes") or []:
        kind = s.get("type")
        if kind not in SHAPES:
            raise SpecError(f"link {name}: shape type {kind!r} not in {sorted(SHAPES)}")
        where = f"link {name} {kind}"
        if kind == "capsule":
            shapes.append(Shape(kind, frm=_vec(s["from"], 3, where), to=_vec(s["to"], 3, where),
                                radius=float(s["radius"])))
        elif kind == "sphere":
            shapes.append(Shape(kind, pos=_vec(s["pos"], 3, where), radius=float(s["radius"])))
        else:
            shapes.append(Shape(kind, pos=_vec(s["pos"], 3, where), half=_vec(s["half"], 3, where)))
    if not shapes:
        raise SpecError(f"link {name}: needs at least one shape")
    mass = float(raw.get("mass", 0.0))
    if not mass > 0:
        raise SpecError(f"link {name}: mass must be positive, got {mass}")
    return Link(name=name, parent=parent, joint_name=joint.get("name"),
                joint_pos=_vec(joint.get("pos", [0, 0, 0]), 3, f"link {name} joint pos"),
                fixed=fixed, hinges=tuple(hinges), pd=pd, mass=mass,
                material=raw.get("material", "skin"), shapes=tuple(shapes))


def _mirror_vec(v: tuple) -> tuple:
    return (v[0], -v[1], v[2])


def _mirror_link(link: Link, src: str, dst: str) -> Link:
    """Reflect a link through the sagittal (xz) plane.

    Under y -> -y a rotation about x or z reverses sense, about y it keeps it,
    so ranges about x and z are negated and swapped.
    """
    def rename(n):
        return dst + n[len(src):] if n and n.startswith(src) else n

    hinges = []
    for h in link.hinges:
        lo, hi = h.range
        flips = h.axis_name.lstrip("-") in ("x", "z")
        hinges.append(replace(h, name=rename(h.name), range=(-hi, -lo) if flips else (lo, hi)))
    shapes = tuple(replace(s, pos=_mirror_vec(s.pos), frm=_mirror_vec(s.frm), to=_mirror_vec(s.to))
                   for s in link.shapes)
    return replace(link, name=rename(link.name), parent=rename(link.parent),
                   joint_name=rename(link.joint_name), joint_pos=_mirror_vec(link.joint_pos),
                   hinges=tuple(hinges), shapes=shapes)


def parse_spec(data: dict, source: str = "<dict>") -> BobSpec:
    links = [_parse_link(raw) for raw in data.get("links") or []]
    mirror = data.get("mirror")
    if mirror:
        src, dst = mirror["from"], mirror["to"]
        links += [_mirror_link(link, src, dst) for link in links if link.name.startswith(src)]
    names = [link.name for link in links]
    if len(set(names)) != len(names):
        raise SpecError(f"duplicate link names in {names}")
    roots = [link for link in links if link.parent is None]
    if len(roots) != 1 or links[0].parent is not None:
        raise SpecError("exactly one root link (parent: null) is needed, and it must come first")
    seen = set()
    for link in links:
        if link.parent is not None and link.parent not in seen:
            raise SpecError(f"link {link.name}: parent {link.parent!r} must be listed before it")
        seen.add(link.name)
    # Canonical order is file order with mirrored links appended: with legs listed
    # before arms this is DeepMimic's joint order (chest, neck, right leg, right
    # arm, left leg, left arm), so its clips map joint for joint.
    ordered = links
    materials = {k: _vec(v, 4, f"material {k}") for k, v in (data.get("materials") or {}).items()}
    for link in ordered:
        if link.material not in materials:
            raise SpecError(f"link {link.name}: unknown material {link.material!r}")
    d = data.get("defaults") or {}
    return BobSpec(name=data.get("name", "bob"), links=tuple(ordered), materials=materials,
                   armature=float(d.get("armature", 0.0)), damping=float(d.get("damping", 0.0)),
                   friction=_vec(d.get("friction", [1.0, 0.005, 0.0001]), 3, "defaults.friction"),
                   total_mass_check=_vec(data.get("total_mass_check", [0, 1e9]), 2, "total_mass_check"),
                   source=source)
