"""How far a draped sheet's well moves under a plane tilt, measured beside the geometry.

The position controller feeds forward the tilt that puts a draped module's well under an
off-centre target, with the well's shift per radian from the geometry of a point load on a
slack string (``control.position.well_shift_per_rad``). This measures it on the fabric:
for each object and tilt, the object starts at rest at M3's centre (2x2), M3's corners hold
the paper's plane for that tilt about one axis (ramped over 1 s), and after ``--settle-s``
the object's offset from the centre is printed beside the prediction. Usage::

    python scripts/measure_well_shift.py [--objects sphere,cube] [--tilts 0.05,0.1,0.2]
        [--settle-s 8] [--config src/mantagrid/data/fabric-draped-fitted.yaml]
"""

from __future__ import annotations

import argparse

import numpy as np

from mantagrid.control.position import PositionController, well_shift_per_rad
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig, load_config

MODULE = 3


def settled_offset(
    config: FabricPlatformConfig, name: str, tilt: float, axis: int, settle_s: float
) -> tuple[float, float]:
    """The object's offset from M3's centre along ``axis`` after the tilt has been held,
    and its speed then (m/s)."""
    layout = Layout(2, 2)
    centre = layout.module_center(MODULE)
    platform = FabricPlatform(layout, config)
    try:
        obs = platform.reset(Scene((PlacedObject(get_object(name), *centre),)))
        controller = PositionController(layout, MODULE)
        theta = (tilt, 0.0) if axis == 0 else (0.0, tilt)
        corners = controller.plane_commands(*theta)
        commands = np.zeros(layout.n_actuators)
        periods = int(round(settle_s / platform.control_period_s))
        ramp = int(round(1.0 / platform.control_period_s))
        track = []
        for k in range(periods):
            for a, c in zip(controller.actuators, corners, strict=True):
                commands[a] = c * min(1.0, (k + 1) / ramp)
            obs = platform.apply(commands)
            track.append(obs.objects[name].xy)
        end = np.asarray(track[-10:])
        speed = float(np.linalg.norm(end[-1] - end[0]) / (9 * platform.control_period_s))
        return float(track[-1][axis] - centre[axis]), speed
    finally:
        platform.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="sphere,cube")
    parser.add_argument("--tilts", default="0.05,0.1,0.2")
    parser.add_argument("--settle-s", type=float, default=8.0)
    parser.add_argument("--axis", type=int, default=0, choices=(0, 1))
    parser.add_argument("--config", default="src/mantagrid/data/fabric-draped-fitted.yaml")
    args = parser.parse_args()
    config = load_config(args.config)
    slack = getattr(config.fabric, "slack_ratio", 1.0)
    k = well_shift_per_rad(slack, Layout(2, 2).pitch_m)
    print(f"slack {slack}: predicted shift {k:.3f} m per rad (towards the lowered side)")
    print("object | tilt rad | predicted m | measured m | measured / predicted | speed m/s")
    for name in args.objects.split(","):
        for tilt in (float(t) for t in args.tilts.split(",")):
            offset, speed = settled_offset(config, name, tilt, args.axis, args.settle_s)
            predicted = -k * tilt  # a positive tilt raises the +x corners: the well goes -x
            ratio = offset / predicted if predicted else float("nan")
            print(
                f"{name} | {tilt:.3f} | {predicted:+.3f} | {offset:+.3f} | {ratio:.2f} "
                f"| {speed:.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
