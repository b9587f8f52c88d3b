"""Image floor plans: dark pixels are walls, refusals name the pixel."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rfseek.errors import ConfigError, MapError
from rfseek.world import MAX_CELLS, load_image, load_map, parse_text

# The same floor as a text grid (first line north) and as an image (top row north).
GRID = """\
; name: drawing
; cell_m: 0.5
##########
#......T.#
#.######.#
#S.......#
##########
"""


def grid_image(path: Path, mode: str = "L") -> Path:
    rows = [ln for ln in GRID.splitlines() if not ln.startswith(";")]
    lum = np.array([[0 if c == "#" else 255 for c in row] for row in rows], dtype=np.uint8)
    img = Image.fromarray(lum, mode="L")
    img.convert(mode).save(path)
    return path


def test_load_image_matches_text_grid(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    plan = load_image(path, 0.5, (0.75, 0.75), (3.75, 1.75))
    assert plan == parse_text(GRID)  # the top row is north, the name is the file's stem


@pytest.mark.parametrize("mode", ["RGB", "1", "P"])
def test_load_image_reads_other_modes(tmp_path: Path, mode: str) -> None:
    path = grid_image(tmp_path / "drawing.png", mode)
    plan = load_image(path, 0.5, (0.75, 0.75), (3.75, 1.75))
    assert np.array_equal(plan.walls, parse_text(GRID).walls)


def test_load_image_luminance_threshold_and_transparency(tmp_path: Path) -> None:
    rgba = np.full((3, 5, 4), 255, dtype=np.uint8)
    rgba[:, 0, :3] = 127  # just dark: wall
    rgba[:, 1, :3] = 128  # just light: free
    rgba[:, 2, 3] = 0  # transparent black: free (flattened onto white)
    rgba[:, 4, :3] = 0  # opaque black: wall
    path = tmp_path / "alpha.png"
    Image.fromarray(rgba, mode="RGBA").save(path)
    plan = load_image(path, 1.0, (1.5, 1.5), (3.5, 1.5))
    assert plan.walls[1].tolist() == [True, False, False, False, True]


def test_load_image_rejects_unreadable_and_missing_files(tmp_path: Path) -> None:
    fake = tmp_path / "fake.png"
    fake.write_text("not an image")
    with pytest.raises(MapError, match="cannot read it as an image") as info:
        load_image(fake, 0.5, (1.0, 1.0), (2.0, 2.0))
    assert str(fake) in str(info.value)
    with pytest.raises(MapError, match="no such file"):
        load_image(tmp_path / "none.png", 0.5, (1.0, 1.0), (2.0, 2.0))


def test_load_image_rejects_over_large_image(tmp_path: Path) -> None:
    path = tmp_path / "huge.png"
    Image.new("L", (2001, 2000), 255).save(path)
    with pytest.raises(MapError, match=str(MAX_CELLS)):
        load_image(path, 0.5, (1.0, 1.0), (2.0, 2.0))


def test_load_image_rejects_start_in_wall_naming_pixel(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    with pytest.raises(MapError) as info:
        load_image(path, 0.5, (0.25, 0.75), (3.75, 1.75))  # the west wall, row 3 from top
    message = str(info.value)
    assert "start" in message and "(column 0, row 3)" in message and "light area" in message


def test_load_image_rejects_point_touching_wall(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    with pytest.raises(MapError, match="touches a dark") as info:
        load_image(path, 0.5, (0.5, 0.75), (3.75, 1.75))  # on the west wall's east face
    assert "start" in str(info.value) and "(column 1, row 3)" in str(info.value)


def test_load_image_rejects_point_off_image(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    with pytest.raises(MapError, match="off the image") as info:
        load_image(path, 0.5, (0.75, 0.75), (5.5, 1.0))
    assert "0..5 m × 0..2.5 m" in str(info.value)


def test_load_image_rejects_disconnected_points_naming_pixels(tmp_path: Path) -> None:
    lum = np.full((5, 7), 255, dtype=np.uint8)
    lum[0, :] = lum[-1, :] = lum[:, 0] = lum[:, -1] = 0
    lum[:, 3] = 0  # a wall down the middle
    path = tmp_path / "split.png"
    Image.fromarray(lum, mode="L").save(path)
    with pytest.raises(MapError, match="not connected") as info:
        load_image(path, 1.0, (1.5, 1.5), (5.5, 3.5))
    message = str(info.value)
    assert "(pixel column 1, row 3)" in message and "(pixel column 5, row 1)" in message


def test_load_image_rejects_bad_scale_and_points(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    with pytest.raises(ConfigError, match="metres_per_pixel"):
        load_image(path, 0.0, (0.75, 0.75), (3.75, 1.75))
    with pytest.raises(ConfigError, match="pair"):
        load_image(path, 0.5, (0.75,), (3.75, 1.75))  # type: ignore[arg-type]


def test_load_map_reads_images_and_needs_scale_and_points(tmp_path: Path) -> None:
    path = grid_image(tmp_path / "drawing.png")
    plan = load_map(path, cell_m=0.5, start_m=(0.75, 0.75), source_m=(3.75, 1.75))
    assert plan == parse_text(GRID)
    with pytest.raises(MapError, match="--start"):
        load_map(path, cell_m=0.5)
