"""Run logs: what is written to .rrd and .mcap is what rerun's and mcap's own readers give back."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import DivergenceError, InputError
from magstab.validation.runs import logs
from magstab.validation.runs.logs import (
    read_mcap,
    read_rrd_blueprint_views,
    read_rrd_component,
    read_rrd_entities,
    read_rrd_scalars,
    read_status,
    write_run_logs,
)

N = 1500
W0 = 1.05e-3


def _rotation(q: np.ndarray) -> np.ndarray:
    """R(q), body -> world, for one scalar-first unit quaternion (written out, not Rodrigues)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def synthetic_run(n: int = N, seed: int = 1) -> dict:
    """A tumbling body in a rotating field: arrays shaped like a simulation's output."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 2.0
    u = W0 * t
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ang = 1.8 * u + 0.3
    q = np.column_stack([np.cos(ang / 2), np.outer(np.sin(ang / 2), axis)])
    q[::2] *= -1.0  # sign flips are the same rotation; the logger must not care
    rates = np.column_stack([0.01 * np.sin(u), 0.02 * np.cos(3 * u), 1.8 * W0 + 0 * u])
    field = 2e-5 * np.column_stack([np.cos(2 * u), np.sin(2 * u), 0.4 + 0.1 * np.sin(u)])
    dev = 6.0 + np.sin(3.6 * u)
    pred = np.where(t > 600.0, 1.8, np.nan)
    return dict(
        t_s=t,
        u=u,
        quaternion_wxyz=q,
        rates_body=rates,
        field_body=field,
        body_axes={"magnet": (2.0, 0.0, 0.0)},
        world_vectors={"orbit_normal": (0.0, -0.966, 0.259), "sun": np.tile([1.0, 0.0, 0.0], (n, 1))},
        orbit_wxyz=np.column_stack([np.cos(u / 2), np.zeros(n), np.zeros(n), np.sin(u / 2)]),
        series={"deviation_deg": dev, "spin_rate_orbital": rates[:, 2] / W0},
        predictions={"deviation_deg": 6.67, "spin_rate_orbital": pred},
        app_id="magstab-test",
        recording_name="synthetic",
    )


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[logs.RunLogPaths, dict]:
    data = synthetic_run()
    out = tmp_path_factory.mktemp("logs") / "run"
    paths = write_run_logs(out, summary={"case": {"name": "synthetic"}, "value": np.float64(1.5)}, **data)
    return paths, data


# --------------------------------------------------------------------------------------------
# rerun


def test_run_folder_layout(run) -> None:
    paths, _ = run
    assert sorted(p.name for p in paths.directory.iterdir()) == [
        "magstab-manifest.json", "run.mcap", "run.rrd", "status.json", "summary.json"]
    assert read_status(paths.directory) == {"status": "complete", "samples": N, "last_time_s": 2.0 * (N - 1)}
    summary = json.loads(paths.summary.read_text())
    assert summary["value"] == 1.5 and summary["status"]["status"] == "complete"
    # nothing left behind next to it
    assert [p.name for p in paths.directory.parent.iterdir()] == ["run"]


def test_rrd_verifies_with_the_rerun_cli(run) -> None:
    exe = Path(sys.executable).parent / "rerun"
    out = subprocess.run([str(exe), "rrd", "verify", str(run[0].rrd)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_rrd_entities(run) -> None:
    ents = set(read_rrd_entities(run[0].rrd))
    expected = {
        "/world/body",
        "/world/body/axes",
        "/world/body/magnet",
        "/world/field",
        "/world/angular_velocity",
        "/world/orbit_normal",
        "/world/sun",
        "/series/deviation_deg/simulation",
        "/series/deviation_deg/prediction",
        "/series/spin_rate_orbital/simulation",
        "/series/spin_rate_orbital/prediction",
        "/series/rates/omega_1",
        "/series/rates/omega_2",
        "/series/rates/omega_3",
        "/series/field_nT/simulation",
        "/series/u/simulation",
        "/run/status",
    }
    assert expected <= ents, expected - ents


def test_rrd_scalars_read_back_exactly(run) -> None:
    paths, d = run
    t, v = read_rrd_scalars(paths.rrd, "series/deviation_deg/simulation")
    assert np.array_equal(t, d["t_s"]) and np.array_equal(v, d["series"]["deviation_deg"])
    t, v = read_rrd_scalars(paths.rrd, "series/deviation_deg/prediction")
    assert np.all(v == 6.67) and t.shape == (N,)
    _, v = read_rrd_scalars(paths.rrd, "series/spin_rate_orbital/prediction")
    assert np.array_equal(np.isnan(v), np.isnan(d["predictions"]["spin_rate_orbital"]))
    _, u = read_rrd_scalars(paths.rrd, "series/u/simulation")
    assert np.array_equal(u, d["u"])
    for j in range(3):
        _, w = read_rrd_scalars(paths.rrd, f"series/rates/omega_{j + 1}")
        assert np.array_equal(w, d["rates_body"][:, j])
    _, b = read_rrd_scalars(paths.rrd, "series/field_nT/simulation")
    assert np.allclose(b, 1e9 * np.linalg.norm(d["field_body"], axis=1), rtol=1e-15)
    steps, _ = read_rrd_scalars(paths.rrd, "series/u/simulation", timeline="step")
    assert np.array_equal(steps, np.arange(N))


def test_rrd_quaternion_is_xyzw_of_the_normalised_input(run) -> None:
    paths, d = run
    _, q = read_rrd_component(paths.rrd, "world/body", "Transform3D:quaternion")
    assert q.shape == (N, 4)
    q_in = d["quaternion_wxyz"]
    assert np.allclose(q, q_in[:, [1, 2, 3, 0]], atol=1e-7)  # rerun stores float32


def test_rrd_field_arrow_is_the_body_field_rotated_into_world(run) -> None:
    paths, d = run
    _, vec = read_rrd_component(paths.rrd, "world/field", "Arrows3D:vectors")
    for k in (0, 1, 777, N - 1):
        b = _rotation(d["quaternion_wxyz"][k] / np.linalg.norm(d["quaternion_wxyz"][k])) @ d["field_body"][k]
        assert np.allclose(vec[k], b / np.linalg.norm(b), atol=1e-6)
    _, spin = read_rrd_component(paths.rrd, "world/angular_velocity", "Arrows3D:vectors")
    w = _rotation(d["quaternion_wxyz"][5]) @ d["rates_body"][5]
    assert np.allclose(spin[5], w / np.linalg.norm(w), atol=1e-6)
    _, normal = read_rrd_component(paths.rrd, "world/orbit_normal", "Arrows3D:vectors")
    assert normal.shape == (N, 3) and np.allclose(normal[0], np.array([0.0, -0.966, 0.259]) / np.hypot(0.966, 0.259), atol=1e-6)


def test_rrd_default_blueprint_opens_on_3d_and_time_series(run) -> None:
    views = read_rrd_blueprint_views(run[0].rrd)
    assert ("3D", "/world") in views
    for origin in ("/series/deviation_deg", "/series/spin_rate_orbital", "/series/rates", "/series/u"):
        assert ("TimeSeries", origin) in views


# --------------------------------------------------------------------------------------------
# MCAP


def test_mcap_channels_schemas_and_values(run) -> None:
    paths, d = run
    log = read_mcap(paths.mcap)
    assert set(log.messages) == {"/body/attitude", "/orbit/attitude", "/body/axes", "/vectors", "/series", "/status"}
    assert log.schemas["/body/attitude"] == {"name": "foxglove.FrameTransform", "encoding": "protobuf"}
    assert log.schemas["/series"]["encoding"] == "protobuf"
    assert log.metadata["magstab"]["app_id"] == "magstab-test"
    assert log.metadata["magstab"]["recording_name"] == "synthetic"
    for topic in ("/body/attitude", "/orbit/attitude", "/vectors", "/series"):
        assert len(log.messages[topic]) == N
        assert np.array_equal(log.log_time_ns[topic], np.round(d["t_s"] * 1e9).astype(np.int64))
    t, dev = log.series("deviation_deg")
    assert np.array_equal(t, d["t_s"]) and np.array_equal(dev, d["series"]["deviation_deg"])
    _, pred = log.series("spin_rate_orbital", "prediction")
    assert np.array_equal(np.isnan(pred), np.isnan(d["predictions"]["spin_rate_orbital"]))
    _, w3 = log.series("rates", "omega_3")
    assert np.array_equal(w3, d["rates_body"][:, 2])
    tf = log.messages["/body/attitude"][10]
    q = d["quaternion_wxyz"][10] / np.linalg.norm(d["quaternion_wxyz"][10])
    assert [tf["rotation"][k] for k in "wxyz"] == pytest.approx(q.tolist(), abs=1e-15)
    assert tf["timestamp"] == {"sec": 20, "nsec": 0} and tf["child_frame_id"] == "body"
    assert tf["parent_frame_id"] == "world" and tf["translation"] == {"x": 0.0, "y": 0.0, "z": 0.0}
    to = log.messages["/orbit/attitude"][7]
    assert to["child_frame_id"] == "orbit" and to["rotation"]["z"] == pytest.approx(np.sin(d["u"][7] / 2), abs=1e-15)
    vec = log.messages["/vectors"][10]
    assert [vec[f"field_body_{c}"] for c in "xyz"] == pytest.approx(d["field_body"][10].tolist(), rel=1e-15)
    assert {k.rsplit("_", 1)[0] for k in vec if k != "t_s"} == {"field_body", "field", "angular_velocity", "orbit_normal", "sun"}
    axes = log.messages["/body/axes"][0]
    assert axes["magnet"] == [1.0, 0.0, 0.0] and axes["x3"] == [0.0, 0.0, 1.0]
    assert log.messages["/status"][0]["status"] == "complete"
    with pytest.raises(InputError, match="groups"):
        log.series("nonsense")


def test_mcap_messages_are_the_protobuf_library_encoding(run) -> None:
    """The bulk encoder writes what protobuf's own serializer writes, byte for byte."""
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from mcap.reader import make_reader

    paths, d = run
    with open(paths.mcap, "rb") as fh:
        raw = [m.data for _, c, m in make_reader(fh).iter_messages(topics=["/body/attitude"], log_time_order=True)]
    for k in (0, 1, 10, N - 1):
        q = d["quaternion_wxyz"][k] / np.linalg.norm(d["quaternion_wxyz"][k])
        ns = int(round(d["t_s"][k] * 1e9))
        m = FrameTransform(parent_frame_id="world", child_frame_id="body")
        m.timestamp.seconds, m.timestamp.nanos = divmod(ns, 1_000_000_000)
        m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w = q[1], q[2], q[3], q[0]
        m.translation.x = 0.0  # the bulk encoder writes the zero translation explicitly
        assert FrameTransform.FromString(raw[k]) == m


