"""Policy checkpoints: weights as safetensors (no pickle, ever) plus JSON metadata.

A checkpoint folder holds
  policy.safetensors   the actor-critic's tensors (normaliser included)
  policy.json          what is needed to use it and to trust it: observation and
                       action layout, clip and task, network shape, training
                       command, seed, samples, wall-clock, metrics, code version
  history.json         the training history (`training.history`, one row per PPO
                       iteration, the last 200), kept out of policy.json so that
                       what an app loads stays small; read back on resuming
  optimizer.safetensors  Adam's moments, to resume training (not needed to run it)
A run folder may also keep snapshots, copies of its checkpoint for learning curves
(`keep_snapshot`, `run.snapshot_every_samples`): OUT/snapshots/samples_NNNNNNNNN/
with policy.json, policy.safetensors and any discriminator, no optimizer.
Loading checks the metadata against what the caller expects (observation size,
Bob's joints) and refuses a mismatch with a clear error.
"""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Optional

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

FORMAT_VERSION = 1
WEIGHTS, META, OPTIMIZER = "policy.safetensors", "policy.json", "optimizer.safetensors"
HISTORY = "history.json"
DISCRIMINATOR = "discriminator.safetensors"   # an adversarial prior's (bob_policy.adversarial)


SNAPSHOTS = "snapshots"
SNAPSHOT = re.compile(r"samples_(\d{9,})")


class CheckpointError(ValueError):
    """A checkpoint that is missing, corrupt, or made for something else."""


def code_version() -> str:
    try:
        root = Path(__file__).resolve().parents[4]
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _atomic_write(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)         # mkstemp makes 0600; checkpoints are shared files
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def save_checkpoint(folder: Path, model: torch.nn.Module, meta: dict,
                    optimizer: Optional[torch.optim.Optimizer] = None) -> Path:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().contiguous().clone() for k, v in model.state_dict().items()}
    _atomic_write(folder / WEIGHTS, lambda p: save_file(tensors, p))
    if optimizer is not None:
        state = optimizer.state_dict()
        flat = {f"{i}.{k}": (v if torch.is_tensor(v) else torch.tensor(v)).contiguous()
                for i, s in state["state"].items() for k, v in s.items()}
        groups = json.dumps(state["param_groups"])
        _atomic_write(folder / OPTIMIZER, lambda p: save_file(flat, p, metadata={"param_groups": groups}))
    write_meta(folder, {"format_version": FORMAT_VERSION, "code_version": code_version(), **meta})
    return folder


def write_meta(folder: Path, meta: dict) -> None:
    """policy.json, with `training.history` written to history.json beside it (one row a
    line) instead; a folder whose metadata has no history keeps no stale history file."""
    folder = Path(folder)
    training = meta.get("training")
    history = training.get("history") if isinstance(training, dict) else None
    if history is not None:
        meta = {**meta, "training": {k: v for k, v in training.items() if k != "history"}}
        text = "[\n" + ",\n".join(json.dumps(row) for row in history) + "\n]\n" if history else "[]\n"
        _atomic_write(folder / HISTORY, lambda p: Path(p).write_text(text))
    elif (folder / HISTORY).exists():
        (folder / HISTORY).unlink()
    _atomic_write(folder / META, lambda p: Path(p).write_text(json.dumps(meta, indent=2) + "\n"))


def read_meta(folder: Path) -> dict:
    folder = Path(folder)
    path = folder / META
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {folder} (missing {META})")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{path}: corrupt metadata ({exc})") from None
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format version {meta.get('format_version')}, expected {FORMAT_VERSION}")
    return meta


def read_history(folder: Path) -> list[dict]:
    """The training history of a checkpoint: history.json, or for a checkpoint written
    before that file existed, `training.history` in its policy.json ([] if neither)."""
    path = Path(folder) / HISTORY
    if not path.exists():
        return list(read_meta(folder).get("training", {}).get("history", []))
    try:
        rows = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{path}: corrupt training history ({exc})") from None
    if not isinstance(rows, list) or not all(isinstance(row, dict) for row in rows):
        raise CheckpointError(f"{path}: training history is not a list of rows")
    return rows


def save_module(folder: Path, name: str, module: torch.nn.Module) -> None:
    """Another network of the checkpoint (a discriminator) beside the policy, no pickle."""
    tensors = {k: v.detach().contiguous().clone() for k, v in module.state_dict().items()}
    _atomic_write(Path(folder) / name, lambda p: save_file(tensors, p))


def load_module(module: torch.nn.Module, folder: Path, name: str) -> None:
    tensors = load_weights(folder, name)
    try:
        module.load_state_dict(tensors, strict=True)
    except RuntimeError as exc:
        raise CheckpointError(f"{Path(folder) / name}: does not fit this network ({str(exc)[:200]})") from None


def load_weights(folder: Path, name: str = WEIGHTS) -> dict[str, torch.Tensor]:
    path = Path(folder) / name
    if not path.exists():
        raise CheckpointError(f"no weights at {path}")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(f"{path}: corrupt weights ({exc})") from None


def check_compatible(meta: dict, num_obs: int, joint_names: list[str], where: str) -> None:
    obs = meta.get("observation", {}).get("size")
    if obs != num_obs:
        raise CheckpointError(f"{where}: policy expects {obs} observations, this environment gives {num_obs}")
    joints = meta.get("action", {}).get("joint_names")
    if joints != list(joint_names):
        n = len(joints) if joints else 0
        raise CheckpointError(f"{where}: policy was trained for {n} joints {joints[:3] if joints else []}..., "
                              f"Bob has {len(joint_names)}")


