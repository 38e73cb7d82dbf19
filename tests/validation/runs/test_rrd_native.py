"""The .rrd written through rerun's native layer holds what the rerun package's public API writes.

The reference is the writer magstab used before (``rr.RecordingStream``, ``rr.log``, ``rr.send_columns``
and the archetypes' own ``columns()``), kept here: both write the same run, and rerun's reader must
give back the same entities, components, Arrow types, times and values, and the same blueprint.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest

from magstab.validation.runs import logs
from magstab.validation.runs.logs import write_run_logs
from magstab.validation.runs.rrd_native import RIGHT_HAND_Z_UP

sys.path.insert(0, str(Path(__file__).parent))
from test_logs import synthetic_run  # noqa: E402  (the shared synthetic run)


def _reference_write_rrd(path, d, status, app_id, recording_name) -> None:
    """The run's .rrd through the rerun package's public API (magstab's writer before rrd_native)."""
    import rerun as rr

    rec = rr.RecordingStream(app_id, recording_id=f"{recording_name}-{uuid.uuid4().hex[:12]}")
    groups = d.scalar_groups()
    rec.save(str(path), default_blueprint=logs._blueprint(groups))
    try:
        rec.send_recording_name(recording_name)
        n = d.t.shape[0]
        idx = [rr.TimeColumn("time", duration=d.t), rr.TimeColumn("step", sequence=np.arange(n))]
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/reference_axes", rr.Arrows3D(vectors=np.eye(3) * 1.3, colors=[(120, 120, 120)] * 3,
                                                     labels=["X1", "X2", "X3"], radii=0.004), static=True)
        rec.log("world/body/axes", rr.Arrows3D(vectors=np.eye(3), colors=logs._AXIS_COLORS,
                                                labels=["x1", "x2", "x3"], radii=0.01), static=True)
        for j, (k, v) in enumerate(d.body_axes.items()):
            rec.log(f"world/body/{k}", rr.Arrows3D(vectors=[v * 1.15], colors=[logs._WORLD_COLORS[j % 4]], labels=[k],
                                                    radii=0.02), static=True)
        for g, lines in groups.items():
            for line in lines:
                label = line if g != "rates" else f"{line} [{d.rate_unit}]"
                rec.log(f"series/{g}/{line}", rr.SeriesLines(names=label, colors=[logs._COLORS.get(line, (100, 100, 100))],
                                                             widths=[1.5]), static=True)
        if n:
            rec.send_columns("world/body", indexes=idx, columns=rr.Transform3D.columns(quaternion=d.q[:, [1, 2, 3, 0]]))
            arrows = {"world/field": (d.field_world_unit, logs._COLORS["field"]),
                      "world/angular_velocity": (d.spin_axis_world, logs._COLORS["angular_velocity"])}
            off = len(d.body_axes)
            for j, (k, v) in enumerate(d.world_vectors.items()):
                arrows[f"world/{k}"] = (v, logs._WORLD_COLORS[(off + j) % 4])
            for ent, (vec, color) in arrows.items():
                rec.log(ent, rr.Arrows3D.from_fields(colors=[color], radii=[0.015]), static=True)
                rec.send_columns(ent, indexes=idx, columns=rr.Arrows3D.columns(vectors=vec).partition([1] * n))
            for g, lines in groups.items():
                for line, values in lines.items():
                    rec.send_columns(f"series/{g}/{line}", indexes=idx, columns=rr.Scalars.columns(scalars=values))
        level = "INFO" if status["status"] == "complete" else "ERROR"
        if n:
            rec.set_time("time", duration=float(d.t[-1]))
            rec.set_time("step", sequence=n - 1)
        rec.log("run/status", rr.TextLog(f"{status['status']}: {json.dumps(status, sort_keys=True)}", level=level))
    finally:
        rec.flush()
        rec.disconnect()


