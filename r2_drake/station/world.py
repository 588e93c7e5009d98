"""World: what acts on, or measures, the simulated world rather than the robot.

The supervisor commands R2 and reads what R2 senses; everything else a simulation does is
here, under its own name, so that a script's use of it is plain to see: the person's tap
(`obstacle`), sensor and drive faults injected while the simulation runs, and the
simulator's ground truth (true poses, what each gripper holds, the plant and its context)
for metrics and tests. It belongs to the station package: it writes the
contexts of the station's plant, tap and fault injectors between simulator steps.
"""

from pydrake.math import RigidTransform

from r2_drake.station.builder import Station
from r2_drake.station.fault_api import StationFaults


class World:
    def __init__(self, station: Station, root_context):
        self.station, self.root_context = station, root_context
        self._plant, self._r2 = station.plant, station.side.r2
        self._plant_context = self._plant.GetMyMutableContextFromRoot(root_context)
        self._welds = station.side.welds
        self._faults = StationFaults(station, root_context)

    @property
    def time(self) -> float:
        return self.root_context.get_time()

    # --- ground truth -------------------------------------------------------------------
    def ground_truth(self):
        """(plant, its context): the simulated world as it is, for scoring an experiment
        (true tip positions, contact forces), never for control."""
        return self._plant, self._plant_context

    def frame_pose(self, frame: str) -> RigidTransform:
        """X_WF of one of R2's frames in the (true) plant."""
        return self._plant.GetFrameByName(frame, self._r2).CalcPoseInWorld(self._plant_context)

    def grasp_target_pose(self, target: str) -> RigidTransform:
        """X_WG of a grasp target's `grasp` frame (a handrail of the world)."""
        instance = self._plant.GetModelInstanceByName(
            self.station.side.world.grasp_targets[target])
        return self._plant.GetFrameByName("grasp", instance).CalcPoseInWorld(
            self._plant_context)

    # --- grasping (the grip's physics is the plant's GraspLatch; this only reads it) ---
    def held(self) -> dict[str, str | None]:
        """What each gripper holds."""
        return self._welds.held(self._plant, self._plant_context)

    # --- the person ---------------------------------------------------------------------
    def tap(self, start: float) -> None:
        """The person taps R2 from time `start` (s); stations with an obstacle only."""
        obstacle = self.station.side.obstacle
        if obstacle is None:
            raise ValueError("tap: the station config has no `obstacle` (the person)")
        obstacle.tap.apply(obstacle.tap.GetMyMutableContextFromRoot(self.root_context), start)

    # --- faults -------------------------------------------------------------------------
    def inject_fault(self, signal: str, joint: str, kind: str, start: float | None = None,
                     duration: float = 0.0, value: float = 0.0):
        """Injects a fault into the running simulation, as a `faults:` entry would
        (`FaultConfig`: signal, joint (a load cell for load_cell), kind, start [s, default
        now, not before now], duration [s, 0: until cleared], value); returns it. Refused
        (ValueError naming the field, the value and what is allowed) when bad, or when no
        injector carries it: build the station with `fault_injection: true`."""
        return self._faults.inject(signal, joint, kind, self.time if start is None else start,
                                   duration, value, self.time)

    def clear_faults(self) -> None:
        """Removes every fault (the config's and injected ones) from now on; faults the
        drives latched stay latched."""
        self._faults.clear()

    def faults(self):
        """The faults now in the station, config's and injected (`FaultConfig`s)."""
        return self._faults.active()
