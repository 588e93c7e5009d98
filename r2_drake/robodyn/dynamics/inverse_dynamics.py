"""InverseDynamics: feedforward, gravity compensation and effective inertia per joint.

.. pydrake_system::

    name: InverseDynamics
    input_ports:
    - desired_state
    - desired_acceleration
    - gravity_scale
    - base (optional)
    - contact_wrench (optional)
    output_ports:
    - feedforward_torque
    - gravity_torque
    - effective_inertia
    - mass_matrix
    - base_status

Paper III-B. On the rigid model rooted at the current base (`RigidModels`), from the commanded
q, v, a of the kinematic components:

    feedforward_torque = [M(q) a + C(q, v) v + J_c(q)^T W_c]_j   gravity off
    gravity_torque     = s_j [-tau_g(q; g_B)]_j        gravity only, g expressed in the base
    effective_inertia  = M(q)_jj
    mass_matrix        = M(q)_SS                       S: the series-elastic joints

for each series-elastic joint j (order: `series_elastic_joint_names()`), s_j the blended
gravity scale (GravityScale). Two evaluations, as the paper does: the kinematics pass is
Drake's position and velocity kinematics of the plant's context (computed once, cached), the
dynamics pass Drake's CalcInverseDynamics (zero applied forces), CalcGravityGeneralizedForces
and CalcMassMatrix on it (`mass_matrix`, row-major n_se x n_se, is its series-elastic block,
for ContactResidual: the coupling between the joints). Joints without springs take part only
through their mass: their commanded q places their bodies, their v and a are not used, they
have no output.

Every output is evaluated at the commands' middle of the 50 Hz hold (`_held_commands`:
q + v T/2 + a T^2/8, v + a T/2, for every joint, so a moving joint without a spring places
its bodies there too): the drives hold these values for a whole period while they extrapolate the
breadcrumb through it, so the hold is centred on the reference. (The legs' 10 ms impedance
filter then delays the torque command by about its time constant again; the arms' 2 ms
filter hardly.)

Contact wrench (a model-based force feedforward, for a tool pressing on a surface):
W_c = [torque; force] is the spatial force the robot is to exert on its environment at the
origin of `contact_frame` (a frame of the rigid model, e.g. the gripper holding a pen),
expressed in that frame; J_c is that frame's spatial-velocity Jacobian, both carried to the
base frame through the kinematics at the commanded q. The press is then a force, not a
position error the surface blocks: under joint impedance the blocked error would also push
the tool along the surface, by the off-diagonal terms of the Cartesian compliance
J K^-1 J^T. Unconnected or zero, the term is skipped (the feedforward is unchanged, bit for
bit); non-zero with no `contact_frame` it is refused.

Inputs: `desired_state` = [q; v] and `desired_acceleration` over `joint_names()` (every joint
of the rigid model, source names); `gravity_scale` per series-elastic joint; `base` (size 1,
optional) the index in `bases()` of the base wanted; unconnected, the base stays as it is.

Base switching, checked at each 50 Hz update: the gravity vector in the new base frame is
carried through the current model's kinematics at the commanded q (g_new = R_new,old g_old),
then every output crossfades from the old base's model to the new one's, the weight moving
by `base_blend_rate * period` per step, so no output steps by more than that fraction of the
difference. Asking for the previous base during a crossfade reverses it smoothly; asking for a
third base waits until the crossfade ends. `base_status` = [active base, previous base,
weight of the active base's model in [0, 1]].

Outputs are direct feedthrough of the commands (the paper's execution order: kinematics then
dynamics in the same tick); fed by 50 Hz systems they change, and are computed, once a tick.
The plants' gravity field is set from the context's state before each gravity evaluation, so
several contexts can share one system.

Offloaded robot (`gravity_root`): when ARGOS carries the weight through the centre of mass,
the base gripper carries nothing at rest and the static torque at a joint is the weight
moment of the links on the far side of it from the BODY, not from the base: for a joint of
the base leg, the links between it and the gripper. That is exactly the gravity torque of the
model rooted at the body (`gravity_root: r2/robot_base`), gravity expressed in that frame
(carried from the base frame through the commanded kinematics); for the reaching leg it
equals the paper's. The per-limb scale then chooses which limbs are compensated.
"""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.errors import ConfigError
from r2_drake.robodyn.rigid_models import RigidModels
from r2_drake.robodyn.validation import require_finite, require_positive

