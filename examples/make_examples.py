"""Generate the scenarios of the paper's Examples 4 and 5 (shipped as package data in src/fuzzloc/data/, linked from examples/).

The paper does not print its 14-robot and 10-robot data; these are simulated groups of the
same sizes, with the ground truth, so that every figure can mark the true positions.
Peaks are the exact values rounded to doubles (the paper's r = 1 cut is the crisp pose; here the
rounding leaves the r = 1 cuts inconsistent by a few ulps, and that level comes out empty), and the spreads grow
with the distance: near robots are measured precisely, distant ones roughly, which is what
the joint contraction exploits ("distant robots learn through near ones").

Run: python examples/make_examples.py   (deterministic: the same files every time)
"""

import pathlib

from fuzzloc import save_scenario, simulate

HERE = pathlib.Path(__file__).resolve().parents[1] / "src" / "fuzzloc" / "data"  # package data


def main():
    ex4 = simulate(14, seed=4, measure=("azimuth", "distance"), angle_spread=0.04, distance_spread=0.08,
                   distance_floor=0.2, noise=False, size=100.0)
    ex4.name = "paper-example-4-fourteen-robots"
    ex4.meta["source"] = "simulated for the paper's Example 4 (14 robots, azimuths and distances)"
    save_scenario(ex4, HERE / "paper-example-4.json")
    ex5 = simulate(10, seed=5, measure=("bearing", "distance"), angle_spread=0.04, distance_spread=0.08,
                   distance_floor=0.2, noise=False, size=100.0)
    ex5.name = "paper-example-5-ten-robots"
    ex5.meta["source"] = "simulated for the paper's Example 5 (10 robots, bearings and distances)"
    save_scenario(ex5, HERE / "paper-example-5.json")
    print("wrote", HERE / "paper-example-4.json", "and", HERE / "paper-example-5.json")


if __name__ == "__main__":
    main()