def load_into(model: torch.nn.Module, folder: Path) -> None:
    tensors = load_weights(folder)
    try:
        model.load_state_dict(tensors, strict=True)
    except RuntimeError as exc:
        raise CheckpointError(f"{folder}: weights do not fit the network ({str(exc).splitlines()[0]})") from None


def load_optimizer(optimizer: torch.optim.Optimizer, folder: Path) -> bool:
    path = Path(folder) / OPTIMIZER
    if not path.exists():
        return False
    from safetensors import safe_open
    with safe_open(str(path), framework="pt") as f:
        groups = json.loads(f.metadata()["param_groups"])
        state: dict = {}
        for key in f.keys():
            i, name = key.split(".", 1)
            state.setdefault(int(i), {})[name] = f.get_tensor(key)
    current = optimizer.state_dict()["param_groups"]
    if len(groups) != len(current):
        # Saved with fewer groups (one, before the critic got a rate of its own): the same
        # parameters in the same order, split as now, each keeping its moments.
        if [i for g in groups for i in g["params"]] != [i for g in current for i in g["params"]]:
            raise CheckpointError(f"{path}: optimizer state for {len(groups)} parameter groups, "
                                  f"this trainer has {len(current)} with other parameters")
        saved = {k: v for k, v in groups[0].items() if k != "params"}
        groups = [{**saved, **{k: v for k, v in g.items() if k not in saved}, "params": g["params"]}
                  for g in current]
    try:
        optimizer.load_state_dict({"state": state, "param_groups": groups})
    except (ValueError, KeyError) as exc:
        raise CheckpointError(f"{path}: optimizer state does not fit this trainer ({exc})") from None
    return True


def warm_start(model: torch.nn.Module, folder: Path, num_obs: int, joint_names: list[str],
               action: Optional[dict] = None) -> int:
    """Initialise `model` from another policy of the same shape that sees a prefix of
    its observations (an imitation policy under a strike policy: the task's numbers
    are appended). The extra inputs start with zero weights and unit statistics, so
    the warm-started policy acts exactly as its source until it learns to use them.
    `action` ({"mode", "action_scale"}: the new run's) must be the source's: the same
    numbers mean other PD targets under another mode or scale. Returns the source's
    observation count."""
    meta = read_meta(folder)
    src_obs = meta.get("observation", {}).get("size")
    if not isinstance(src_obs, int) or src_obs > num_obs:
        raise CheckpointError(f"{folder}: a policy of {src_obs} observations cannot start one of {num_obs}")
    check_compatible(meta, src_obs, joint_names, str(folder))
    if action is not None:
        src = meta.get("action", {})
        theirs = (src.get("mode", "residual"), src.get("action_scale"))
        ours = (action.get("mode", "residual"), action.get("action_scale"))
        if theirs[0] != ours[0] or not (isinstance(theirs[1], (int, float)) and math.isclose(theirs[1], ours[1])):
            raise CheckpointError(f"{folder}: its actions are {theirs[0]} at scale {theirs[1]}, this run's are "
                                  f"{ours[0]} at scale {ours[1]}: its outputs would mean other PD targets here")
    tensors = load_weights(folder)
    own = model.state_dict()
    for key, value in own.items():
        src = tensors.get(key)
        if src is None:
            raise CheckpointError(f"{folder}: no tensor {key!r}; not a policy of this network")
        if src.shape == value.shape:
            own[key] = src
        elif key in ("normalizer.mean", "normalizer.var") and src.shape == (src_obs,):
            own[key] = torch.cat([src, value[src_obs:]])
        elif key.endswith(".0.weight") and src.shape == (value.shape[0], src_obs):
            own[key] = torch.cat([src, torch.zeros(value.shape[0], num_obs - src_obs)], dim=1)
        else:
            raise CheckpointError(f"{folder}: {key} is {tuple(src.shape)}, this network needs {tuple(value.shape)}")
    model.load_state_dict(own, strict=True)
    return src_obs


def snapshots(run: Path) -> dict[int, Path]:
    """A run folder's complete snapshots by samples (a snapshot's policy.json is copied last)."""
    root = Path(run) / SNAPSHOTS
    found = {}
    for p in sorted(root.iterdir()) if root.is_dir() else []:
        m = SNAPSHOT.fullmatch(p.name)
        if m and (p / META).exists():
            found[int(m.group(1))] = p
    return found


def keep_snapshot(run: Path, samples: int, every: float) -> Optional[Path]:
    """After a checkpoint save: copy OUT/latest to OUT/snapshots/samples_NNNNNNNNN/ (policy.json,
    policy.safetensors and a discriminator; not the optimizer) where it is the first saved at or
    past a multiple of `every` samples that has no snapshot yet; `every` <= 0: never. Written
    to a temporary folder, then renamed: a snapshot folder is whole or absent. Returns it or None."""
    if not every or every <= 0 or samples < every:
        return None
    taken = snapshots(run)
    if taken and int(samples // every) <= int(max(taken) // every):
        return None
    latest, root = Path(run) / "latest", Path(run) / SNAPSHOTS
    root.mkdir(parents=True, exist_ok=True)
    target = root / f"samples_{int(samples):09d}"
    tmp = Path(tempfile.mkdtemp(dir=root, prefix=f".{target.name}."))
    try:
        for name in (WEIGHTS, DISCRIMINATOR, META):        # policy.json last
            if (latest / name).exists():
                shutil.copy2(latest / name, tmp / name)
        os.chmod(tmp, 0o755)
        if target.exists():                                # a half-kept one of an interrupted run
            shutil.rmtree(target)
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return target
