"""The world: floor plans, their loaders and built-ins, grid geometry, the shortest flight."""

from .floorplan import MAX_CELLS, FloorPlan
from .geometry import free_distance, point_free, segment_blocked
from .io import export_text, load_image, load_map, load_text, parse_text, save_text
from .maps import builtin_map, builtin_names
from .oracle import OraclePath, shortest_flight

__all__ = [
    "MAX_CELLS",
    "FloorPlan",
    "OraclePath",
    "builtin_map",
    "builtin_names",
    "export_text",
    "free_distance",
    "load_image",
    "load_map",
    "load_text",
    "parse_text",
    "point_free",
    "save_text",
    "segment_blocked",
    "shortest_flight",
]
