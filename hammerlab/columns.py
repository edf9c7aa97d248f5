"""Table rows whose dataclass fields define the columns of every output (CSV, HDF5, JSON,
HTML): each field carries its SI unit, a readable header and its kind (`column`)."""

from __future__ import annotations

import dataclasses
from dataclasses import field

__all__ = ["column", "TableRow"]


def column(unit: str, header: str, kind: str):
    """Field metadata of a table column: SI unit ("" for text and booleans), a readable
    header with the unit, and the value kind (float, int, bool, str)."""
    return field(metadata={"unit": unit, "header": header, "kind": kind})


class TableRow:
    """Mixin of a frozen dataclass row: its columns, units, headers and kinds in field
    order, and the row as a dict."""

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def units(cls) -> dict[str, str]:
        return {f.name: f.metadata["unit"] for f in dataclasses.fields(cls)}

    @classmethod
    def headers(cls) -> dict[str, str]:
        return {f.name: f.metadata["header"] for f in dataclasses.fields(cls)}

    @classmethod
    def kinds(cls) -> dict[str, str]:
        return {f.name: f.metadata["kind"] for f in dataclasses.fields(cls)}

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.columns()}
