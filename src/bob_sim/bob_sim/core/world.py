"""Bob's MuJoCo world: his model (from bob_description) plus floor, lights and a target.

World settings are data (config/world.yaml -> WorldConfig); nothing here is tuned
in code.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import mujoco
import yaml

from bob_description.model import default_mjcf_path
from bob_description.paths import share_path

FLOOR_GEOM = "floor"
TARGET_BODY = "target"
TARGET_GEOM = "target"


@dataclass(frozen=True)
class PhysicsConfig:
    timestep: float = 1.0 / 240.0
    control_rate: float = 30.0
    integrator: str = "implicitfast"
    iterations: int = 20
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)

    @property
    def substeps(self) -> int:
        n = round(1.0 / (self.control_rate * self.timestep))
        if n < 1 or abs(n * self.timestep * self.control_rate - 1.0) > 1e-6:
            raise ValueError(f"control period 1/{self.control_rate} s is not a whole number of "
                             f"{self.timestep} s physics steps")
        return n


@dataclass(frozen=True)
class FallConfig:
    allowed_contacts: tuple[str, ...] = ("right_foot", "left_foot")
    min_pelvis_height: float = 0.3


@dataclass(frozen=True)
class StrikeConfig:
    default_min_speed: float = 1.5
    limbs: dict = field(default_factory=lambda: {"right_foot": ["right_foot"], "right_hand": ["right_hand"]})
    forbidden: tuple[str, ...] = ("pelvis", "torso", "head")


@dataclass(frozen=True)
class WorldConfig:
    physics: PhysicsConfig = PhysicsConfig()
    fall: FallConfig = FallConfig()
    strike: StrikeConfig = StrikeConfig()
    floor_size: float = 60.0
    floor_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    render_width: int = 640
    render_height: int = 480

    @classmethod
    def load(cls, path: Optional[Path] = None) -> "WorldConfig":
        data = yaml.safe_load(Path(path or default_world_config()).read_text()) or {}
        phys = data.get("physics", {})
        floor = data.get("floor", {})
        fall = data.get("fall", {})
        strike = data.get("strike", {})
        render = data.get("render", {})
        return cls(
            physics=PhysicsConfig(timestep=float(phys.get("timestep", 1 / 240)),
                                  control_rate=float(phys.get("control_rate", 30.0)),
                                  integrator=str(phys.get("integrator", "implicitfast")),
                                  iterations=int(phys.get("iterations", 20)),
                                  gravity=tuple(phys.get("gravity", (0, 0, -9.81)))),
            fall=FallConfig(allowed_contacts=tuple(fall.get("allowed_contacts", ("right_foot", "left_foot"))),
                            min_pelvis_height=float(fall.get("min_pelvis_height", 0.3))),
            strike=StrikeConfig(default_min_speed=float(strike.get("default_min_speed", 1.5)),
                                limbs={k: list(v) for k, v in strike.get("limbs", {}).items()} or
                                StrikeConfig().limbs,
                                forbidden=tuple(strike.get("forbidden", ("pelvis", "torso", "head")))),
            floor_size=float(floor.get("size", 60.0)),
            floor_friction=tuple(floor.get("friction", (1.0, 0.005, 0.0001))),
            render_width=int(render.get("width", 640)), render_height=int(render.get("height", 480)))


def default_world_config() -> Path:
    return share_path("bob_sim", "config", "world.yaml", source_root=Path(__file__).resolve().parent.parent.parent)


def build_world(config: WorldConfig, mjcf: Optional[Path] = None) -> mujoco.MjModel:
    return world_spec(config, mjcf).compile()


def world_spec(config: WorldConfig, mjcf: Optional[Path] = None) -> mujoco.MjSpec:
    """The world as an editable MjSpec (training adds its sensors before compiling)."""
    spec = mujoco.MjSpec.from_file(str(mjcf or default_mjcf_path()))
    opt = spec.option
    opt.timestep = config.physics.timestep
    opt.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                      "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                      "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                      "rk4": mujoco.mjtIntegrator.mjINT_RK4}[config.physics.integrator]
    opt.iterations = config.physics.iterations
    opt.gravity = config.physics.gravity

    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                           rgb1=[0.82, 0.84, 0.86], rgb2=[0.72, 0.74, 0.77])
    mat = spec.add_material(name="floor", texrepeat=[1, 1], texuniform=True, reflectance=0.05)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    # The floor touches Bob (his geoms have contype 1) but nothing else.
    spec.worldbody.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE,
                            size=[config.floor_size, config.floor_size, 0.1], material="floor",
                            contype=0, conaffinity=1, friction=config.floor_friction, group=0)
    spec.worldbody.add_light(name="sun", pos=[0, 0, 6], dir=[0.2, 0.3, -1],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=[0.7, 0.7, 0.7], castshadow=1)
    # Strike/reach target: a mocap sphere that collides with nothing; hits are
    # measured geometrically (mj_geomDistance), not by contact forces.
    target = spec.worldbody.add_body(name=TARGET_BODY, mocap=True, pos=[0, 0, -10])
    target.add_geom(name=TARGET_GEOM, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.2, 0, 0],
                    contype=0, conaffinity=0, rgba=[0.9, 0.2, 0.2, 0.5], group=2)
    spec.visual.global_.offwidth = max(config.render_width, 640)
    spec.visual.global_.offheight = max(config.render_height, 480)
    return spec
