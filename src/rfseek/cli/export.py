"""``rfseek export``: a stored result as one table file (Parquet or CSV), read-only.

The table is ``rfseek.load`` (one row per episode) or ``rfseek.load_summary`` (one row per
cell) of the folder (``rfseek.experiments.load``: columns, dtypes, censoring). The result is
only read; the table is written atomically to ``--out`` (an existing file only with
``--force``; never inside the result folder). CSV is spelled as the cell files are: booleans
``true``/``false``, floats that read back exactly, ``nan`` for a missing number, an empty
field for a missing name. Parquet keeps the dtypes (pyarrow). Both need the ``data`` extra.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape

from rfseek.errors import ConfigError, OutputError
from rfseek.outputs import atomic_path, atomic_write_text, check_outputs

from . import _options as o
from ._app import app
from ._outputs import ForceOpt

__all__ = ["frame_csv"]

_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def _text(value: Any, numeric: bool) -> str:
    """One CSV field in the cells' spelling (``experiments/store.py``)."""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        if math.isnan(value) and not numeric:
            return ""  # a name that is not set
        return repr(float(value))  # round-trips exactly; nan, inf as the cells write them
    if isinstance(value, np.integer):
        return str(int(value))
    if value is None or value is pd_na():
        return "nan" if numeric else ""
    return str(value)


def pd_na() -> Any:
    """pandas' missing-value marker."""
    import pandas as pd

    return pd.NA


def frame_csv(frame: Any) -> str:
    """A DataFrame as CSV text, spelled as a cell file (LF line ends)."""
    from pandas.api.types import is_bool_dtype, is_numeric_dtype

    numeric = [is_numeric_dtype(t) and not is_bool_dtype(t) for t in frame.dtypes]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(frame.columns))
    for row in frame.itertuples(index=False, name=None):
        writer.writerow([_text(v, k) for v, k in zip(row, numeric, strict=True)])
    return buf.getvalue()


@app.command("export")
def export_command(
    path: Annotated[
        Path,
        typer.Argument(
            help="A result: the --out of rfseek sweep, reproduce, compare, study or run."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help="Table file to write (.parquet or .csv).")],
    table_format: o.TableFormatOpt = None,
    table: o.TableOpt = "episodes",
    force: ForceOpt = False,
) -> None:
    """Write a stored result as one table: every episode (or every cell's summary).

    Example: rfseek export out/reproduce-quick --out quick.parquet
    """
    from rfseek.experiments.load import load, load_summary, require_pandas, require_pyarrow

    fmt = table_format or _SUFFIXES.get(out.suffix.lower())
    if fmt is None:
        raise ConfigError(
            f"--out {out}: cannot tell the format from its suffix; give --format parquet or "
            "--format csv (or end --out in .parquet or .csv)"
        )
    require_pandas()
    if fmt == "parquet":
        require_pyarrow()
    source = path.resolve()
    target = out.resolve()
    if source.is_dir() and target.is_relative_to(source):
        raise OutputError(
            f"--out {out}: inside the result {path}, which export only reads (a file there "
            "would make the folder foreign to its own command); write the table elsewhere"
        )
    check_outputs([("--out", out)], force=force)  # before reading anything
    frame = load_summary(path) if table == "summary" else load(path)
    if fmt == "csv":
        atomic_write_text(out, frame_csv(frame))
    else:
        with atomic_path(out) as tmp:
            frame.to_parquet(tmp, engine="pyarrow", index=False)
    Console().print(
        f"{len(frame)} rows × {len(frame.columns)} columns ({table}) of {escape(str(path))} "
        f"→ {escape(str(out))}"
    )
