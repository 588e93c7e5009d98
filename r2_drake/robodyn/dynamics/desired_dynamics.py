"""DesiredDynamics: per-joint impedance stiffness and damping from the effective inertia.

.. pydrake_system::

    name: DesiredDynamics
    input_ports:
    - effective_inertia
    - desired_natural_frequency
    - desired_damping_ratio
    output_ports:
    - stiffness
    - damping
    - limit_status
    - natural_frequency
    - damping_ratio

Paper III-B. For effective inertia m (kg m^2), natural frequency wn (rad/s), damping ratio
zeta:

    k = m wn^2                        (1)
    d = 2 zeta sqrt(k m)              (2)
    k = (d / (2 zeta))^2 / m          (3)  when a damping limit binds (the ratio is kept)

Limit order, as the paper gives it: damping limits first (with (3)); then the stiffness limit,
after which d is recomputed from the limited k by (2) and checked against its limits again,
k recomputed once more by (3) if one binds. Lowering d to d_max cannot push k over k_max (the
paper's claim); raising it to d_min can, and then k = k_max and the ratio is given up: d stays
within its limits and k never exceeds k_max. `limit_status` reports, per joint, which limits
bound (a sum of the flags below), so limiting is never silent.

wn and zeta are state, blended toward the desired inputs by at most rate * period per step
(`blend.rate_limit`), so a soft-to-stiff change is smooth; k and d follow m without delay
(direct feedthrough), in the same 50 Hz tick as InverseDynamics produces it. At initialisation
the state takes the desired values (nothing to blend from).
"""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.errors import ConfigError
from r2_drake.robodyn.dynamics.blend import declare_blended_state
from r2_drake.robodyn.validation import per_joint, require_positive

DAMPING_RAISED = 1  # d was below d_min: d = d_min, k from (3)
DAMPING_LOWERED = 2  # d was above d_max: d = d_max, k from (3)
STIFFNESS_LIMITED = 4  # k was above k_max: k = k_max, d from (2)
RATIO_GIVEN_UP = 8  # d raised to d_min pushed k above k_max again: k = k_max, d = d_min


@dataclasses.dataclass
class DesiredDynamicsParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    natural_frequency_rate: float = 10.0  # rad/s per s, fastest change of the blended wn
    damping_ratio_rate: float = 1.0  # 1/s, fastest change of the blended zeta
    # Per joint (one entry shared by all joints, or one per joint):
    min_damping: list[float] = dataclasses.field(default_factory=lambda: [2.0])  # N m s/rad
    max_damping: list[float] = dataclasses.field(default_factory=lambda: [1.0e5])  # N m s/rad
    max_stiffness: list[float] = dataclasses.field(default_factory=lambda: [1.0e6])  # N m/rad

    def check(self) -> None:
        """ConfigError naming the field; the lists' lengths are checked against the joint
        count when the system is built (here only against each other)."""
        require_positive("period", self.period)
        require_positive("natural_frequency_rate", self.natural_frequency_rate)
        require_positive("damping_ratio_rate", self.damping_ratio_rate)
        lists = (self.min_damping, self.max_damping, self.max_stiffness)
        _check_limits(*lists, max(1, *(len(v) for v in lists)))


def _check_limits(d_min, d_max, k_max, num_joints: int):
    d_min = per_joint("min_damping", d_min, num_joints)
    d_max = per_joint("max_damping", d_max, num_joints)
    k_max = per_joint("max_stiffness", k_max, num_joints)
    if np.any(d_min < 0):
        raise ConfigError(f"min_damping = {d_min.tolist()}; must be >= 0")
    require_positive("max_damping", d_max)
    require_positive("max_stiffness", k_max)
    if np.any(d_min > d_max):
        raise ConfigError(
            f"min_damping = {d_min.tolist()} exceeds max_damping = {d_max.tolist()}; "
            "need min_damping <= max_damping per joint"
        )
    return d_min, d_max, k_max


def _damping_limits(m, zeta, k, d, d_min, d_max, status):
    low = d < d_min
    high = d > d_max
    d = np.clip(d, d_min, d_max)
    k = np.where(low | high, (d / (2.0 * zeta)) ** 2 / m, k)  # (3)
    return k, d, status | np.where(low, DAMPING_RAISED, 0) | np.where(high, DAMPING_LOWERED, 0)


def _limited(m, wn, zeta, d_min, d_max, k_max):
    """The limit logic on checked arrays of one length (the system's per-step path)."""
    k = m * wn**2  # (1)
    d = 2.0 * zeta * np.sqrt(k * m)  # (2)
    status = np.zeros(m.shape, dtype=int)
    k, d, status = _damping_limits(m, zeta, k, d, d_min, d_max, status)
    over = k > k_max
    k = np.where(over, k_max, k)
    d = np.where(over, 2.0 * zeta * np.sqrt(k * m), d)  # (2) with the limited stiffness
    status |= np.where(over, STIFFNESS_LIMITED, 0)
    k, d, status = _damping_limits(m, zeta, k, d, d_min, d_max, status)
    over = k > k_max  # only after raising d to d_min
    k = np.where(over, k_max, k)
    status |= np.where(over, RATIO_GIVEN_UP, 0)
    return k, d, status