def test_mcap_opens_in_reruns_loader(run, tmp_path: Path) -> None:
    """``rerun mcap convert`` reads the file: the Foxglove transforms and the magstab schemas."""
    import shutil
    import subprocess

    exe = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    out = tmp_path / "from_mcap.rrd"
    proc = subprocess.run([exe, "mcap", "convert", str(run[0].mcap), "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    from rerun.chunk import RrdReader

    cols: dict[str, set] = {}
    for c in RrdReader(str(out)).stream():
        cols.setdefault(c.entity_path, set()).update(c.to_record_batch().schema.names)
    # the Foxglove transforms become rerun transforms; the compact schemas are decoded
    for ent in ("/body/attitude", "/orbit/attitude"):
        assert {"Transform3D:quaternion", "Transform3D:parent_frame", "Transform3D:child_frame"} <= cols[ent]
    assert "magstab.Series:message" in cols["/series"] and "magstab.Vectors:message" in cols["/vectors"]
    chk = subprocess.run([exe, "mcap", "check", str(run[0].mcap)], capture_output=True, text=True)
    assert chk.returncode == 0, chk.stdout + chk.stderr


def test_mcap_topic_filter(run) -> None:
    log = read_mcap(run[0].mcap, topics=["/status"])
    assert set(log.messages) == {"/status"}


# --------------------------------------------------------------------------------------------
# atomic writing and divergence


def test_existing_folder_is_refused_then_replaced_with_overwrite(tmp_path: Path) -> None:
    d = synthetic_run(50)
    out = tmp_path / "r"
    write_run_logs(out, **d)
    (out / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="earlier magstab result"):
        write_run_logs(out, **d)
    d2 = synthetic_run(60)
    p = write_run_logs(out, overwrite=True, formats=("mcap",), **d2)
    # magstab's old run.rrd (in its manifest) goes; the user's file stays
    assert p.rrd is None and not (out / "run.rrd").exists()
    assert (out / "notes.txt").read_text() == "mine"
    assert read_status(out)["samples"] == 60
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r"]
    assert not [x for x in out.iterdir() if x.name.startswith(".")]


def test_a_failure_while_writing_leaves_nothing_and_keeps_the_old_run(tmp_path: Path, monkeypatch) -> None:
    d = synthetic_run(40)
    out = tmp_path / "r"
    write_run_logs(out, **d)
    before = (out / "run.mcap").read_bytes()

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(logs, "_write_mcap", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_run_logs(out, overwrite=True, **synthetic_run(45))
    assert (out / "run.mcap").read_bytes() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r"]
    with pytest.raises(RuntimeError):
        write_run_logs(tmp_path / "new", **d)
    assert not (tmp_path / "new").exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r"]


def test_a_diverged_run_keeps_what_was_logged_and_is_marked(tmp_path: Path) -> None:
    d = synthetic_run(300)
    cut = 120
    part = {k: (v[:cut] if isinstance(v, np.ndarray) else v) for k, v in d.items()}
    part["series"] = {k: v[:cut] for k, v in d["series"].items()}
    part["predictions"] = {"deviation_deg": 6.67}
    part["world_vectors"] = {"orbit_normal": (0.0, 0.0, 1.0)}
    err = DivergenceError("state not finite", time_s=float(d["t_s"][cut]), step=cut)
    p = write_run_logs(tmp_path / "div", diverged=err, summary={"x": 1}, **part)
    assert p.diverged
    status = read_status(p.directory)
    assert status["status"] == "diverged" and status["samples"] == cut
    assert status["diverged_at_s"] == d["t_s"][cut] and status["step"] == cut
    assert "state not finite" in status["message"]
    assert json.loads(p.summary.read_text())["status"]["status"] == "diverged"
    t, v = read_rrd_scalars(p.rrd, "series/deviation_deg/simulation")
    assert t.shape == (cut,) and np.array_equal(v, d["series"]["deviation_deg"][:cut])
    _, text = read_rrd_component(p.rrd, "run/status", "TextLog:text")
    assert "diverged" in str(text)
    assert read_mcap(p.mcap, topics=["/status"]).messages["/status"][0]["status"] == "diverged"


def test_an_empty_diverged_run_is_still_written(tmp_path: Path) -> None:
    empty = dict(t_s=[], u=[], quaternion_wxyz=np.zeros((0, 4)), rates_body=np.zeros((0, 3)), field_body=np.zeros((0, 3)))
    with pytest.raises(InputError, match="no samples"):
        write_run_logs(tmp_path / "e0", **empty)
    p = write_run_logs(tmp_path / "e1", diverged="diverged at once", **empty)
    assert read_status(p.directory)["samples"] == 0
    assert read_mcap(p.mcap).messages["/status"][0]["status"] == "diverged"


# --------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(
    "change, match",
    [
        ({"u": np.zeros(N - 1)}, r"u: shape \(1499,\)"),
        ({"quaternion_wxyz": np.zeros((N, 3))}, "quaternion_wxyz: shape"),
        ({"rates_body": np.zeros((N, 4))}, "rates_body: shape"),
        ({"t_s": np.arange(N)[::-1] * 1.0}, "non-decreasing"),
        ({"series": {"bad name": np.zeros(N)}}, "name 'bad name' is not allowed"),
        ({"series": {"u": np.zeros(N)}}, "reserved"),
        ({"predictions": {"nothing": 1.0}}, "no series to be drawn over"),
        ({"body_axes": {"magnet": (0, 0, 0)}}, "must be nonzero"),
        ({"formats": ("png",)}, "formats: 'png'"),
        ({"summary": {"x": object()}}, "summary: not JSON-able"),
    ],
)
def test_bad_input_names_the_field(tmp_path: Path, change: dict, match: str) -> None:
    d = synthetic_run()
    d.update(change)
    with pytest.raises(InputError, match=match):
        write_run_logs(tmp_path / "bad", **d)
    assert not (tmp_path / "bad").exists()


def test_zero_quaternion_is_refused(tmp_path: Path) -> None:
    d = synthetic_run(10)
    d["quaternion_wxyz"] = np.zeros((10, 4))
    with pytest.raises(InputError, match="zero quaternion"):
        write_run_logs(tmp_path / "q", **d)


def test_readers_name_missing_things(run, tmp_path: Path) -> None:
    with pytest.raises(InputError, match="has no component"):
        read_rrd_scalars(run[0].rrd, "series/nothing/simulation")
    with pytest.raises(InputError, match="is not a file"):
        read_mcap(tmp_path / "none.mcap")
    with pytest.raises(InputError, match="status.json"):
        read_status(tmp_path)


# --------------------------------------------------------------------------------------------
# magstab view


def _cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "magstab.cli", *args], capture_output=True, text=True, timeout=120, env=env)


