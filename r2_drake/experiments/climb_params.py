"""The climb experiment's parameters (`ClimbParams`, loadable from YAML) and their checks."""

import dataclasses

import numpy as np

from r2_drake.errors import ConfigError
from r2_drake.yaml_config import load_checked

LEGS = ("r2/left_leg", "r2/right_leg")  # the climbing limbs, in the order they alternate


@dataclasses.dataclass
class ClimbParams:
    station: str = "climb.yaml"  # station config (diagrams/)
    # count; step k grasps handrail_k, legs alternating (right first): at most the station's
    # handrails after handrail_0 (`check_steps`)
    steps: int = 2
    pelvis_start: list[float] = dataclasses.field(
        default_factory=lambda: [0.3, 0.0, 1.2])  # m, r2/robot_world in world at t = 0
    pelvis_ahead: float = 0.3  # m, pelvis kept this far ahead (+x) of the base handrail
    hover_start: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, -0.3, 0.2])  # m, free right tip from handrail_0's point
    approach_height: float = 0.12  # m, above the grasp point before lowering
    lift_height: float = 0.12  # m, first move of a released gripper
    operator_error: list[float] = dataclasses.field(
        default_factory=lambda: [0.02, -0.015, 0.0])  # m, operator's place minus the true one
    # count: the frames one camera reading averages (plant.camera: 10 frames at 20 Hz, 0.5 s)
    sensor_frames: int = 10
    # count: the frames of a leg's bias calibration on the base handrail (its first step)
    calibration_frames: int = 40
    calibration_wait: float = 2.0  # s, still over them (40 frames at 20 Hz)
    servo_period: float = 0.5  # s, the visual servo's rate (2 Hz)
    servo_tolerance: float = 0.002  # m, corrections below this end the approach's servoing
    servo_max_corrections: int = 5  # count
    # m, s, s: a servo reading waits until the tip (measured kinematics) moves less than
    # settle_tolerance in settle_period, at most settle_timeout
    settle_tolerance: float = 0.00005
    settle_period: float = 0.2
    settle_timeout: float = 2.0
    # m: the jaws close only when the camera sees the rail this close (plant.grasp's capture)
    capture_radius: float = 0.015
    stiff: list[float] = dataclasses.field(default_factory=lambda: [20.0, 1.2])  # wn, zeta
    soft: list[float] = dataclasses.field(default_factory=lambda: [0.5, 1.5])  # wn, zeta
    # wn, zeta of the carried upper body (waist, arms): held, not moved. At the legs' wn 20
    # the waist's and shoulders' damping, sized on their large M_jj (342 and 217 N m s/rad),
    # is more than their 400 rad/s velocity loops render: the hold oscillated and saturated
    # within 0.4 s (measured); at wn 8 it is about a third.
    upper_body: list[float] = dataclasses.field(default_factory=lambda: [8.0, 1.0])
    # Gravity factor of the base leg: with ARGOS through the centre of mass and the body as
    # the gravity root, this compensates the base leg's own weight only (0: the paper's
    # "effectively offloaded", which leaves that weight to the feedback).
    base_gravity_scale: float = 1.0
    strong: float = 100.0  # N m, base leg feedback torque limit
    weak: float = 20.0  # N m, reaching leg feedback torque limit
    lift_duration: float = 1.0  # s
    reach_duration: float = 7.0  # s
    lower_duration: float = 1.5  # s
    seat_timeout: float = 2.0  # s, for the grip's switch after the jaws begin to close
    grasp_wait: float = 1.0  # s, after the grip locked, before the base switch
    settle_duration: float = 1.0  # s, re-commanding the joints to where they are
    blend_wait: float = 2.0  # s, for limits and dynamics to blend after the switch
    jaw_closed: float = -0.03  # rad, onto the bar (the plates touch it just past 0)
    jaw_open: float = 0.5  # rad, wide open (positive opens; the limit is 0.75)
    jaw_contact: float = 0.04  # rad, the plates just short of the bar, before the squeeze
    # s, a jaw stroke; closing straight onto the bar in 0.5-1.5 s slammed the plates on it and
    # jolted the base leg (an 8 N m step between 5 kHz torque commands, measured), so the
    # jaws come up to the bar, then squeeze it slowly.
    jaw_duration: float = 1.0
    squeeze_duration: float = 1.0  # s
    startup_wait: float = 1.0  # s, holding the initial posture before the first goal
    # Targets the run is judged against (summary.json, tests)
    # m, the tip before the jaws close: 1 mm, ten times tighter than the paper's "< 1 cm" (IV-A)
    target_grasp_error_m: float = 0.001
    # |feedback| / limit in the first second: the run starts at rest (station/rest.py: the
    # springs already carry the posture's load)
    target_start_feedback_ratio: float = 0.2
    # N m between consecutive 5 kHz commands: 3 % of the leg drive's 330 N m (a one-tick jolt
    # a person would feel; measured with the latch's closure-following pull: 0.6 N m on the
    # legs alone, 1.1 N m on the whole robot, over three steps)
    target_max_torque_step_nm: float = 10.0
    # m, the tip's travel on every step after the first (which starts between rails): the
    # paper's "reach over 1 m" (IV-A)
    target_reach_m: float = 1.0
    # rad, every joint but the legs' from its command over the run (the truth): the upper body
    # is carried, not swung
    target_upper_body_error_rad: float = 0.005

    def check(self) -> None:
        """ValueError naming the field for values out of range."""
        p = self
        if not p.steps >= 1:
            raise ConfigError(f"steps = {p.steps}; allowed >= 1")
        for name in ("sensor_frames", "calibration_frames"):
            if not (isinstance(getattr(p, name), int) and getattr(p, name) >= 1):
                raise ConfigError(f"{name} = {getattr(p, name)}; must be an integer >= 1")
        for name in ("approach_height", "lift_height", "servo_period",
                     "calibration_wait", "servo_tolerance", "capture_radius",
                     "settle_tolerance", "settle_period", "settle_timeout",
                     "strong", "weak", "lift_duration", "reach_duration", "lower_duration",
                     "seat_timeout", "settle_duration",
                     "jaw_duration", "squeeze_duration"):
            value = getattr(p, name)
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"{name} = {value}; must be > 0")
        for name in ("stiff", "soft", "upper_body"):
            value = getattr(p, name)
            if len(value) != 2 or min(value) <= 0:
                raise ConfigError(f"{name} = {value}; expected [natural frequency > 0 (rad/s), "
                                  "damping ratio > 0]")
        for name in ("pelvis_start", "hover_start", "operator_error"):
            if len(getattr(p, name)) != 3:
                raise ConfigError(f"{name} = {getattr(p, name)}; expected [x, y, z] (m)")
        if not 0.0 <= p.base_gravity_scale <= 1.0:
            raise ConfigError(f"base_gravity_scale = {p.base_gravity_scale}; allowed [0, 1]")

    def check_steps(self, handrails: int) -> None:
        """ValueError if the run has fewer handrails than `steps` + 1 (the start's too)."""
        if not 1 <= self.steps <= handrails - 1:
            raise ConfigError(f"steps = {self.steps}; allowed 1..{handrails - 1} (handrail_1.."
                              f"handrail_{handrails - 1}: the station's world.handrails has "
                              f"{handrails})")


def load_climb_params(filename) -> ClimbParams:
    return load_checked(ClimbParams, filename)
