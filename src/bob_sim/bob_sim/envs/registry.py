"""Named parts found by name: a reward term or a task is a function or class in a
module of its package, registered under the name a config uses.

Adding one is one new file in `envs/rewards/` or `envs/tasks/` and an entry in a
config; no other module changes. Every module of such a package is imported the
first time a name is looked up, so a new file registers itself.
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable, Generic, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    def __init__(self, kind: str, package: str):
        self.kind, self.package = kind, package
        self._parts: dict[str, T] = {}
        self._loaded = False

    def register(self, name: str) -> Callable[[T], T]:
        def add(part: T) -> T:
            if name in self._parts and self._parts[name] is not part:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._parts[name] = part
            return part
        return add

    def _load(self) -> None:
        if self._loaded:
            return
        self._loaded = True
        pkg = importlib.import_module(self.package)
        for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
            importlib.import_module(f"{self.package}.{info.name}")

    def get(self, name: str) -> T:
        self._load()
        try:
            return self._parts[name]
        except KeyError:
            raise ValueError(f"unknown {self.kind} {name!r}; known kinds: {sorted(self._parts)}") from None

    def names(self) -> list[str]:
        self._load()
        return sorted(self._parts)