_ACTIVE, _PREVIOUS, _WEIGHT = 0, 1, 2
_G_ACTIVE = slice(3, 6)
_G_PREVIOUS = slice(6, 9)


@dataclasses.dataclass
class InverseDynamicsParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    base_blend_rate: float = 1.0  # 1/s, crossfade speed between base models (1 s in all)
    initial_base: str = "r2/robot_base"  # frame name, one of the models' bases
    # m/s^2, gravity expressed in the initial base frame; R2 upright on the stanchion has
    # r2/robot_base head-down (z toward the floor), hence +z.
    gravity_in_initial_base: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 9.81]
    )
    # "": gravity torques on the model rooted at the active base (a base that carries the
    # robot's weight). A base frame name: on the model rooted there, for a robot whose weight
    # is carried through its centre of mass (ARGOS): see the module docstring.
    gravity_root: str = ""
    # "": no contact wrench. A frame of the rigid model: where `contact_wrench` is applied.
    contact_frame: str = ""

    def check(self, bases=None) -> None:
        """ConfigError naming the field; with the models' `bases`, the base names too
        (`contact_frame` needs the model: checked when the system is built)."""
        require_positive("period", self.period)
        require_positive("base_blend_rate", self.base_blend_rate)
        gravity = require_finite("gravity_in_initial_base", self.gravity_in_initial_base)
        if gravity.shape != (3,):
            raise ConfigError(f"gravity_in_initial_base = {self.gravity_in_initial_base}; "
                              "need 3 entries (m/s^2)")
        if bases is None:
            return
        if self.initial_base not in bases:
            raise ConfigError(f"initial_base = {self.initial_base!r}; allowed: {list(bases)}")
        if self.gravity_root and self.gravity_root not in bases:
            raise ConfigError(f"gravity_root = {self.gravity_root!r}; allowed: \"\" or one of "
                              f"{list(bases)}")