def test_view_without_a_display_prints_how_to_open(run) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = _cli("view", str(run[0].directory), env=env)
    assert out.returncode == 0, out.stderr
    assert "no display" in out.stdout and "rerun" in out.stdout and str(run[0].rrd) in out.stdout
    assert "--web" in out.stdout


def test_view_print_command(run) -> None:
    out = _cli("view", "--web", "--web-port", "9123", "--print-command", str(run[0].rrd))
    assert out.returncode == 0, out.stderr
    cmd = out.stdout.split()
    assert cmd[0].endswith("rerun") and "--serve-web" in cmd and "9123" in cmd and cmd[-1] == str(run[0].rrd)


def test_view_bad_file_exits_2(tmp_path: Path) -> None:
    out = _cli("view", str(tmp_path / "none.rrd"))
    assert out.returncode == 2 and "none.rrd" in out.stderr
    mcap = tmp_path / "x.mcap"
    mcap.write_bytes(b"")
    out = _cli("view", str(mcap))
    assert out.returncode == 2 and "Foxglove" in out.stderr


@pytest.mark.slow
def test_a_hundred_thousand_samples_round_trip(tmp_path: Path) -> None:
    d = synthetic_run(100_000)
    p = write_run_logs(tmp_path / "big", **d)
    t, v = read_rrd_scalars(p.rrd, "series/deviation_deg/simulation")
    assert t.shape == (100_000,) and np.array_equal(v, d["series"]["deviation_deg"])
    log = read_mcap(p.mcap, topics=["/series"])
    assert len(log.messages["/series"]) == 100_000
