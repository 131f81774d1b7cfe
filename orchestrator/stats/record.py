"""Frozen records that serialise to nested dicts: the form results take in the HDF5 store.

A record is a frozen dataclass whose fields are numbers, strings, arrays, other
records or mappings of records. :meth:`Serialisable.to_dict` writes its fields in
declaration order (a field made with :func:`optional` is left out while it is
None); :meth:`Serialisable.from_dict` reads such a dict back, giving a field the dict
lacks (a store written by an older version) its default, or None.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType
from typing import Any, Mapping, Optional, TypeVar

R = TypeVar("R", bound="Serialisable")


def part(kind: type, *, each: bool = False, omit_none: bool = False, **kw) -> Any:
    """A field holding a record of ``kind`` (``each``: a mapping of names to such records)."""
    return dataclasses.field(metadata={"kind": kind, "each": each, "omit_none": omit_none}, **kw)


def optional(kind: Optional[type] = None) -> Any:
    """A field that is None when the analysis has no such part, and then absent from the dict."""
    return dataclasses.field(default=None, metadata={"kind": kind, "each": False, "omit_none": True})


def frozen_mapping(items: Mapping[str, Any]) -> Mapping[str, Any]:
    """A read-only view of a copy of ``items``, for mapping fields of a record."""
    return MappingProxyType(dict(items))


class Serialisable:
    """Mixin of a frozen dataclass: the nested-dict form, both ways."""

    def to_dict(self) -> dict:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None and f.metadata.get("omit_none"):
                continue
            out[f.name] = _plain(v)
        return out

    @classmethod
    def from_dict(cls: type[R], d: Mapping[str, Any]) -> R:
        kw: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name in d:
                kw[f.name] = _typed(f, d[f.name])
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                kw[f.name] = None
        return cls(**kw)


def _plain(v: Any) -> Any:
    if isinstance(v, Serialisable):
        return v.to_dict()
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    return v


def _typed(f: dataclasses.Field, v: Any) -> Any:
    kind = f.metadata.get("kind")
    if kind is None or v is None:
        return v
    if f.metadata.get("each"):
        return frozen_mapping({k: kind.from_dict(x) for k, x in v.items()})
    return kind.from_dict(v)
