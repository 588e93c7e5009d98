"""The line-drawing experiment's parameters and targets (typed YAML: `--params`)."""

import dataclasses

import numpy as np

from r2_drake.errors import ConfigError
from r2_drake.yaml_config import load_checked


@dataclasses.dataclass
class DrawParams:
    station: str = "draw.yaml"  # station config (diagrams/): robot.pen_gripper, world.whiteboard
    laps: int = 3  # rectangles to draw, one Plan of four Cartesian goals each
    # Rectangle in the board's face frame: centre (x, y) and size along x, y (m).
    center: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    size: list[float] = dataclasses.field(default_factory=lambda: [0.20, 0.14])
    # N, the pen's press on the board: a contact wrench fed forward by Inverse Dynamics (the
    # commanded tip sits the felt's compression at this force behind the board face).
    press_force: float = 4.0
    press_ramp_time: float = 0.2  # s, the press force ramps up (and at the end down) this long
    # The board's friction on the pen, mu * press_force against the motion, is fed forward in
    # the contact wrench along the side being drawn; False: the feedback alone carries it.
    friction_feedforward: bool = True
    # mu the script believes: the nominal figure, the pen's felt (0.1) on the board (0.2)
    # combined as Drake does, 2 a b / (a + b) (models/README.md, "Draw experiment"); the
    # plant's own contact materials are the truth, which a sweep may set apart from it.
    friction_coefficient: float = 0.133
    tare_time: float = 0.2  # s, still in the air before pressing: the load cell's tare
    approach_distance: float = 0.03  # m, pen off the board before pressing and after lifting
    # s: the first lap starts once the pen has pressed (normal force above contact_threshold)
    # this long without a break, as a person lets the pen land before drawing; the landing
    # bounce is the approach's, not the drawing's.
    settle_time: float = 0.2
    settle_timeout: float = 2.0  # s, longest wait for that; then the laps start anyway
    side_duration: float = 0.0  # s, per side; 0: as fast as the Cartesian limits allow
    contact_threshold: float = 0.5  # N, normal force above which the pen counts as touching
    # Targets (checked in summary.json): the paper's "precision comparable to stiffer
    # industrial manipulators" (IV-B) read as 1 mm rms, 2 mm max, at wn 20, zeta 1.2 with the
    # weak torque limits.
    rms_path_error_target: float = 0.001  # m
    max_path_error_target: float = 0.002  # m
    contact_fraction_target: float = 0.95  # of the drawing samples
    # N: quasi-static contact limit for a hand (ISO/TS 15066, 140 N): a person can resist it.
    stop_force_target: float = 140.0

    def check(self) -> None:
        if not self.laps >= 1:
            raise ConfigError(f"laps = {self.laps}; must be an integer >= 1")
        if len(self.center) != 2 or not np.all(np.isfinite(self.center)):
            raise ConfigError(f"center = {self.center}; expected [x, y] (m), finite")
        if len(self.size) != 2 or not all(s > 0 for s in self.size):
            raise ConfigError(f"size = {self.size}; expected [a, b] (m), both > 0")
        for field in ("press_force", "press_ramp_time", "side_duration", "contact_threshold",
                      "settle_time", "friction_coefficient"):
            if not getattr(self, field) >= 0:
                raise ConfigError(f"{field} = {getattr(self, field)}; must be >= 0")
        for field in ("approach_distance", "settle_timeout", "tare_time",
                      "rms_path_error_target",
                      "max_path_error_target",
                      "contact_fraction_target", "stop_force_target"):
            if not getattr(self, field) > 0:
                raise ConfigError(f"{field} = {getattr(self, field)}; must be > 0")


def load_draw_params(filename) -> DrawParams:
    return load_checked(DrawParams, filename)
