"""An example rfseek navigator in its own package (docs/model.md §4.10)."""

from .agent import BestOfLastK, make

__all__ = ["BestOfLastK", "make"]
