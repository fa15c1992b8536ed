"""Old import paths of modules that moved into sub-packages: they keep working.

The robot and study packages were laid out as the boxes of the paper's Fig. 2 (plants, loop,
safety, files, paths, figures; experiments, claims, report, runner). Code written against the
flat layout, ``from vqtam.robot.supervisor import Supervisor``, still runs: a finder on
``sys.meta_path`` answers an old name with the module at its new place, the same module object
(so ``monkeypatch`` and ``isinstance`` see one class), never a second copy.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Answers ``old`` (or ``old.sub``) with the module ``new`` (or ``new.sub``).

    Parameters
    ----------
    moved : dict of str to str
        Old dotted module names to new ones; a package moves with everything below it.
    """

    def __init__(self, moved: dict[str, str]) -> None:
        self.moved = dict(moved)

    def new_name(self, name: str) -> str | None:
        """The new dotted name of ``name``, or None if it did not move."""
        parts = name.split(".")
        for k in range(len(parts), 0, -1):
            new = self.moved.get(".".join(parts[:k]))
            if new is not None:
                return ".".join([new, *parts[k:]])
        return None

    def find_spec(self, fullname, path=None, target=None):
        if self.new_name(fullname) is None:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None

    def exec_module(self, module) -> None:
        # the import system returns whatever sys.modules holds under the old name at the end
        sys.modules[module.__name__] = importlib.import_module(self.new_name(module.__name__))


def install(package: str, moved: dict[str, str]) -> MovedModules:
    """Put a :class:`MovedModules` first on ``sys.meta_path`` (once per table).

    Parameters
    ----------
    package : str
        The package the names are relative to, e.g. ``"vqtam.robot"``.
    moved : dict of str to str
        Old module names below ``package`` to new ones, e.g. ``{"supervisor":
        "safety.supervisor"}``.
    """
    moved = {f"{package}.{old}": f"{package}.{new}" for old, new in moved.items()}
    # names whose module is loaded already are answered at once: a lazy answer would set the
    # package's attribute of that name to the module (``vqtam.robot.teach``, the function)
    for old, new in moved.items():
        if new in sys.modules:
            sys.modules.setdefault(old, sys.modules[new])
    for finder in sys.meta_path:
        if isinstance(finder, MovedModules) and finder.moved == moved:
            return finder
    finder = MovedModules(moved)
    sys.meta_path.insert(0, finder)
    return finder
