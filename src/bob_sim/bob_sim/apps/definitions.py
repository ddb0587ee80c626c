"""Bob's apps, each defined once as data: which nodes, with which parameters.

Both the ROS 2 launch files (launch/app_*.launch.py, via bob_sim.apps.launch_support)
and the project's own runner (`./bob launch APP`, bob_sim.apps.runner, for machines
where `launch` is not installed) build the running graph from these definitions.
"""
from __future__ import annotations

import json
import math
import subprocess
from dataclasses import dataclass, field
from typing import Callable

from ..core.navigation import NavigateRules

TRUE = ("1", "true", "yes", "on")


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    parameters: dict = field(default_factory=dict)
    required: bool = False      # the app ends when this node exits


@dataclass(frozen=True)
class AppArg:
    name: str
    default: str
    description: str


# The nodes of an app that subscribe to /bob/state: the simulator waits for each of them.
LISTENERS = ("policy_node", "recorder_node", "script_node")


@dataclass(frozen=True)
class App:
    name: str
    description: str
    arguments: tuple[AppArg, ...]
    build: Callable[[dict[str, str]], list[NodeSpec]]

    def resolve(self, given: dict[str, str]) -> dict[str, str]:
        known = {a.name for a in self.arguments}
        unknown = sorted(set(given) - known)
        if unknown:
            raise ValueError(f"app {self.name}: unknown arguments {unknown}; known: {sorted(known)}")
        return {a.name: given.get(a.name, a.default) for a in self.arguments}

    def nodes(self, given: dict[str, str]) -> list[NodeSpec]:
        nodes = self.build(self.resolve(given))
        # The simulator starts once the app's own listeners are up, by name (bob_sim.nodes.sim_node).
        sim = next((n for n in nodes if n.executable == "sim_node"), None)
        if sim is not None:
            sim.parameters["wait_for"] = ",".join(n.name for n in nodes if n.executable in LISTENERS)
            recorder = next((n for n in nodes if n.executable == "recorder_node"), None)
            if recorder is not None and sim.parameters.get("mode") == "lockstep":
                # Lock-step waits for the recorder's StepDone too, so the bag takes in every step (outside
                # the loop, a recorder slower than a long run fell behind until its queues dropped states).
                recorder.parameters["step_done"] = True
                waits = [n for n in str(sim.parameters.get("wait_for_done", "")).split(",") if n]
                sim.parameters["wait_for_done"] = ",".join(waits + [recorder.name])
                # ... and for it to be seen on /bob/events, where the first SKILL_CHANGED comes at the
                # first step: at load 7 it was once matched on /bob/state alone then, and the bag lacked it.
                sim.parameters["wait_for_events"] = recorder.name
        return nodes



COMMON = (
    AppArg("mode", "lockstep", "lockstep (one control step per command, reproducible) or realtime"),
    AppArg("duration", "0", "simulated seconds before the app ends; 0 runs until stopped"),
    AppArg("record", "", "bag folder to record the app's topics into; empty: no recording"),
    AppArg("storage", "sqlite3", "the bag's storage: sqlite3 (survives a killed run) or mcap (what Foxglove "
                                 "opens and Jazzy's and Kilted's `ros2 bag` write by default)"),
    AppArg("record_queue", "1000", "messages the recorder queues per topic; where nothing waits for it (real "
                                   "time) it drops the oldest past that, and counts the states it missed"),
    AppArg("rviz", "false", "start RViz with Bob's configuration (needs a ROS 2 distribution)"),
    AppArg("viewer", "false", "serve a live 3D view with controls in the browser (bob_viewer; prints its URL)"),
    AppArg("viewer_port", "8080", "the viewer's HTTP port (the next free one if taken)"),
    AppArg("world_config", "", "world YAML (default: bob_sim's config/world.yaml)"),
)


