"""Errors in their hierarchy with the command line's message, the GIL
released during long calls, Ctrl-C, progress bars, and no signal handler
of the library's own."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import qosnav
from conftest import run_cli


def cli_error(binary: Path, *args: str) -> str:
    """The command line's one-line error, without its `qosnav: error: `."""
    out = run_cli(binary, *args)
    assert out.returncode == 2, out.stderr
    line = out.stderr.strip()
    assert line.startswith("qosnav: error: ")
    return line.removeprefix("qosnav: error: ")


def test_the_hierarchy() -> None:
    for cls in [qosnav.ScenarioError, qosnav.UsageError, qosnav.PlanError, qosnav.SimulationError]:
        assert issubclass(cls, qosnav.QosnavError)
    assert issubclass(qosnav.ScenarioError, ValueError)
    assert issubclass(qosnav.UsageError, ValueError)
    assert not issubclass(qosnav.PlanError, ValueError)


def test_a_scenario_error_is_the_command_s_line(qosnav_bin: Path, root: Path, tmp_path: Path) -> None:
    s = json.loads((root / "scenarios/paper.json").read_text())
    s["planning"]["slot_slack"] = 0.5
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(s))
    want = cli_error(qosnav_bin, "validate", "--scenario", str(file))
    with pytest.raises(qosnav.ScenarioError) as from_file:
        qosnav.World.from_file(file)
    assert str(from_file.value) == want
    assert "planning.slot_slack" in want
    with pytest.raises(ValueError) as from_dict:
        qosnav.World.from_dict(s)
    assert str(from_dict.value) == want


def test_a_missing_file_is_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        qosnav.World.from_file(tmp_path / "none.json")


def test_a_plan_error_is_the_command_s_line(qosnav_bin: Path, root: Path, tmp_path: Path) -> None:
    # A walled-in pocket of free cells in the middle of the hall, no
    # transport point inside: planning into it is the planner's refusal.
    s = json.loads((root / "scenarios/paper.json").read_text())
    ring = [(18, 20, 32, 21), (18, 29, 32, 30), (18, 20, 19, 30), (31, 20, 32, 30)]
    for k, (x0, y0, x1, y1) in enumerate(ring):
        s["obstacles"].append(
            {"kind": "rectangle", "name": f"ring-{k}", "min_x_m": x0, "min_y_m": y0, "max_x_m": x1, "max_y_m": y1}
        )
    file = tmp_path / "ring.json"
    file.write_text(json.dumps(s))
    args = ["--planner", "dp", "--from", "5,5", "--to", "25,25"]
    want = cli_error(qosnav_bin, "plan", "--scenario", str(file), *args)
    with pytest.raises(qosnav.PlanError) as e:
        qosnav.World.from_file(file).plan("dp", (5, 5), (25, 25))
    assert str(e.value) == want
    assert "cannot be reached" in want


def test_bad_arguments_name_themselves(root: Path) -> None:
    world = qosnav.World.from_file(root / "scenarios/paper.json")
    with pytest.raises(qosnav.UsageError, match="^method: unknown `nope`"):
        world.simulate("nope")
    with pytest.raises(qosnav.UsageError, match="^coordination: unknown"):
        world.simulate("astar", coordination="sometimes")
    with pytest.raises(qosnav.UsageError, match="^planner: unknown"):
        world.plan("rrt", (5, 5), (45, 45))
    with pytest.raises(qosnav.UsageError, match="^start: expected two numbers"):
        world.plan("dp", (5,), (45, 45))
    with pytest.raises(qosnav.UsageError, match="^goal .* outside the area"):
        world.plan("dp", (5, 5), (450, 45))
    with pytest.raises(qosnav.UsageError, match="--trials"):
        world.simulate("astar", trials=0)
    with pytest.raises(qosnav.UsageError, match="dp-load aims at a required rate"):
        world.simulate("dp-load", trials=1)


def test_long_calls_release_the_gil(root: Path) -> None:
    """While one thread simulates, another runs Python: it counts far more
    than it could if the GIL were held throughout."""
    world = qosnav.World.from_file(root / "scenarios/paper.json")
    done = threading.Event()
    ticks = 0

    def count() -> None:
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    start = time.monotonic()
    world.simulate("proposed", trials=40, duration_s=3600)
    elapsed = time.monotonic() - start
    done.set()
    counter.join()
    # About one tick per millisecond of the run; with the GIL held the
    # counter could tick only at the run's few callbacks.
    assert elapsed > 0.3, elapsed
    assert ticks > 0.2 * elapsed * 1000, (ticks, elapsed)


def test_ctrl_c_stops_a_simulation_and_leaves_nothing(root: Path, tmp_path: Path) -> None:
    # Python's own handler, as in an interactive session (a child of a job
    # run in the background inherits SIGINT ignored); the package must leave
    # it as it finds it.
    script = (
        "import signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "import qosnav\n"
        "assert signal.getsignal(signal.SIGINT) is signal.default_int_handler\n"
        f"w = qosnav.World.from_file({str(root / 'scenarios/paper.json')!r})\n"
        "print('ready', flush=True)\n"
        "try:\n"
        "    w.simulate('proposed', trials=20000, duration_s=3600)\n"
        "except KeyboardInterrupt:\n"
        "    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(0)\n"
        "sys.exit(1)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script], cwd=tmp_path, stdout=subprocess.PIPE, text=True
    )
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    code = child.wait(timeout=30)
    waited = time.monotonic() - sent
    assert code == 0 and child.stdout.read().strip() == "interrupted"
    assert waited < 2.0, waited
    assert os.listdir(tmp_path) == []


def test_progress_shows_a_bar_when_tqdm_is_there(root: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("tqdm")
    world = qosnav.World.from_file(root / "scenarios/paper.json")
    quiet = world.simulate("astar", trials=4, duration_s=600)
    assert capsys.readouterr().err == ""
    shown = world.simulate("astar", trials=4, duration_s=600, progress=True)
    err = capsys.readouterr().err
    assert "astar" in err and "4/4" in err, err
    assert shown == quiet


def test_no_signal_handler_is_installed(root: Path) -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    qosnav.World.from_file(root / "scenarios/paper.json").simulate("astar", trials=2, duration_s=60)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
