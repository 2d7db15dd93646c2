"""Binding a typed kernel to the object whose hot method it replaces (docs/performance.md 4).

Role: the one copy of the rule that ``Plant.step``, ``FlightController.update`` and
``Sensors.sample`` share. On the compiled path a typed kernel module (a ``.pyx`` beside the
Python module it mirrors, which only the finder of ``hgar_fc.kernel`` knows: it has no ``.py``)
builds one kernel object per instance, and the kernel's method replaces the instance's. A copy
(``copy.deepcopy`` of a vehicle, the pickles a campaign sends to its workers) binds a kernel of
its own: the bound method, copied as it is, would run on the original's state. On the
pure-Python path nothing is bound and the class's own method runs. No units, no wall clock.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any, ClassVar


def find_typed_kernel(name: str) -> ModuleType | None:
    """The typed kernel module ``name`` on the compiled path, None on the pure-Python path (a
    missing module that ``name`` itself imports is an error, not the pure-Python path)."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name != name:
            raise
        return None


class TypedKernelBound:
    """Mixin of a class with one hot method that a typed kernel may replace.

    The class names the method in ``_kernel_method`` and builds the kernel in ``_new_kernel``
    (None on the pure-Python path); it calls ``_bind_typed`` once its state is set up."""

    _kernel_method: ClassVar[str]
    _typed: Any = None

    def _new_kernel(self) -> Any:
        """The typed kernel bound to this object, or None (the pure-Python path)."""
        raise NotImplementedError

    def _bind_typed(self) -> None:
        self._typed = self._new_kernel()
        if self._typed is not None:
            setattr(self, self._kernel_method, getattr(self._typed, self._kernel_method))

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state.pop(self._kernel_method, None)
        state["_typed"] = None
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._bind_typed()

    @property
    def typed(self) -> bool:
        """True when the hot method runs the typed kernel (the compiled path)."""
        return self._typed is not None