def _common_nodes(args: dict[str, str], sim_params: dict) -> list[NodeSpec]:
    recording = bool(args["record"])
    sim_params = {"mode": args["mode"], "duration": float(args["duration"]),
                  "world_config": args["world_config"],
                  "min_subscribers": 2 if recording else 1, **sim_params}
    nodes = [NodeSpec("bob_sim", "sim_node", "bob_sim", sim_params, required=True)]
    if recording:
        from ..bags.bag import STORAGES
        if args["storage"] not in STORAGES:
            raise ValueError(f"storage:={args['storage']}: use one of {list(STORAGES)}")
        queue = int(args["record_queue"]) if args["record_queue"].isdigit() else 0
        if queue < 1:
            raise ValueError(f"record_queue:={args['record_queue']}: a whole number of messages >= 1")
        nodes.append(NodeSpec("bob_sim", "recorder_node", "bob_recorder",
                              {"output": args["record"], "storage": args["storage"], "queue_depth": queue}))
    if args["rviz"].lower() in TRUE:
        nodes.append(NodeSpec("rviz2", "rviz2", "rviz2", {"__rviz_config": "bob_description/rviz/bob.rviz"}))
    if args["viewer"].lower() in TRUE:
        nodes.append(NodeSpec("bob_viewer", "viewer_node", "bob_viewer", {"port": _port(args["viewer_port"])}))
    return nodes


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise ValueError(f"viewer_port:={text}: a TCP port, 0-65535 (0: any free one)")
    return port


def _number(args: dict[str, str], name: str, what: str, low: float = 0.0, low_included: bool = True) -> float:
    """A launch argument read as a finite number >= `low` (> `low`), or a ValueError
    naming it: `recover_after_fall:=soon: a number of seconds >= 0`."""
    try:
        value = float(args[name])
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and (value >= low if low_included else value > low)):
        raise ValueError(f"{name}:={args[name]}: a number of {what} {'>=' if low_included else '>'} {low:g}")
    return value


def _script_arg(example: str, what: str) -> AppArg:
    return AppArg("script", "", f"scripted run: {what} at simulated times (a name in bob_sim's config/scripts/, "
                                f"e.g. {example}, or a YAML path); empty: none")


STATS_ARG = AppArg("stats", "", "file the policy node writes its latency statistics to (JSON) when it exits")


def _playback(args: dict[str, str]) -> list[NodeSpec]:
    nodes = _common_nodes(args, {"reference_clip": args["clip"], "root_mode": args["root_mode"],
                                 "reset_mode": "clip"})
    nodes.append(NodeSpec("bob_policy", "policy_node", "bob_policy",
                          {"controller": "clip_tracking", "clip": args["clip"]}))
    return nodes


PLAYBACK = App(
    name="playback",
    description="Bob tracks a reference clip with PD control (root carried on the clip's path), "
                "the clip shown beside him as a ghost.",
    arguments=COMMON + (
        AppArg("clip", "walk", "reference clip: a shipped clip's name or a .clip.npz path"),
        AppArg("root_mode", "reference", "reference (root held on the clip's path), fixed, or free"),
    ),
    build=_playback,
)


