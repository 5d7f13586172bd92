"""Plan on a radio map shaped as Sionna RT hands it over, and draw the plans.

A stand-in for ``RadioMapSolver``'s output: a path gain array of shape
[num_tx, cells_y, cells_x] over the paper hall, computed here with numpy
(free space from a transmitter in the hall's west, and a 25 dB shadow
behind a block of shelving). ``World.with_radio_map`` takes it as
``radio.import`` would take the same array from a ``.npy`` file; the DP and
A* then plan across the hall, and matplotlib draws both over the SNR.

    python python/examples/sionna_plan.py --out plans.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import qosnav

ROOT = Path(__file__).resolve().parents[2]


def path_gain(nx: int, ny: int, cell_m: float) -> np.ndarray:
    """Free-space path gain at 6 GHz from (10, 25) m, 10 m up, with a
    shadow 25 dB deep over x in [20, 30] m, y in [15, 35] m; float32 and
    shaped [1, ny, nx] as Sionna writes ``path_gain``."""
    x = (np.arange(nx) + 0.5) * cell_m
    y = (np.arange(ny) + 0.5) * cell_m
    d = np.sqrt((x[None, :] - 10.0) ** 2 + (y[:, None] - 25.0) ** 2 + 10.0**2)
    gain = (3e8 / 6e9 / (4 * np.pi * d)) ** 2
    shadow = (x[None, :] >= 20) & (x[None, :] <= 30) & (y[:, None] >= 15) & (y[:, None] <= 35)
    gain = np.where(shadow, gain * 10 ** (-25 / 10), gain)
    return gain[None, :, :].astype(np.float32)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("sionna_plan.png"))
    args = parser.parse_args()

    world = qosnav.World.from_file(ROOT / "scenarios" / "paper.json")
    gain = path_gain(50, 50, 1.0)
    world = world.with_radio_map(gain, center_m=(25, 25), size_m=(50, 50), cell_size_m=(1, 1))
    radio = world.radio_map()
    plans = {p: world.plan(p, (5, 25), (45, 25)) for p in ("dp", "astar")}

    fig, ax = plt.subplots(figsize=(6, 5))
    extent = (radio["x_m"][0], radio["x_m"][-1], radio["y_m"][0], radio["y_m"][-1])
    image = ax.imshow(radio["snr_db"], origin="lower", extent=extent, cmap="viridis")
    fig.colorbar(image, ax=ax, label="SNR [dB]")
    for name, plan in plans.items():
        cells = np.array(plan["cells"])
        label = f"{name}: {plan['slots']} slots, sum SE {plan['objective']:.0f}"
        ax.plot(cells[:, 0], cells[:, 1], label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right")
    fig.savefig(args.out, dpi=100)
    for name, plan in plans.items():
        print(f"{name}: {plan['slots']} slots, sum of SE {plan['objective']:.1f}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
