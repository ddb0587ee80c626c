"""Run an app's nodes as processes, as `ros2 launch` would, where `launch` is missing.

    ./bob launch playback duration:=5 record:=runs/walk/bag

Each node is its installed executable (install/<pkg>/lib/<pkg>/<exe>) with its
parameters in a generated params file and its output prefixed by its name. The
app ends when a required node exits (the simulator, after `duration`), on Ctrl-C,
or when the runner itself gets SIGTERM (`kill PID`, what a process manager sends)
or SIGHUP (its terminal closed): each node then gets SIGINT and is waited for
(the recorder last, so its bag holds every node's last messages, then closes)
and, if one lingers, SIGTERM and SIGKILL. The nodes run in sessions of their own
(a Ctrl-C in the terminal reaches the runner alone), so the runner passes every
stop on; it exits 128 + the signal's number after a signal.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from .definitions import APPS, NodeSpec, parse_launch_args


class LaunchError(RuntimeError):
    pass


class Stopped(Exception):
    """The runner was asked to stop by a signal (SIGINT comes as KeyboardInterrupt)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_stopped(signum, _frame) -> None:
    raise Stopped(signum)


# Nodes stopped after the others, once those are gone: the recorder takes their last messages,
# given up to STOPPED_LAST_GRACE s for it (it may run seconds behind on a loaded machine).
STOPPED_LAST = ("recorder_node",)
STOPPED_LAST_GRACE = 65.0


def executable(spec: NodeSpec) -> Path:
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix
        prefix = get_package_prefix(spec.package)
    except (ImportError, LookupError, ValueError) as exc:
        if spec.package == "rviz2":
            raise LaunchError("rviz2 is not installed here (no ROS 2 distribution); record the run and "
                              "draw it with `./bob view BAG`") from None
        raise LaunchError(f"package {spec.package} is not built: run `make setup` ({exc})") from None
    path = Path(prefix) / "lib" / spec.package / spec.executable
    if not path.exists():
        raise LaunchError(f"no executable {path}")
    return path


@dataclass
class Running:
    spec: NodeSpec
    process: subprocess.Popen
    thread: threading.Thread


def _pump(name: str, stream, sink) -> None:
    for line in iter(stream.readline, ""):
        sink.write(f"[{name}] {line}")
        sink.flush()
    stream.close()


def run_app(name: str, args: dict[str, str], log=sys.stderr, grace: float = 10.0) -> int:
    """Run an app to its end; return 0 when every required node exited cleanly."""
    if name not in APPS:
        raise LaunchError(f"unknown app {name!r}; apps: {sorted(APPS)}")
    specs = APPS[name].nodes(args)
    paths = [executable(s) for s in specs]
    tmp = tempfile.TemporaryDirectory(prefix="bob-launch-")
    running: list[Running] = []
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # SIGTERM and SIGHUP stop the app as Ctrl-C does (signal handlers can only be set on
    # the main thread: run on another, as the tests do, the caller stops it).
    handled = threading.current_thread() is threading.main_thread()
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)} if handled else {}
    for s in previous:
        if s != signal.SIGINT:
            signal.signal(s, _raise_stopped)
    try:
        for spec, path in zip(specs, paths):
            params_file = Path(tmp.name) / f"{spec.name}.yaml"
            params_file.write_text(yaml.safe_dump({spec.name: {"ros__parameters": spec.parameters}}))
            cmd = [str(path), "--ros-args", "-r", f"__node:={spec.name}", "--params-file", str(params_file)]
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                    start_new_session=True)
            thread = threading.Thread(target=_pump, args=(spec.name, proc.stdout, log), daemon=True)
            thread.start()
            running.append(Running(spec, proc, thread))
            log.write(f"[launch] started {spec.name} (pid {proc.pid})\n")
        status = 0
        while True:
            exited = [r for r in running if r.process.poll() is not None]
            failed = [r for r in exited if r.process.returncode != 0]
            if failed:
                for r in failed:
                    log.write(f"[launch] {r.spec.name} exited with code {r.process.returncode}\n")
                status = 1
                break
            if any(r.spec.required for r in exited):
                break
            time.sleep(0.05)
    except KeyboardInterrupt:
        status = 128 + signal.SIGINT
        log.write("[launch] SIGINT: stopping the nodes\n")
    except Stopped as stop:
        status = 128 + stop.signum
        log.write(f"[launch] {stop}: stopping the nodes\n")
    finally:
        # Stopping is not cut short by another signal: a second one is noted and ignored.
        for s in previous:
            signal.signal(s, lambda signum, _f: log.write(f"[launch] {signal.Signals(signum).name} "
                                                          "while stopping: still stopping\n"))
        try:
            first = [r for r in running if r.spec.executable not in STOPPED_LAST]
            _stop(first, grace, log)
            _stop([r for r in running if r not in first], max(grace, STOPPED_LAST_GRACE), log)
            for r in running:
                r.thread.join(timeout=1.0)
            tmp.cleanup()
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
    return status


def _stop(running: list[Running], grace: float, log) -> None:
    """SIGINT to each node, then SIGTERM and SIGKILL to those that linger; waits for them."""
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 3.0), (signal.SIGKILL, 1.0)):
        alive = [r for r in running if r.process.poll() is None]
        if not alive:
            break
        for r in alive:
            try:
                os.killpg(r.process.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline and any(r.process.poll() is None for r in alive):
            time.sleep(0.05)
        if sig != signal.SIGINT:
            log.write(f"[launch] sent {sig.name} to {[r.spec.name for r in alive]}\n")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: bob launch APP [name:=value ...]\n\napps:")
        for app in APPS.values():
            print(f"  {app.name}: {app.description}")
            for a in app.arguments:
                default = a.default or '""'
                print(f"      {a.name}:={default}  {a.description}")
        return 0
    try:
        return run_app(argv[0], parse_launch_args(argv[1:]))
    except (LaunchError, ValueError) as exc:
        print(f"bob launch: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
