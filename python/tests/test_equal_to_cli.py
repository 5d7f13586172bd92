"""Every function of the package against the command line on the same
inputs: the same numbers, bit for bit, and the same fields."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest

import qosnav
from conftest import run_cli


def cli_ok(binary: Path, *args: str) -> str:
    out = run_cli(binary, *args)
    assert out.returncode == 0, out.stderr
    return out.stdout


def read_csv(text: str) -> tuple[list[str], list[list[str]]]:
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


@pytest.mark.parametrize(
    ("scenario", "seed", "trial", "shadowing"),
    [
        ("scenarios/paper.json", 3, 2, True),
        ("scenarios/paper.json", 0, 0, False),
        ("scenarios/two-bs.json", 1, 5, True),
    ],
)
def test_radio_map_is_the_command_s(
    qosnav_bin: Path, root: Path, scenario: str, seed: int, trial: int, shadowing: bool
) -> None:
    flags = ["--seed", str(seed), "--trial", str(trial)]
    if not shadowing:
        flags.append("--no-shadowing")
    header, rows = read_csv(cli_ok(qosnav_bin, "radio-map", "--scenario", scenario, *flags))
    m = qosnav.World.from_file(root / scenario).radio_map(seed, trial, shadowing)
    ny, nx = m["snr_db"].shape
    assert len(rows) == nx * ny
    assert m["x_m"].shape == (nx,) and m["y_m"].shape == (ny,)
    col = {name: [row[k] for row in rows] for k, name in enumerate(header)}
    # Rows are j outer, i inner: the arrays' row-major order.
    for name in ["snr_db", "se_bps_hz"]:
        want = np.array([float(v) for v in col[name]]).reshape(ny, nx)
        assert m[name].dtype == np.float64
        assert np.array_equal(m[name], want), name
    assert m["free"].dtype == np.bool_
    assert np.array_equal(m["free"], np.array([v == "1" for v in col["free"]]).reshape(ny, nx))
    xs = np.array([float(v) for v in col["x_m"]]).reshape(ny, nx)
    ys = np.array([float(v) for v in col["y_m"]]).reshape(ny, nx)
    assert np.array_equal(xs[0], m["x_m"]) and np.array_equal(ys[:, 0], m["y_m"])
    # The row index grows with +y.
    assert m["y_m"][1] > m["y_m"][0]
    if "serving_bs" in header:
        want = np.array([int(v) for v in col["serving_bs"]]).reshape(ny, nx)
        assert np.array_equal(m["serving_bs"], want)
        assert set(np.unique(m["serving_bs"])) == {0, 1}
    else:
        assert "serving_bs" not in m


@pytest.mark.parametrize(
    ("planner", "start", "goal", "seed", "trial", "slack"),
    [
        ("dp", (5.0, 5.0), (45.0, 45.0), 0, 0, None),
        ("astar", (5.0, 5.0), (45.0, 45.0), 1, 3, None),
        ("dp", (10.0, 40.0), (40.0, 12.5), 2, 1, 1.6),
    ],
)
def test_plan_is_the_command_s(
    qosnav_bin: Path,
    root: Path,
    planner: str,
    start: tuple[float, float],
    goal: tuple[float, float],
    seed: int,
    trial: int,
    slack: float | None,
) -> None:
    flags = ["--seed", str(seed), "--trial", str(trial)]
    if slack is not None:
        flags += ["--slack", str(slack)]
    text = cli_ok(
        qosnav_bin,
        "plan",
        "--scenario",
        "scenarios/paper.json",
        "--planner",
        planner,
        "--from",
        f"{start[0]},{start[1]}",
        "--to",
        f"{goal[0]},{goal[1]}",
        *flags,
    )
    world = qosnav.World.from_file(root / "scenarios/paper.json")
    got = world.plan(planner, start, goal, seed=seed, trial=trial, slack=slack)
    assert got == json.loads(text)
    assert list(got) == ["planner", "slots", "slot_s", "objective", "cells"]


@pytest.mark.parametrize(
    ("scenario", "method", "coordination"),
    [
        ("scenarios/paper.json", "proposed", None),
        ("scenarios/paper.json", "astar", "reservations"),
        ("scenarios/paper-aisles-qos.json", "dp-outage", None),
    ],
)
def test_simulate_is_the_command_s(
    qosnav_bin: Path, root: Path, tmp_path: Path, scenario: str, method: str, coordination: str | None
) -> None:
    out, trace = tmp_path / "s.json", tmp_path / "t.csv"
    flags = ["--trials", "3", "--seed", "7", "--duration-s", "300"]
    if coordination:
        flags += ["--coordination", coordination]
    cli_ok(
        qosnav_bin, "simulate", "--scenario", scenario, "--method", method,
        *flags, "--out", str(out), "--trace", str(trace),
    )
    world = qosnav.World.from_file(root / scenario)
    got = world.simulate(
        method, trials=3, seed=7, duration_s=300, coordination=coordination, trace=True
    )
    columns = got.pop("trace")
    # Field for field, in the file's order, every number the file's.
    want = json.loads(out.read_text())
    assert got == want
    assert list(got) == list(want)
    assert list(got["summary"]) == list(want["summary"])
    header, rows = read_csv(trace.read_text())
    assert list(columns) == header
    for k, name in enumerate(header):
        values = np.array([float(row[k]) for row in rows])
        assert np.array_equal(columns[name].astype(np.float64), values), name
    if "outage" in header:
        assert columns["outage"].dtype == np.bool_


def test_the_paper_s_scenario_round_trips(root: Path) -> None:
    world = qosnav.World.from_file(root / "scenarios/paper.json")
    s = world.scenario
    assert s["agvs"]["count"] == 3
    again = qosnav.World.from_dict(s)
    assert again.scenario == s
    assert again.plan("dp", (5, 5), (45, 45)) == world.plan("dp", (5, 5), (45, 45))


def sionna_array(nx: int, ny: int, txs: int) -> np.ndarray:
    """A path gain in Sionna's layout [num_tx, cells_y, cells_x], free space
    from one transmitter per layer, f32 as Sionna writes it."""
    x = (np.arange(nx) + 0.5) * 1.0
    y = (np.arange(ny) + 0.5) * 1.0
    layers = []
    for t in range(txs):
        tx, ty = 10.0 + 30.0 * t, 25.0
        d = np.hypot(x[None, :] - tx, y[:, None] - ty) + 1.0
        layers.append((3e8 / 6e9 / (4 * np.pi * d)) ** 2)
    return np.stack(layers).astype(np.float32)


@pytest.mark.parametrize(("scenario", "tx"), [("scenarios/paper.json", 1), ("scenarios/two-bs.json", None)])
def test_an_array_is_read_as_its_npy_file_is(
    qosnav_bin: Path, root: Path, tmp_path: Path, scenario: str, tx: int | None
) -> None:
    array = sionna_array(50, 50, 2)
    npy = tmp_path / "gain.npy"
    np.save(npy, array)
    s = json.loads((root / scenario).read_text())
    s["radio"]["import"] = {
        "format": "npy",
        "path": str(npy),
        "center_m": [25, 25],
        "size_m": [50, 50],
        "cell_size_m": [1, 1],
    }
    if tx is not None:
        s["radio"]["import"]["tx"] = tx
    file = tmp_path / "imported.json"
    file.write_text(json.dumps(s))
    from_file = qosnav.World.from_file(file).radio_map(seed=2, trial=1)
    world = qosnav.World.from_file(root / scenario)
    in_memory = world.with_radio_map(
        array, center_m=(25, 25), size_m=(50, 50), cell_size_m=(1, 1), tx=tx
    ).radio_map(seed=2, trial=1)
    assert from_file.keys() == in_memory.keys()
    for name in from_file:
        assert np.array_equal(from_file[name], in_memory[name]), name
    # And the command line reads the file to the same numbers.
    header, rows = read_csv(
        cli_ok(qosnav_bin, "radio-map", "--scenario", str(file), "--seed", "2", "--trial", "1")
    )
    snr = np.array([float(r[header.index("snr_db")]) for r in rows]).reshape(100, 100)
    assert np.array_equal(snr, in_memory["snr_db"])
    if tx is not None:
        # A 2-D array is one transmitter's layer: transmitter 1's, here.
        flat = world.with_radio_map(array[tx], (25, 25), (50, 50), (1, 1), tx=0)
        assert np.array_equal(flat.radio_map(seed=2, trial=1)["snr_db"], in_memory["snr_db"])


@pytest.mark.parametrize(
    "estimate",
    [{"samples": 50, "noise_std_db": 2.0}, {"online": {"every_s": 60}, "noise_std_db": 1.0}],
    ids=["samples", "online"],
)
def test_estimate_is_the_command_s(
    qosnav_bin: Path, root: Path, tmp_path: Path, estimate: dict[str, object]
) -> None:
    s = json.loads((root / "scenarios/paper.json").read_text())
    s["radio"]["estimate"] = estimate
    # The online fleet learns over the scenario's duration: ten minutes here.
    s["simulation"]["duration_s"] = 600.0
    file = tmp_path / "est.json"
    file.write_text(json.dumps(s))
    out = tmp_path / "est.csv"
    cli_ok(qosnav_bin, "estimate", "--scenario", str(file), "--seed", "2", "--trial", "3", "--out", str(out))
    header, rows = read_csv(out.read_text())
    e = qosnav.World.from_file(file).estimate(seed=2, trial=3)
    ny, nx = e["snr_db"].shape
    col = {name: [row[k] for row in rows] for k, name in enumerate(header)}
    for name in ["snr_db", "snr_std_db", "se_bps_hz"]:
        assert np.array_equal(e[name], np.array([float(v) for v in col[name]]).reshape(ny, nx)), name
    assert np.array_equal(e["free"], np.array([v == "1" for v in col["free"]]).reshape(ny, nx))
    with pytest.raises(qosnav.UsageError, match="no radio.estimate section"):
        qosnav.World.from_file(root / "scenarios/paper.json").estimate()