def ask_policy_package(question: str, **args) -> dict:
    """bob_policy's answer to `question` about an app's arguments (bob_policy.nodes.app_plan):
    the clip the policy node will start on, or a ValueError with the reason it would
    refuse them. Asked of its `app_plan` executable, found by package name as its node
    is: bob_sim does not import bob_policy (the package above it)."""
    from .runner import executable
    exe = executable(NodeSpec("bob_policy", "app_plan", "app_plan"))
    out = subprocess.run([str(exe), question, json.dumps(args)], capture_output=True, text=True)
    if out.returncode == 2:
        raise ValueError(out.stderr.strip())
    if out.returncode != 0:
        raise ValueError(f"{exe} {question} failed (exit {out.returncode}): {out.stderr.strip()[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _imitation(args: dict[str, str]) -> list[NodeSpec]:
    clip = ask_policy_package("imitation", policy=args["policy"])["reference_clip"]
    nodes = _common_nodes(args, {"reference_clip": clip, "root_mode": "free", "reset_mode": "clip"})
    nodes.append(NodeSpec("bob_policy", "policy_node", "bob_policy",
                          {"controller": "policy", "policy": args["policy"]}))
    return nodes


IMITATION = App(
    name="imitation",
    description="A trained imitation policy drives Bob in full physics (root free), "
                "its reference clip shown beside him as a ghost.",
    arguments=COMMON + (
        AppArg("policy", "walk", "a shipped policy's name (src/bob_policy/policies/) or a checkpoint folder"),
    ),
    build=_imitation,
)


def _strike(args: dict[str, str]) -> list[NodeSpec]:
    # The initial skill's reference clip, resolved as the policy node will resolve it.
    clip = ask_policy_package("strike", policy_set=args["policy_set"], initial_skill=args["initial_skill"],
                              prior=args["prior"])["reference_clip"]
    # A clip-tracking stand-in has no balance of its own: its root is carried while it
    # runs; a trained policy runs in full physics (the simulator's root_mode `skill`).
    root_mode = "skill" if args["root_mode"] == "auto" else args["root_mode"]
    nodes = _common_nodes(args, {"reference_clip": clip, "root_mode": root_mode, "reset_mode": "clip",
                                 **_scripted(args)})
    nodes.append(NodeSpec("bob_policy", "policy_node", "bob_policy",
                          {"controller": "skills", "policy_set": args["policy_set"],
                           "initial_skill": args["initial_skill"], "prior": args["prior"],
                           "world_config": args["world_config"],
                           "stats_file": args["stats"], "handover": root_mode == "skill"}))
    return nodes + _script_node(args)


def _scripted(args: dict[str, str]) -> dict:
    """The simulator's waits in an app with a policy node and maybe a script node.
    Lock-step waits for the policy node, the recorder and the script node: none misses a
    step. Each step it also waits for the script node to be done with the state, so
    scripted selections and goals land on the same step in every run."""
    script = bool(args["script"])
    return {"min_subscribers": 1 + bool(args["record"]) + script, "wait_for_done": "bob_script" if script else ""}


def _script_node(args: dict[str, str]) -> list[NodeSpec]:
    return [NodeSpec("bob_sim", "script_node", "bob_script", {"script": args["script"]})] if args["script"] else []


STRIKE = App(
    name="strike",
    description="Bob switches skills on /skill_select and strikes targets from /task_goal with a policy set "
                "(trained policies, or clip-tracking stand-ins until they exist); optionally scripted.",
    arguments=COMMON + (
        AppArg("policy_set", "strike", "policy set: a name in bob_policy's config/policy_sets/ or a YAML path"),
        AppArg("initial_skill", "", "skill to start with (default: the policy set's `initial`)"),
        AppArg("prior", "", "for a policy set with a prior (strike_anywhere): its walk-and-strike prior, a "
                            "checkpoint folder or a shipped policy's name (default: the set's)"),
        AppArg("root_mode", "auto", "free (full physics), reference (root carried on the running skill's "
                                    "reference), or auto: carried while a clip-tracking stand-in runs, "
                                    "free physics while a trained policy does"),
        _script_arg("strike_demo", "selections and targets"),
        STATS_ARG,
    ),
    build=_strike,
)


def _styles(args: dict[str, str]) -> list[NodeSpec]:
    recover = _number(args, "recover_after_fall", "seconds")
    # Refused here, before a node starts, when the policy's skill set is not the app's.
    clip = ask_policy_package("styles", policy=args["policy"], skill_set=args["skill_set"],
                              initial_skill=args["initial_skill"], recover_after_fall=recover)["reference_clip"]
    nodes = _common_nodes(args, {"reference_clip": clip, "root_mode": "free", "reset_mode": "clip",
                                 **_scripted(args)})
    nodes.append(NodeSpec("bob_policy", "policy_node", "bob_policy",
                          {"controller": "styles", "policy": args["policy"], "skill_set": args["skill_set"],
                           "initial_skill": args["initial_skill"], "recover_after_fall": recover,
                           "world_config": args["world_config"], "stats_file": args["stats"]}))
    return nodes + _script_node(args)


STYLES = App(
    name="styles",
    description="One multi-skill policy drives Bob in full physics; /skill_select (name, index or one-hot) "
                "chooses the skill by the one-hot it feeds the network (walk styles, acrobatics); optionally "
                "scripted.",
    arguments=COMMON + (
        AppArg("policy", "walk_styles", "a shipped multi-skill policy's name (src/bob_policy/policies/) or a "
                                        "checkpoint folder; its skill set must be the app's"),
        AppArg("skill_set", "walk_styles", "the skills and the one-hot's order: a name in bob_sim's "
                                           "config/skill_sets/ or a YAML path"),
        AppArg("initial_skill", "", "skill to start with (default: the skill set's first)"),
        AppArg("recover_after_fall", "2.0", "simulated s Bob lies fallen before he is put back on his feet "
                                            "on the initial skill (0: never)"),
        _script_arg("styles_demo", "selections"),
        STATS_ARG,
    ),
    build=_styles,
)


def _navigate(args: dict[str, str]) -> list[NodeSpec]:
    recover = _number(args, "recover_after_fall", "seconds")
    reach = _number(args, "max_goal_distance", "metres", low_included=False)
    # Refused here, before a node starts, when the folder is not a complete navigate policy.
    plan = ask_policy_package("navigate", policy=args["policy"], initial_skill=args["initial_skill"])
    clip, folder = plan["reference_clip"], plan["folder"]
    if args["script"]:
        from ..core.script import Script
        Script.load(args["script"])         # a bad script is refused (ScriptError: a ValueError) before any node starts
    # No reference to follow: the start clip is where Bob starts (and recovers), never a ghost.
    nodes = _common_nodes(args, {"reference_clip": clip, "root_mode": "free", "reset_mode": "clip",
                                 "publish_reference": False, "navigate_max_distance": reach, **_scripted(args)})
    nodes.append(NodeSpec("bob_policy", "policy_node", "bob_policy",
                          {"controller": "navigate", "policy": folder,
                           "initial_skill": args["initial_skill"], "recover_after_fall": recover,
                           "stats_file": args["stats"]}))
    return nodes + _script_node(args)


NAVIGATE = App(
    name="navigate",
    description="A prior policy (AMP or APP) walks Bob to NAVIGATE goals on /task_goal (frames world and bob) in "
                "full physics: SUCCESS, TIMEOUT and FALL per goal, the goal a marker; optionally scripted.",
    arguments=COMMON + (
        AppArg("policy", "", "a navigate policy: a checkpoint folder or a shipped one's name; empty: the shipped "
                             "default (navigate_app or navigate_amp, src/bob_policy/policies/)"),
        AppArg("initial_skill", "", "the skill of the policy's dataset whose clip Bob starts on (default: stand, "
                                    "else the dataset's first)"),
        AppArg("max_goal_distance", f"{NavigateRules.max_distance:g}",
               "m from Bob's pelvis: a goal farther away (or off the floor) is REJECTED"),
        AppArg("recover_after_fall", "2.0", "simulated s Bob lies fallen before he is put back on his feet where "
                                            "he fell (0: never)"),
        _script_arg("navigate_demo", "navigate goals"),
        STATS_ARG,
    ),
    build=_navigate,
)

APPS: dict[str, App] = {app.name: app for app in (PLAYBACK, IMITATION, STRIKE, STYLES, NAVIGATE)}


def parse_launch_args(items: list[str]) -> dict[str, str]:
    """`name:=value` pairs, as `ros2 launch` takes them."""
    out = {}
    for item in items:
        if ":=" not in item:
            raise ValueError(f"launch arguments are name:=value, got {item!r}")
        k, v = item.split(":=", 1)
        out[k] = v
    return out
