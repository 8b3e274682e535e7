"""terrell bench: the records of tables 1 and 2 (structure and sanity only, no timing claims)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from terrell import bench
from terrell.cli import main
from terrell.physics.light import camera_frame_directions

TINY = (32, 18)


def _finite_positive(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0


@pytest.fixture(scope="module")
def records(renderer):
    settings = bench.BenchSettings(
        size=TINY, frames=1, warmup=0, samples=1, train_cars=1, coverage=True
    )
    machine, recs = bench.run_bench(
        (1, 2), settings, objects=("cube", "sphere", "train"), renderer=renderer
    )
    return machine, recs, settings


def test_record_structure(records, gl):
    machine, recs, _ = records
    assert machine["gl_renderer"] and machine["gl_version"] and machine["cpu"]
    t1 = [r for r in recs if r["table"] == 1]
    t2 = [r for r in recs if r["table"] == 2]
    assert len(t1) == 3 * len(bench.BETAS) * len(bench.MODES)
    assert len(t2) == 3 * len(bench.MOTIONS) * len(bench.SHADINGS)
    assert {(r["scene"], r["beta"], r["mode"]) for r in t1} == {
        (o, b, m) for o in ("cube", "sphere", "train") for b in bench.BETAS for m in bench.MODES
    }
    assert {(r["scene"], r["motion"], r["shading"]) for r in t2} == {
        (o, m, s)
        for o in ("cube", "sphere", "train")
        for m in bench.MOTIONS
        for s in bench.SHADINGS
    }
    for rec in recs:
        assert set(bench.RECORD_KEYS) <= set(rec)
        for key in ("frame_ms", "fps", "baseline_ms", "ratio", "baseline_fps"):
            assert _finite_positive(rec[key]), (key, rec)
        assert isinstance(rec["primitives"], int) and rec["primitives"] > 0
        assert rec["baseline_primitives"] == rec["triangles"]  # the plain path draws each once
        assert rec["ratio"] == pytest.approx(rec["frame_ms"] / rec["baseline_ms"], rel=1e-2)
        assert 0.0 <= rec["coverage"] <= 1.0
        assert rec["python_ms"] is not None and rec["python_ms"] >= 0.0
        assert rec["compute_ms"] is not None and rec["compute_ms"] >= 0.0
        assert (rec["width"], rec["height"]) == TINY
        assert _finite_positive(rec["apparent_baseline_ms"])
        assert rec["ratio_apparent"] == pytest.approx(
            rec["frame_ms"] / rec["apparent_baseline_ms"], rel=1e-2
        )
    for rec in t1:
        # The apparent scene draws the same triangles where they appear: at rest that is the
        # ordinary picture; at 0.99c the sphere (small triangles, nearly straight edges) covers
        # what the relativistic frame covers, where the plain camera sees nothing.
        if rec["beta"] == 0.0:
            assert rec["apparent_baseline_coverage"] == pytest.approx(
                rec["baseline_coverage"], abs=0.02
            )
        elif rec["scene"] == "sphere":
            assert rec["baseline_coverage"] == 0.0
            assert rec["apparent_baseline_coverage"] == pytest.approx(rec["coverage"], abs=0.05)
        assert rec["motion"] == "camera" and rec["shading"] == "phong"
        assert rec["camera_beta"] == pytest.approx(rec["beta"])
        assert rec["mean_iterations"] is None
        assert rec["paper_fps"] == bench.PAPER_TABLE1[(rec["scene"], rec["beta"])][rec["mode"]]
        if rec["beta"] > 0:
            assert _finite_positive(rec["ratio_rest_baseline"])
        if rec["mode"] == "off":
            assert rec["primitives"] <= rec["triangles"]
    for rec in t2:
        assert rec["mode"] == "adaptive" and rec["camera_beta"] == 0.0
        assert rec["paper_fps"] == bench.PAPER_TABLE2[(rec["scene"], rec["motion"])][rec["shading"]]
        assert math.isfinite(rec["mean_iterations"]) and rec["mean_iterations"] >= 1.0
        assert rec["unconverged"] == 0
        assert rec["max_vertex_speed"] < 1.0
        assert rec["solver"] == ("closed-form" if rec["motion"] == "linear" else "newton")
    # The cube has its 12 triangles, the sphere 1,520, as in the paper.
    assert {r["triangles"] for r in recs if r["scene"] == "cube"} == {12}
    assert {r["triangles"] for r in recs if r["scene"] == "sphere"} == {1520}


def test_report_formats(records):
    machine, recs, settings = records
    text = json.dumps(bench._json_clean({"machine": machine, "records": recs}), allow_nan=False)
    doc = json.loads(text)
    doc["settings"] = {"size": list(settings.size), "frames": 1, "warmup": 0, "train_cars": 1}
    md = bench.markdown_from_document(doc)
    assert "llvmpipe" in md or machine["gl_renderer"] in md
    lines = [line for line in md.splitlines() if line.startswith("| ") and "(" in line]
    assert len([line for line in lines if "paper fps" not in line]) == len(recs)
    assert "| 306 |" in md and "| 37 |" in md  # paper fps beside the rows


def test_scenes_aim_and_stay_subluminal():
    settings = bench.BenchSettings(size=TINY, frames=1, warmup=0, train_cars=1)
    for name in bench.TABLE1_OBJECTS:
        for beta in bench.BETAS:
            scene, t0 = bench.table1_scene(name, beta, settings)
            cam = scene.camera
            target = bench._layout(name, 1).target
            q = np.asarray(target) - cam.position_at(t0)
            Q = camera_frame_directions(q[None], cam.velocity_at(t0))[0][0]
            f = cam.forward_at(t0)
            # The target appears in the view direction (azimuth about +y).
            assert abs(math.atan2(f[0] * Q[2] - f[2] * Q[0], f[0] * Q[0] + f[2] * Q[2])) < 1e-6
    for name in bench.TABLE2_OBJECTS:
        for motion in bench.MOTIONS:
            _, _, notes = bench.table2_scene(name, motion, "phong", settings)
            assert notes["max_vertex_speed"] < 1.0


def test_cli_quick_json(capsys):
    code = main(
        ["bench", "--quick", "--size", "32x18", "--frames", "1", "--warmup", "0"]
        + ["--table", "2", "--objects", "cube", "--json"]
    )
    out = capsys.readouterr().out
    assert code == 0
    doc = json.loads(out)
    assert len(doc["records"]) == 4
    assert all(r["table"] == 2 and r["scene"] == "cube" for r in doc["records"])
    assert doc["machine"]["gl_version"]


def test_precision_option_sets_every_rows_retarded_time_precision():
    settings = bench.BenchSettings(size=TINY, frames=1, warmup=0, train_cars=1)
    assert {c.scene.retarded_time.precision for c in bench.cases((2,), settings)} == {"single"}
    settings.precision = "double"
    rows = bench.cases((2, 4), settings, objects=["cube"])
    assert rows and all(c.scene.retarded_time.precision == "double" for c in rows)


def test_cli_bad_frames(capsys):
    assert main(["bench", "--frames", "0"]) == 2
    assert "--frames" in capsys.readouterr().err


def test_bench_tables_script_saves_and_reprints_a_run(tmp_path, capsys):
    # benchmarks/bench_tables.py takes terrell bench's options (and checks them alike),
    # writes the JSON document and re-prints its tables from the file.
    import importlib.util

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_tables.py"
    spec = importlib.util.spec_from_file_location("bench_tables", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--frames", "0"]) == 2
    assert "--frames" in capsys.readouterr().err
    saved = tmp_path / "run.json"
    args = ["--quick", "--size", "32x18", "--frames", "1", "--warmup", "0", "--table", "1"]
    assert script.main([*args, "--objects", "cube", "--save-json", str(saved)]) == 0
    printed = capsys.readouterr().out
    assert len(json.loads(saved.read_text())["records"]) == 6
    assert script.main(["--markdown", str(saved)]) == 0
    reprinted = capsys.readouterr().out
    assert "Table 1" in reprinted and "cube (12)" in reprinted
    assert reprinted.split("### Table 1")[1] in printed


def test_table3_times_each_retarded_time_strategy(renderer):
    settings = bench.BenchSettings(size=TINY, frames=1, warmup=2, samples=1, coverage=False)
    _, recs = bench.run_bench((3,), settings, objects=("sphere",), renderer=renderer)
    want = [(m, s, g) for m in bench.MOTIONS for s, g in bench.STRATEGIES[m]]
    assert [(r["motion"], r["solver"], r["initial_guess"]) for r in recs] == want
    for rec in recs:
        assert rec["table"] == 3 and rec["unconverged"] == 0
        assert _finite_positive(rec["frame_ms"]) and rec["compute_ms"] >= 0.0
        assert rec["mean_iterations"] >= 1.0
    by = {(r["motion"], r["solver"], r["initial_guess"]): r for r in recs}
    # the closed form takes one step per vertex; Newton from the extrapolated guess needs
    # fewer iterations than from t = t^ (guess 1), as in the paper's fig. 11
    assert by[("linear", "closed-form", "current")]["mean_iterations"] == 1.0
    for motion in bench.MOTIONS:
        assert (
            by[(motion, "newton", "extrapolate")]["mean_iterations"]
            < by[(motion, "newton", "current")]["mean_iterations"]
        )
    row = bench.format_row(by[("rotating", "newton", "extrapolate")])
    assert row.startswith("| sphere (1,520) | rotating 0.9c | newton | extrapolate |")