_SKIP = {"rerun.controls.RowId", "log_time", "log_tick", "time", "step", "blueprint", "RecordingInfo:start_time"}
_UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def _recording(path: Path) -> dict:
    """(entity, component, static) -> (Arrow type, rows sorted by step: (time, step, value))."""
    from rerun.chunk import RrdReader

    out: dict = {}
    for chunk in RrdReader(str(path)).stream():
        rb = chunk.to_record_batch()
        names = rb.schema.names
        time = rb.column("time").to_pylist() if "time" in names else [None] * rb.num_rows
        step = rb.column("step").to_pylist() if "step" in names else [None] * rb.num_rows
        for name in names:
            if name in _SKIP:
                continue
            key = (chunk.entity_path, name, chunk.is_static)
            typ, rows = out.setdefault(key, (str(rb.schema.field(name).type), []))
            assert typ == str(rb.schema.field(name).type), key
            rows += list(zip(time, step, rb.column(name).to_pylist()))
    return {k: (typ, sorted(rows, key=lambda r: (r[1] is not None, r[1] or 0))) for k, (typ, rows) in out.items()}


def _blueprint(path: Path) -> list:
    """Every blueprint component, its type and values, with the view and container ids blanked."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    items = []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            rb = chunk.to_record_batch()
            for name in rb.schema.names:
                if name in _SKIP:
                    continue
                values = rb.column(name).to_pylist()
                if name == "ViewportBlueprint:root_container":
                    values = ["id"] * len(values)  # a container id as 16 bytes
                text = _UUID.sub("ID", json.dumps(values, default=str))
                items.append((_UUID.sub("ID", chunk.entity_path), name, str(rb.schema.field(name).type), text))
    return sorted(items)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """The same run written three times: natively with an empty blueprint cache (the blueprint is built),
    natively again (read from the cache), and through the rerun package."""
    data = synthetic_run(300)
    base = tmp_path_factory.mktemp("rrd")
    mp = pytest.MonkeyPatch()
    mp.setenv("MAGSTAB_CACHE_DIR", str(base / "cache"))
    try:
        out = {kind: write_run_logs(base / kind, formats=("rrd",), **data).rrd for kind in ("built", "cached")}
        mp.setattr(logs, "_write_rrd", _reference_write_rrd)
        out["reference"] = write_run_logs(base / "reference", formats=("rrd",), **data).rrd
    finally:
        mp.undo()
    return out


@pytest.fixture(params=["built", "cached"])
def both(request, files) -> tuple[Path, Path]:
    return files[request.param], files["reference"]


def test_same_components_types_times_and_values(both) -> None:
    native, reference = _recording(both[0]), _recording(both[1])
    assert sorted(native) == sorted(reference)
    for key in reference:
        assert native[key][0] == reference[key][0], key
        assert repr(native[key][1]) == repr(reference[key][1]), key  # (repr: NaN samples compare equal)
    # what the comparison covered: the time columns and the static furniture
    assert ("/world/body", "Transform3D:quaternion", False) in reference
    assert len(reference[("/series/deviation_deg/simulation", "Scalars:scalars", False)][1]) == 300
    assert ("/world", "ViewCoordinates:xyz", True) in reference


def test_same_blueprint(both) -> None:
    native, reference = _blueprint(both[0]), _blueprint(both[1])
    assert native == reference
    assert any(name == "ViewBlueprint:class_identifier" for _, name, _, _ in reference)


def test_view_coordinates_constant_is_reruns() -> None:
    import rerun as rr

    (batch,) = rr.ViewCoordinates.RIGHT_HAND_Z_UP.as_component_batches()
    assert batch.as_arrow_array().to_pylist() == [list(RIGHT_HAND_Z_UP)]


def test_the_rerun_package_is_imported_only_to_build_a_new_blueprint(tmp_path: Path) -> None:
    """A run writes its .rrd without importing rerun once the layout's blueprint is cached."""
    code = (
        "import sys, numpy as np\n"
        "sys.path.insert(0, sys.argv[2])\n"
        "from test_logs import synthetic_run\n"
        "from magstab.validation.runs.logs import write_run_logs\n"
        "write_run_logs(sys.argv[1], formats=('rrd',), overwrite=True, **synthetic_run(50))\n"
        "print('rerun' in sys.modules)\n"
    )
    env = dict(os.environ, MAGSTAB_CACHE_DIR=str(tmp_path / "cache"))
    runs = [subprocess.run([sys.executable, "-c", code, str(tmp_path / "run"), str(Path(__file__).parent)],
                           env=env, capture_output=True, text=True, check=True).stdout.split()[-1] for _ in range(2)]
    assert runs == ["True", "False"]