class InverseDynamics(LeafSystem):
    """RoboDyn's Inverse Dynamics component over `models` (one rooted plant per base)."""

    def __init__(self, models: RigidModels, params: InverseDynamicsParams | None = None):
        super().__init__()
        params = params or InverseDynamicsParams()
        params.check(models.bases())
        gravity = np.asarray(params.gravity_in_initial_base, dtype=float)
        self._models = models
        self._gravity_root = None
        if params.gravity_root:
            self._gravity_root = models.bases().index(params.gravity_root)
        self._contact_frame = params.contact_frame
        if params.contact_frame:
            for base in range(len(models.bases())):
                plant = models.rooted(base).plant
                if not plant.HasFrameNamed(params.contact_frame):
                    raise ConfigError(f"contact_frame = {params.contact_frame!r}: not a frame "
                                      "of RoboDyn's rigid model")
        self._weight_step = params.base_blend_rate * params.period
        self._period = params.period
        n = len(models.joint_names())
        self._n_se = n_se = len(models.series_elastic_joint_names())
        base = models.bases().index(params.initial_base)
        initial = np.concatenate([[base, base, 1.0], gravity, gravity])

        self._desired_state_port = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._desired_acceleration_port = self.DeclareVectorInputPort("desired_acceleration", n)
        self._gravity_scale_port = self.DeclareVectorInputPort("gravity_scale", n_se)
        self._base_port = self.DeclareVectorInputPort("base", 1)
        self._contact_wrench_port = self.DeclareVectorInputPort("contact_wrench", 6)
        self._state = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._update_base)
        self._dynamics = self.DeclareCacheEntry(
            description="feedforward, gravity, effective inertia, mass matrix M_SS",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(np.zeros((3 + n_se, n_se))).Clone,
                calc=self._calc_dynamics
            ),
            prerequisites_of_calc={
                self._desired_state_port.ticket(),
                self._desired_acceleration_port.ticket(),
                self._gravity_scale_port.ticket(),
                self._contact_wrench_port.ticket(),
                self.discrete_state_ticket(self._state),
            },
        )
        row = {self._dynamics.ticket()}
        self._feedforward_port = self.DeclareVectorOutputPort(
            "feedforward_torque", n_se, lambda c, o: o.SetFromVector(self._dynamics.Eval(c)[0]),
            row,
        )
        self._gravity_port = self.DeclareVectorOutputPort(
            "gravity_torque", n_se, lambda c, o: o.SetFromVector(self._dynamics.Eval(c)[1]), row
        )
        self._effective_inertia_port = self.DeclareVectorOutputPort(
            "effective_inertia", n_se, lambda c, o: o.SetFromVector(self._dynamics.Eval(c)[2]),
            row,
        )
        self._mass_matrix_port = self.DeclareVectorOutputPort(
            "mass_matrix", n_se * n_se,
            lambda c, o: o.SetFromVector(self._dynamics.Eval(c)[3:].reshape(-1)), row,
        )
        self._base_status_port = self.DeclareVectorOutputPort(
            "base_status", 3,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).get_value()[:3]),
            {self.discrete_state_ticket(self._state)},
        )

    # The model's order, for wiring.
    def joint_names(self) -> tuple[str, ...]:
        return self._models.joint_names()

    def series_elastic_joint_names(self) -> tuple[str, ...]:
        return self._models.series_elastic_joint_names()

    def bases(self) -> tuple[str, ...]:
        return self._models.bases()

    def set_base(self, context, base: str, gravity_in_base) -> None:
        """Make `base` the active base in `context` at once (no crossfade), with gravity
        `gravity_in_base` (m/s^2, expressed in that base frame): for initial conditions."""
        if base not in self.bases():
            raise ValueError(f"base = {base!r}; allowed: {list(self.bases())}")
        gravity = require_finite("gravity_in_base", gravity_in_base).reshape(3)
        index = self.bases().index(base)
        context.SetDiscreteState(np.concatenate([[index, index, 1.0], gravity, gravity]))

    def _commands(self, context):
        x = require_finite("desired_state", self._desired_state_port.Eval(context))
        a = require_finite("desired_acceleration", self._desired_acceleration_port.Eval(context))
        n = a.size
        return x[:n], x[n:], a

    def _contact_wrench(self, context):
        """The commanded contact wrench (6,), or None when unconnected or zero."""
        if not self._contact_wrench_port.HasValue(context):
            return None
        wrench = require_finite("contact_wrench", self._contact_wrench_port.Eval(context))
        if not wrench.any():
            return None
        if not self._contact_frame:
            raise ValueError(f"contact_wrench = {wrench.tolist()} with no contact_frame set "
                             "(InverseDynamicsParams.contact_frame)")
        return wrench

    def _contact_torque(self, rooted, wrench) -> np.ndarray:
        """J_c^T W_c over the plant's velocities; `rooted` holds the kinematics at q."""
        plant, context = rooted.plant, rooted.context
        frame = plant.GetFrameByName(self._contact_frame)
        R_BC = frame.CalcRotationMatrixInWorld(context).matrix()
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame,
                                              np.zeros(3), plant.world_frame(),
                                              plant.world_frame())
        return J.T @ np.concatenate([R_BC @ wrench[:3], R_BC @ wrench[3:]])

    def _evaluate(self, base: int, q, v, a, gravity, wrench=None) -> np.ndarray:
        rooted = self._models.rooted(base)
        plant, context, se = rooted.plant, rooted.context, rooted.v_series_elastic
        velocities = np.zeros(plant.num_velocities())
        velocities[se] = v[self._models.series_elastic_input_index]
        # The kinematics pass: Drake evaluates and caches it for the three algorithms below.
        plant.SetPositionsAndVelocities(
            context, np.concatenate([self._positions(rooted, q), velocities])
        )
        vdot = np.zeros(plant.num_velocities())
        vdot[se] = a[self._models.series_elastic_input_index]
        feedforward = plant.CalcInverseDynamics(context, vdot, rooted.forces)
        if wrench is not None:
            feedforward = feedforward + self._contact_torque(rooted, wrench)
        mass = plant.CalcMassMatrix(context)[np.ix_(se, se)]
        return np.vstack([feedforward[se], self._gravity(rooted, q, gravity), np.diag(mass),
                          mass])

    def _gravity(self, rooted, q, gravity) -> np.ndarray:
        """Gravity compensation per series-elastic joint; `rooted` holds the kinematics at q."""
        if self._gravity_root is not None:
            root = self._models.rooted(self._gravity_root)
            R_BR = rooted.plant.CalcRelativeRotationMatrix(
                rooted.context, rooted.plant.world_frame(),
                rooted.plant.GetFrameByName(self.bases()[self._gravity_root]))
            gravity = R_BR.inverse().matrix() @ gravity
            root.plant.SetPositions(root.context, self._positions(root, q))
            rooted = root
        rooted.plant.mutable_gravity_field().set_gravity_vector(gravity)
        return -rooted.plant.CalcGravityGeneralizedForces(rooted.context)[
            rooted.v_series_elastic]

    def _held_commands(self, context):
        """The commands at the middle of the period the drives hold these torques for.

        The 5 kHz drives extrapolate the breadcrumb through the period (q + v dt + a dt^2 / 2)
        but hold the feedforward and gravity torques computed here for all of it; evaluated at
        the breadcrumb's own instant they would lag the reference by half a period on average
        (10 ms at 50 Hz). Evaluated at dt = T / 2 their hold is centred on the reference."""
        q, v, a = self._commands(context)
        lead = 0.5 * self._period
        return q + lead * v + 0.5 * lead * lead * a, v + lead * a, a

    def _calc_dynamics(self, context, value):
        q, v, a = self._held_commands(context)
        state = context.get_discrete_state(self._state).get_value()
        weight = state[_WEIGHT]
        wrench = self._contact_wrench(context)
        out = self._evaluate(int(state[_ACTIVE]), q, v, a, state[_G_ACTIVE], wrench)
        if weight < 1.0:
            previous = self._evaluate(int(state[_PREVIOUS]), q, v, a, state[_G_PREVIOUS],
                                      wrench)
            out = weight * out + (1.0 - weight) * previous
        out[1] *= require_finite("gravity_scale", self._gravity_scale_port.Eval(context))
        value.set_value(out)

    def _wanted_base(self, context, active: int) -> int:
        if not self._base_port.HasValue(context):
            return active
        wanted = float(self._base_port.Eval(context)[0])
        if wanted not in range(len(self.bases())):
            raise ValueError(
                f"base = {wanted}; must be an index in 0..{len(self.bases()) - 1} of {self.bases()}"
            )
        return int(wanted)

    def _update_base(self, context, discrete_state):
        state = context.get_discrete_state(self._state).get_value().copy()
        active, previous = int(state[_ACTIVE]), int(state[_PREVIOUS])
        wanted = self._wanted_base(context, active)
        if wanted != active and wanted == previous and state[_WEIGHT] < 1.0:
            state[[_ACTIVE, _PREVIOUS]] = [previous, active]  # reverse the crossfade
            g_active, g_previous = state[_G_ACTIVE].copy(), state[_G_PREVIOUS].copy()
            state[_G_ACTIVE], state[_G_PREVIOUS] = g_previous, g_active
            state[_WEIGHT] = 1.0 - state[_WEIGHT]
        elif wanted != active and state[_WEIGHT] >= 1.0:
            state[_G_PREVIOUS] = state[_G_ACTIVE]
            state[_G_ACTIVE] = self._gravity_in(wanted, active, state[_G_ACTIVE], context)
            state[[_ACTIVE, _PREVIOUS, _WEIGHT]] = [wanted, active, 0.0]
        weight = state[_WEIGHT] + self._weight_step
        state[_WEIGHT] = 1.0 if weight > 1.0 - 1e-9 else weight  # no sliver left by rounding
        discrete_state.set_value(self._state, state)

    def _gravity_in(self, new: int, old: int, gravity_old, context) -> np.ndarray:
        """g in the new base frame: R_new,old g_old on the old base's model at the held q,
        the pose the dynamics are evaluated at."""
        q, _, _ = self._held_commands(context)
        rooted = self._models.rooted(old)
        rooted.plant.SetPositions(rooted.context, self._positions(rooted, q))
        R_new_old = rooted.plant.CalcRelativeRotationMatrix(
            rooted.context, rooted.plant.GetFrameByName(self.bases()[new]),
            rooted.plant.world_frame(),
        )
        return R_new_old.matrix() @ gravity_old

    @staticmethod
    def _positions(rooted, q) -> np.ndarray:
        positions = np.zeros(rooted.num_positions)
        positions[rooted.q_index] = q
        return positions

    def get_desired_state_input_port(self):
        return self._desired_state_port

    def get_desired_acceleration_input_port(self):
        return self._desired_acceleration_port

    def get_gravity_scale_input_port(self):
        return self._gravity_scale_port

    def get_base_input_port(self):
        return self._base_port

    def get_contact_wrench_input_port(self):
        return self._contact_wrench_port

    def get_feedforward_torque_output_port(self):
        return self._feedforward_port

    def get_gravity_torque_output_port(self):
        return self._gravity_port

    def get_effective_inertia_output_port(self):
        return self._effective_inertia_port

    def get_mass_matrix_output_port(self):
        return self._mass_matrix_port

    def get_base_status_output_port(self):
        return self._base_status_port
