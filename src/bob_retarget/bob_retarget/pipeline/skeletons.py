"""Which source joint drives which of Bob's links: mapping files and recognition.

A mapping (YAML, `config/mappings/*.yaml`) names, for each of Bob's 15 links, the
source joint whose *global rotation* drives it (the joint at the start of the
bone: `right_thigh: RightUpLeg`). Optional entries: `ends` (where a bone ends,
used to align Bob's links on the bones: a joint name or `JOINT/end` for its End Site; by
default the next mapped joint down the chain, else the first descendant or End
Site away from the joint), `units`, `up`, `forward`, `tpose_frame`, and
`signature` (joints that must all be present for the mapping to be picked
automatically). Source joints not named are dropped.

Format (every key but `name` and `links` optional):

    name: cmu_mb
    description: CMU, cgspeed's MotionBuilder-friendly BVH (31 joints)
    signature: [Hips, LHipJoint, LeftUpLeg, LeftLeg, LowerBack, Spine1, LeftArm]
    units: cmu          # auto | m | cm | mm | inch | foot | cmu | metres per unit (number)
    up: auto            # auto | x | y | z | -x | -y | -z   (source axis pointing up)
    forward: auto       # auto | same; the axis the character faces at the start of the take
    tpose_frame: auto   # auto | true | false: is frame 0 an added T-pose to drop?
    links:
      pelvis: Hips
      torso: Spine1
      ...
    ends:
      right_foot: RightToeBase

Links a mapping leaves out are estimated (see `ESTIMATED`): a missing torso
follows the pelvis, a missing head the torso, missing feet stay at a neutral
ankle, missing arms hang; pelvis, thighs and shins are required.

Recognition (`recognize`) builds a mapping for a skeleton never seen before,
from topology first and names second, because names alone are ambiguous
(CMU's MotionBuilder files call the clavicle `LeftShoulder`, its 3ds Max files
call the upper arm that). Names only find the ends of the chains: a hand or
wrist, a foot or ankle, a head, and the side (Left/L/l_/_l ...). The rest
follows from the tree: the upper arm and forearm are the two longest bones on
the path to the hand, thigh and shin the two longest on the path to the foot,
the torso is where both arms and the head branch off, the pelvis where both
legs and the torso do.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional, Union

import numpy as np
import yaml

from bob_description.paths import share_path

from .bvh import BvhMotion

SIDES = ("right", "left")
LIMB_LINKS = ("thigh", "shin", "foot", "upper_arm", "forearm", "hand")
BOB_LINKS = ("pelvis", "torso", "head") + tuple(f"{s}_{p}" for s in SIDES for p in LIMB_LINKS)
REQUIRED = ("pelvis", "right_thigh", "right_shin", "left_thigh", "left_shin")
# What stands in for a link the source lacks (its joint angle is then zero).
ESTIMATED = {"torso": "follows the pelvis (chest at zero)", "head": "follows the torso (neck at zero)",
             "foot": "neutral ankle", "upper_arm": "arm hangs", "forearm": "elbow straight",
             "hand": "follows the forearm (Bob's wrist is fixed)"}
UNIT_NAMES = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "foot": 0.3048,
              "cmu": 0.0254 / 0.45}          # CMU: (1/0.45) inch per unit = 0.056444 m
AXIS_NAMES = ("x", "y", "z", "-x", "-y", "-z")


class MappingError(ValueError):
    """A mapping does not fit the skeleton, or no mapping can be found; names the joint."""


@dataclass(frozen=True)
class Mapping:
    name: str
    links: dict[str, str]                       # Bob link -> source joint
    ends: dict[str, str] = field(default_factory=dict)
    description: str = ""
    signature: tuple[str, ...] = ()
    units: Union[str, float] = "auto"
    up: str = "auto"
    forward: str = "auto"
    tpose_frame: Union[str, bool] = "auto"
    source: str = ""                            # file it was read from, or "recognized"

    @property
    def missing(self) -> list[str]:
        return [link for link in BOB_LINKS if link not in self.links]

    def estimated(self) -> dict[str, str]:
        return {link: ESTIMATED[link.split("_", 1)[1] if link.startswith(SIDES) else link]
                for link in self.missing}

    def to_dict(self) -> dict:
        out = {"name": self.name, "description": self.description, "signature": list(self.signature),
               "units": self.units, "up": self.up, "forward": self.forward,
               "tpose_frame": self.tpose_frame, "links": dict(self.links)}
        if self.ends:
            out["ends"] = dict(self.ends)
        return out

    def check(self, motion: BvhMotion) -> None:
        """Every named joint exists, required links are there, and chains are chains."""
        names = set(motion.joint_names)
        for key, table in (("links", self.links), ("ends", self.ends)):
            for link, joint in table.items():
                if link not in BOB_LINKS:
                    raise MappingError(f"mapping {self.name!r}: {key} names {link!r}, not one of Bob's "
                                       f"links {list(BOB_LINKS)}")
                base = joint[:-4] if joint.endswith("/end") else joint
                if base not in names:
                    raise MappingError(f"mapping {self.name!r}: {key}.{link} is joint {base!r}, which "
                                       f"{motion.source} does not have")
        missing = [link for link in REQUIRED if link not in self.links]
        if missing:
            raise MappingError(f"mapping {self.name!r}: required Bob links {missing} are not mapped")
        # A mapped child must sit below its mapped parent in the source tree.
        for link, parent in _BOB_PARENTS.items():
            if link in self.links and parent in self.links:
                j, p = motion.joint_index(self.links[link]), motion.joint_index(self.links[parent])
                if p not in _ancestors(motion, j):
                    raise MappingError(
                        f"mapping {self.name!r}: {link} -> joint {self.links[link]!r} is not below "
                        f"{parent} -> joint {self.links[parent]!r} in the source hierarchy")


_BOB_PARENTS = {"torso": "pelvis", "head": "torso",
                **{f"{s}_thigh": "pelvis" for s in SIDES}, **{f"{s}_shin": f"{s}_thigh" for s in SIDES},
                **{f"{s}_foot": f"{s}_shin" for s in SIDES}, **{f"{s}_upper_arm": "torso" for s in SIDES},
                **{f"{s}_forearm": f"{s}_upper_arm" for s in SIDES},
                **{f"{s}_hand": f"{s}_forearm" for s in SIDES}}


def _ancestors(motion: BvhMotion, j: int) -> list[int]:
    out = []
    p = motion.parents[j]
    while p >= 0:
        out.append(int(p))
        p = motion.parents[p]
    return out


# -- mapping files ------------------------------------------------------------------
def mappings_dir() -> Path:
    return share_path("bob_retarget", "config", "mappings", source_root=Path(__file__).resolve().parent.parent.parent)


def _parse(data: dict, source: str) -> Mapping:
    if not isinstance(data, dict) or "links" not in data or not isinstance(data["links"], dict):
        raise MappingError(f"{source}: a mapping file needs a 'links' table (Bob link: source joint)")
    unknown = set(data) - {"name", "description", "signature", "units", "up", "forward", "tpose_frame",
                           "links", "ends", "family"}
    if unknown:
        raise MappingError(f"{source}: unknown keys {sorted(unknown)}")
    for key in ("up", "forward"):
        value = str(data.get(key, "auto"))
        if value not in AXIS_NAMES + ("auto",):
            raise MappingError(f"{source}: {key} must be auto or one of {AXIS_NAMES}, got {value!r}")
    units = data.get("units", "auto")
    if not (units == "auto" or units in UNIT_NAMES or (isinstance(units, (int, float)) and units > 0)):
        raise MappingError(f"{source}: units must be auto, one of {sorted(UNIT_NAMES)} or a positive "
                           f"number of metres per unit, got {units!r}")
    tpose = data.get("tpose_frame", "auto")
    if tpose not in ("auto", True, False):
        raise MappingError(f"{source}: tpose_frame must be auto, true or false, got {tpose!r}")
    return Mapping(name=str(data.get("name") or Path(source).stem), description=str(data.get("description", "")),
                   links={str(k): str(v) for k, v in data["links"].items()},
                   ends={str(k): str(v) for k, v in (data.get("ends") or {}).items()},
                   signature=tuple(str(s) for s in data.get("signature") or ()), units=units,
                   up=str(data.get("up", "auto")), forward=str(data.get("forward", "auto")),
                   tpose_frame=tpose, source=source)


def load_mapping(name_or_path: Union[str, Path]) -> Mapping:
    """A shipped mapping by name (`cmu_mb`) or a mapping file by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = mappings_dir() / f"{name_or_path}.yaml"
        if not path.exists():
            raise MappingError(f"no mapping {name_or_path!r}: shipped ones are {sorted(shipped_mappings())}")
    if not path.exists():
        raise MappingError(f"mapping file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise MappingError(f"{path}: not YAML ({exc})") from None
    return _parse(data, str(path))


def shipped_mappings() -> dict[str, Path]:
    return {p.stem: p for p in sorted(mappings_dir().glob("*.yaml"))}


# -- recognition ----------------------------------------------------------------------
_PREFIXES = re.compile(r"^(mixamorig\d*|character\d*|bip0*1|biped|def|jnt|j|b|bone|sk|cc_base)(?=[^a-z]|$)")


def _side_and_word(name: str) -> tuple[Optional[str], str]:
    """('left'|'right'|None, the name's remaining word) from names like LeftUpLeg,
    mixamorig:LeftArm, Bip01 L Thigh, thigh_l, L_Wrist, lhand, Character1_RightFoot."""
    s = name.strip()
    s = re.sub(r"([a-z])([A-Z])", r"\1_\2", s).lower()          # camelCase -> camel_case
    s = re.sub(r"[^a-z0-9]+", "_", s).strip("_")
    s = _PREFIXES.sub("", s).strip("_")
    tokens = [t for t in s.split("_") if t]
    side = None
    for i, t in enumerate(tokens):
        if t in ("left", "l", "lf", "lft"):
            side, tokens = "left", tokens[:i] + tokens[i + 1:]
            break
        if t in ("right", "r", "rt", "rgt"):
            side, tokens = "right", tokens[:i] + tokens[i + 1:]
            break
    word = "".join(tokens)
    if side is None and len(word) > 2 and word[0] in "lr" and word[1:] in _ALL_WORDS:
        side, word = ("left" if word[0] == "l" else "right"), word[1:]   # lhand, rFoot
    return side, word


_HAND_WORDS = {"hand", "wrist"}
_FOOT_WORDS = {"foot", "ankle"}
_HEAD_WORDS = {"head"}
_ALL_WORDS = _HAND_WORDS | _FOOT_WORDS | _HEAD_WORDS | {"arm", "forearm", "shoulder", "leg", "upleg",
                                                         "thigh", "knee", "hip", "toe", "collar", "elbow"}


def _path(motion: BvhMotion, top: int, bottom: int) -> list[int]:
    """Joints from `top` down to `bottom` (both included); `top` must be an ancestor."""
    chain = [bottom]
    while chain[-1] != top:
        p = int(motion.parents[chain[-1]])
        if p < 0:
            raise MappingError(f"joint {motion.joint_names[bottom]!r} is not below {motion.joint_names[top]!r}")
        chain.append(p)
    return chain[::-1]


def _last_two_bones(motion: BvhMotion, chain: list[int], lengths: np.ndarray) -> tuple[int, int]:
    """Start joints of the last two real bones of a chain ending at its last joint
    (upper arm and forearm above a hand, thigh and shin above a foot); `lengths`:
    each joint's distance from its parent (`BvhMotion.bone_lengths`).

    Zero-length bones (CMU's LHipJoint -> LeftUpLeg sits at the hip) and twist or
    roll helpers (LeftForeArmRoll) are skipped; "the two longest bones" would not
    do, CMU's clavicle is longer than its forearm.
    """
    starts = []
    for a, b in zip(chain[:-1], chain[1:]):
        helper = any(w in motion.joint_names[b].lower() for w in ("roll", "twist"))
        if lengths[b] > 1e-6 and not helper:
            starts.append(a)
    if len(starts) < 2:
        raise MappingError(f"the chain {[motion.joint_names[j] for j in chain]} has fewer than two bones")
    return starts[-2], starts[-1]


def _common_ancestor(motion: BvhMotion, joints: list[int]) -> int:
    sets = [[j] + _ancestors(motion, j) for j in joints]
    for a in sets[0]:
        if all(a in s for s in sets[1:]):
            return a
    raise MappingError(f"joints {[motion.joint_names[j] for j in joints]} share no ancestor")


def recognize(motion: BvhMotion) -> Mapping:
    """Build a mapping for an unknown skeleton from its names and tree (see the module doc)."""
    found: dict[tuple[Optional[str], str], int] = {}
    for j, name in enumerate(motion.joint_names):
        side, word = _side_and_word(name)
        for kind, words in (("hand", _HAND_WORDS), ("foot", _FOOT_WORDS), ("head", _HEAD_WORDS)):
            if word in words:
                key = (side if kind != "head" else None, kind)
                # The hand/foot closest to the root wins: CMU-Max has LeftWrist above
                # lhand, SMPL L_Ankle above L_Foot (a toe).
                if key not in found or len(_ancestors(motion, j)) < len(_ancestors(motion, found[key])):
                    found[key] = j
    need = [(s, k) for s in SIDES for k in ("foot",)]
    lacking = [f"{s} {k}" for s, k in need if (s, k) not in found]
    if lacking:
        raise MappingError(f"{motion.source}: unknown skeleton, no mapping fits and recognition found no "
                           f"{' or '.join(lacking)} joint (joints: {', '.join(motion.joint_names[:12])}"
                           f"{' ...' if motion.num_joints > 12 else ''}); write a mapping file "
                           f"(see bob_retarget.pipeline.skeletons)")
    lengths = motion.bone_lengths()       # as the motion has them: translation channels win
    links: dict[str, str] = {}
    feet = {s: found[(s, "foot")] for s in SIDES}
    hands = {s: found[(s, "hand")] for s in SIDES if (s, "hand") in found}
    head = found.get((None, "head"))
    upper = [hands[s] for s in hands] + ([head] if head is not None else [])
    torso = _common_ancestor(motion, upper) if len(upper) >= 2 else None
    pelvis = _common_ancestor(motion, list(feet.values()) + ([torso] if torso is not None else []))
    if torso == pelvis:
        torso = None
    links["pelvis"] = motion.joint_names[pelvis]
    if torso is not None:
        links["torso"] = motion.joint_names[torso]
    if head is not None and torso is not None:
        links["head"] = motion.joint_names[head]
    for s in SIDES:
        thigh, shin = _last_two_bones(motion, _path(motion, pelvis, feet[s]), lengths)
        links[f"{s}_thigh"], links[f"{s}_shin"] = motion.joint_names[thigh], motion.joint_names[shin]
        links[f"{s}_foot"] = motion.joint_names[feet[s]]
        if s in hands and torso is not None:
            upper_arm, forearm = _last_two_bones(motion, _path(motion, torso, hands[s]), lengths)
            links[f"{s}_upper_arm"] = motion.joint_names[upper_arm]
            links[f"{s}_forearm"] = motion.joint_names[forearm]
            links[f"{s}_hand"] = motion.joint_names[hands[s]]
    mapping = Mapping(name="recognized", links=links, description=f"recognized from {Path(motion.source).name}",
                      source="recognized")
    mapping.check(motion)
    return mapping


def resolve_mapping(motion: BvhMotion, mapping: Union[None, str, Path, Mapping] = None) -> Mapping:
    """The mapping to use: the one given, else a shipped one whose signature the
    skeleton has (the most specific first), else one recognized from the skeleton."""
    if isinstance(mapping, Mapping):
        chosen = mapping
    elif mapping:
        chosen = load_mapping(mapping)
    else:
        names = set(motion.joint_names)
        candidates = [m for m in (load_mapping(p) for p in shipped_mappings().values())
                      if m.signature and set(m.signature) <= names]
        candidates.sort(key=lambda m: -len(m.signature))
        chosen = candidates[0] if candidates else recognize(motion)
    chosen.check(motion)
    return chosen


def with_overrides(mapping: Mapping, **kw) -> Mapping:
    return replace(mapping, **{k: v for k, v in kw.items() if v is not None})
