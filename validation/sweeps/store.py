"""A sweep's folder: its manifest, one Parquet part per finished batch, the collected table.

``DIR/manifest.json`` holds the sweep's definition (case, specs, seed, sampler, the values of
every run, the batches) and the finished batches; each finished batch is one Parquet file
``DIR/parts/batch-NNNNN.parquet``, written atomically before the manifest names it.  At the end
every part is collected into ``DIR/results.parquet`` and ``DIR/results.csv`` (one row per run,
sorted by ``run_id``; the columns are those of :func:`magstab.validation.sweeps.batch.result_row`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from magstab.errors import InputError
from magstab.validation.sweeps.batch import DETUMBLE_COLUMNS, RESULT_SERIES
from magstab.validation.sweeps.plan import SweepPlan

__all__ = [
    "MANIFEST",
    "PARTS_DIR",
    "read_manifest",
    "read_results",
    "results_schema",
    "results_table",
    "sweep_files",
    "write_atomic",
    "write_part",
]

#: The manifest's file name in a sweep folder.
MANIFEST = "manifest.json"
#: The folder of the per-batch Parquet parts.
PARTS_DIR = "parts"


def results_schema(plan: SweepPlan):
    """The pyarrow schema of the results table (one column per varied key of ``plan``).

    Parameters
    ----------
    plan : SweepPlan
    """
    import pyarrow as pa

    fields = [pa.field("run_id", pa.int64()), pa.field("status", pa.string()), pa.field("message", pa.string())]
    fields += [pa.field(c, pa.float64()) for v in plan.varies for c in v.columns]
    fields += [pa.field(f"{s}.{k}", pa.float64()) for s in RESULT_SERIES for k in ("mean", "min", "max")]
    fields += [pa.field("window_samples", pa.int64())]
    fields += [pa.field(n, pa.float64()) for n in ("settling_time_s", "settling_time_orbits", "diverged_at_s")]
    fields += [pa.field(n, pa.float64()) for n in DETUMBLE_COLUMNS]
    return pa.schema(fields)


def results_table(plan: SweepPlan, rows: Sequence[Mapping[str, Any]]):
    """Rows of :func:`magstab.validation.sweeps.batch.run_batch` as a pyarrow Table of :func:`results_schema`.

    Parameters
    ----------
    plan : SweepPlan
    rows : sequence of mapping
        The batch's rows (input columns as ``in:KEY``).
    """
    import pyarrow as pa

    schema = results_schema(plan)
    cols: dict[str, list] = {f.name: [] for f in schema}
    for r in rows:
        for f in schema:
            cols[f.name].append(r[f"in:{f.name}"] if f"in:{f.name}" in r else r[f.name])
    return pa.Table.from_pydict(cols, schema=schema)


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (never half a file).

    Parameters
    ----------
    path : Path
    data : bytes
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_part(out: Path, batch: int, table) -> str:
    """Write one batch's table as ``parts/batch-NNNNN.parquet`` (atomically); its name in ``parts/``.

    Parameters
    ----------
    out : Path
        The sweep folder.
    batch : int
        The batch's index in the plan.
    table : pyarrow.Table
    """
    import pyarrow.parquet as pq

    name = f"batch-{batch:05d}.parquet"
    tmp = out / PARTS_DIR / f".{name}.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / PARTS_DIR / name)
    return name


def read_results(out_dir: str | Path):
    """The sweep's table (every finished batch, sorted by ``run_id``) as a pyarrow Table.

    Parameters
    ----------
    out_dir : str or Path
        The sweep folder.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out_dir)
    man = read_manifest(out)
    if man is None:
        raise InputError(f"{out}: no {MANIFEST}; not a sweep folder")
    tables = [pq.read_table(out / PARTS_DIR / name) for name in man["parts"].values()]
    if not tables:
        return None
    t = pa.concat_tables(tables)
    return t.sort_by("run_id")


def read_manifest(out: Path) -> dict | None:
    """The sweep folder's manifest, or None when it has none.

    Parameters
    ----------
    out : Path
        The sweep folder.
    """
    p = out / MANIFEST
    if not p.is_file():
        return None
    return json.loads(p.read_text(encoding="utf-8"))



def sweep_files(out: Path, man: Mapping[str, Any]) -> list[str]:
    """The files a sweep writes (relative to its folder) that exist: its manifest, its parts, the
    results and the report with its figures.

    Parameters
    ----------
    out : Path
        The sweep folder.
    man : mapping
        Its manifest.
    """
    names = [MANIFEST, "results.parquet", "results.csv", "sweep.html", "sweep.md"]
    names += [f"{PARTS_DIR}/{n}" for n in man.get("parts", {}).values()]
    figs = out / "sweep_figures"
    if figs.is_dir():
        names += [f"sweep_figures/{p.name}" for p in figs.iterdir() if p.suffix == ".png"]
    return [n for n in names if (out / n).is_file()]
