"""Makes the Sionna RT radio map that `scenarios/sionna-street.json` imports.

Sionna RT's own `simple_street_canyon` scene at 6 GHz with two isotropic
transmitters 10 m up in its streets; `RadioMapSolver` over the 100 m x 60 m
from the scene's point (0, 0) to (100, 60), so that the scene's frame is
the scenario's, at 1 m cells 1.5 m above the floor (an AGV's antenna), 2e6
rays per transmitter, up to 3 bounces. It writes, beside this
file:

- `street-canyon-2tx.npy`: `path_gain`, float32, [num_tx = 2, cells_y = 60,
  cells_x = 100], rows growing with +y, exactly as Sionna returns it (cells
  no ray reached hold 0);
- `street-canyon-cell-centers.npy`: `cell_centers`, float32,
  [cells_y, cells_x, 3], the solver's own centres, which the tests build
  their reference from;
- `street-canyon-buildings.json`: the scene's building meshes' footprints
  (axis-aligned bounding boxes, clipped to the map), which the scenario's
  obstacles are.

The checked-in files are this script's output; CI uses them and never runs
Sionna. To run it on a machine without a GPU (Dr.Jit's LLVM backend):

    python3 -m venv venv && venv/bin/pip install sionna-rt==2.2.0
    apt-get install libllvm19          # Debian 12
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \
        venv/bin/python scenarios/maps/sionna/make_street_canyon.py

It takes a few seconds on two cores (2.7 s measured, 180 MB peak).
"""

import json
import pathlib

import mitsuba as mi
import numpy as np

# Sionna RT picks the LLVM variant when no CUDA device exists.
import sionna.rt as rt
from sionna.rt import PlanarArray, RadioMapSolver, Transmitter, load_scene

HERE = pathlib.Path(__file__).resolve().parent
CENTER = [50.0, 30.0, 1.5]
SIZE = [100.0, 60.0]
CELL = [1.0, 1.0]
TRANSMITTERS = {"tx0": [20.0, 4.0, 10.0], "tx1": [78.0, 48.0, 10.0]}


def main() -> None:
    scene = load_scene(rt.scene.simple_street_canyon)
    scene.frequency = 6e9
    array = PlanarArray(
        num_rows=1,
        num_cols=1,
        vertical_spacing=0.5,
        horizontal_spacing=0.5,
        pattern="iso",
        polarization="V",
    )
    scene.tx_array = array
    scene.rx_array = array
    for name, position in TRANSMITTERS.items():
        scene.add(Transmitter(name=name, position=mi.Point3f(position)))
    radio_map = RadioMapSolver()(
        scene,
        center=mi.Point3f(CENTER),
        orientation=mi.Point3f(0.0, 0.0, 0.0),
        size=mi.Point2f(SIZE),
        cell_size=mi.Point2f(CELL),
        samples_per_tx=2 * 10**6,
        max_depth=3,
        seed=1,
    )
    gain = np.asarray(radio_map.path_gain.numpy(), dtype=np.float32)
    centers = np.asarray(radio_map.cell_centers.numpy(), dtype=np.float32)
    np.save(HERE / "street-canyon-2tx.npy", gain)
    np.save(HERE / "street-canyon-cell-centers.npy", centers)

    lo = [CENTER[0] - SIZE[0] / 2, CENTER[1] - SIZE[1] / 2]
    hi = [CENTER[0] + SIZE[0] / 2, CENTER[1] + SIZE[1] / 2]
    buildings = []
    for name, obj in sorted(scene.objects.items()):
        box = obj.mi_mesh.bbox()
        if box.max[2] - box.min[2] < 1.0:  # the floor
            continue
        x0, y0 = max(box.min[0], lo[0]), max(box.min[1], lo[1])
        x1, y1 = min(box.max[0], hi[0]), min(box.max[1], hi[1])
        if x0 < x1 and y0 < y1:
            corners = [round(float(v), 2) for v in (x0, y0, x1, y1)]
            buildings.append({"name": name, "min_m": corners[:2], "max_m": corners[2:]})
    (HERE / "street-canyon-buildings.json").write_text(json.dumps(buildings) + "\n")
    for k in range(gain.shape[0]):
        print(f"transmitter {k}: {int((gain[k] == 0).sum())} of {gain[k].size} cells hold 0")
    print(f"both: {int((gain == 0).sum())} zero cells")


if __name__ == "__main__":
    main()
