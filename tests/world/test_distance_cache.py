"""The geodesic fields' cache (world/distance.py): bounded by bytes, least recently used out."""

from __future__ import annotations

import numpy as np

from rfseek.world import builtin_map
from rfseek.world.distance import GEODESIC_CACHE_BYTES, _FieldCache, geodesic_field


def test_field_cache_keeps_at_most_its_bytes_and_drops_the_least_recently_used() -> None:
    cache = _FieldCache(max_bytes=3 * 800)
    arrays = {k: np.full(100, float(k)) for k in range(5)}  # 800 bytes each
    for k in range(3):
        cache.put(k, arrays[k])
    assert cache.get(0) is arrays[0]  # 0 is now the most recently used
    cache.put(3, arrays[3])  # drops 1, the least recently used
    assert cache.get(1) is None
    assert cache.get(0) is arrays[0] and cache.get(2) is arrays[2] and cache.get(3) is arrays[3]
    assert cache.nbytes == 3 * 800 and len(cache) == 3
    cache.put(4, np.zeros(1000))  # larger than the whole bound: not kept
    assert cache.get(4) is None and cache.nbytes == 3 * 800


def test_geodesic_field_is_cached_and_the_cache_stays_within_its_bound() -> None:
    plan = builtin_map("toy")
    field = geodesic_field(plan, 41)
    assert geodesic_field(plan, 41) is field
    assert not field.flags.writeable
    assert field[41] == 0.0
    from rfseek.world import distance

    cache = distance._GEODESIC_FIELDS
    assert cache.nbytes <= GEODESIC_CACHE_BYTES
    assert cache.max_bytes == GEODESIC_CACHE_BYTES
