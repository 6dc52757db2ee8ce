"""Command-line commands of the plant stage (``ptwctl simulate``)."""

from __future__ import annotations

__all__ = ["add_plant_commands"]


def add_plant_commands(commands) -> None:
    """Register the plant's commands on the ``ptwctl`` sub-parser collection."""
    return None
