"""Helpers shared by the typed-kernel equivalence tests (docs/performance.md 4).

``load_or_skip`` gives the compiled typed module, skipping where no kernel cache is built and
failing where the compiled path was asked for; ``bits`` turns a value into one whose equality is
bit equality for floats (NaN equal to NaN, -0.0 not 0.0), element by element for tuples and
lists and field by field for dataclasses.
"""

from __future__ import annotations

import dataclasses
import os
from types import ModuleType

import pytest

from hgar_fc import kernel


def load_or_skip(module: str, what: str) -> ModuleType:
    """The typed kernel ``module``: skip without a cache, fail under HGAR_FC_KERNEL=compiled."""
    typed = kernel.load_typed(module)
    if typed is None:
        if os.environ.get(kernel.ENV, "").strip().lower() == "compiled":
            pytest.fail(f"HGAR_FC_KERNEL=compiled but the typed {what} kernel is not built")
        pytest.skip("the kernel cache is not built (python -m hgar_fc.kernel build)")
    return typed


def bits(value: object) -> object:
    """``value`` with every float replaced by its hex form, recursively."""
    if isinstance(value, float):
        return ("float", value.hex())
    if isinstance(value, tuple | list):
        return tuple(bits(v) for v in value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = dataclasses.fields(value)
        return (type(value).__name__, *((f.name, bits(getattr(value, f.name))) for f in fields))
    return value