def stiffness_damping_status(m, wn, zeta, *, d_min, d_max, k_max):
    """(k, d, status): equations (1)-(3) with the paper's limit order; see the module doc."""
    m = require_positive("effective_inertia", m).reshape(-1)
    wn = require_positive("natural_frequency", wn).reshape(-1)
    zeta = require_positive("damping_ratio", zeta).reshape(-1)
    n = max(m.size, wn.size, zeta.size)
    m, wn, zeta = (np.broadcast_to(x, (n,)) for x in (m, wn, zeta))
    return _limited(m, wn, zeta, *_check_limits(d_min, d_max, k_max, n))


def stiffness_damping(m, wn, zeta, *, d_min, d_max, k_max):
    """(k, d) numpy arrays, vectorised over joints: equations (1)-(3) with limits."""
    k, d, _ = stiffness_damping_status(m, wn, zeta, d_min=d_min, d_max=d_max, k_max=k_max)
    return k, d


class DesiredDynamics(LeafSystem):
    """Stiffness and damping for all `num_joints` series-elastic joints (one system)."""

    def __init__(self, num_joints: int, params: DesiredDynamicsParams | None = None):
        super().__init__()
        params = params or DesiredDynamicsParams()
        if num_joints < 1:
            raise ValueError(f"num_joints = {num_joints}; must be >= 1")
        params.check()
        self._limits = _check_limits(
            params.min_damping, params.max_damping, params.max_stiffness, num_joints
        )
        self._n = n = num_joints
        self._max_step = np.concatenate([
            np.full(n, params.natural_frequency_rate * params.period),
            np.full(n, params.damping_ratio_rate * params.period),
        ])
        self._effective_inertia_port = self.DeclareVectorInputPort("effective_inertia", n)
        self._natural_frequency_input = self.DeclareVectorInputPort("desired_natural_frequency", n)
        self._damping_ratio_input = self.DeclareVectorInputPort("desired_damping_ratio", n)
        self._state = declare_blended_state(  # [wn, zeta], blended
            self, np.ones(2 * n), params.period, self._max_step, self._desired
        )
        self._gains = self.DeclareCacheEntry(
            description="stiffness, damping, status",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(np.zeros((3, n))).Clone, calc=self._calc_gains
            ),
            prerequisites_of_calc={
                self._effective_inertia_port.ticket(), self.discrete_state_ticket(self._state)
            },
        )
        prerequisites = {self._gains.ticket()}
        self._stiffness_port = self.DeclareVectorOutputPort(
            "stiffness", n, lambda c, o: o.SetFromVector(self._gains.Eval(c)[0]), prerequisites
        )
        self._damping_port = self.DeclareVectorOutputPort(
            "damping", n, lambda c, o: o.SetFromVector(self._gains.Eval(c)[1]), prerequisites
        )
        self._limit_status_port = self.DeclareVectorOutputPort(
            "limit_status", n, lambda c, o: o.SetFromVector(self._gains.Eval(c)[2]), prerequisites
        )
        self._natural_frequency_port = self.DeclareVectorOutputPort(
            "natural_frequency", n, self._calc_natural_frequency,
            {self.discrete_state_ticket(self._state)},
        )
        self._damping_ratio_port = self.DeclareVectorOutputPort(
            "damping_ratio", n, self._calc_damping_ratio, {self.discrete_state_ticket(self._state)}
        )

    def _desired(self, context) -> np.ndarray:
        wn = self._natural_frequency_input.Eval(context)
        zeta = self._damping_ratio_input.Eval(context)
        require_positive("desired_natural_frequency", wn)
        require_positive("desired_damping_ratio", zeta)
        return np.concatenate([wn, zeta])

    def _calc_gains(self, context, value):
        blended = context.get_discrete_state(self._state).get_value()
        m = require_positive("effective_inertia", self._effective_inertia_port.Eval(context))
        k, d, status = _limited(m, blended[: self._n], blended[self._n :], *self._limits)
        value.set_value(np.vstack([k, d, status]))

    def _calc_natural_frequency(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[: self._n])

    def _calc_damping_ratio(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[self._n :])

    def get_effective_inertia_input_port(self):
        return self._effective_inertia_port

    def get_desired_natural_frequency_input_port(self):
        return self._natural_frequency_input

    def get_desired_damping_ratio_input_port(self):
        return self._damping_ratio_input

    def get_stiffness_output_port(self):
        return self._stiffness_port

    def get_damping_output_port(self):
        return self._damping_port

    def get_limit_status_output_port(self):
        return self._limit_status_port

    def get_natural_frequency_output_port(self):
        return self._natural_frequency_port

    def get_damping_ratio_output_port(self):
        return self._damping_ratio_port
