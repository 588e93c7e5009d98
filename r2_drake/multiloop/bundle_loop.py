"""BundleLoop: what every Multi-Loop loop shares (a base class, not a system of its own)."""

from pydrake.systems.framework import LeafSystem, OutputPort

from r2_drake.layout import Layout, declare_field_outputs


class BundleLoop(LeafSystem):
    """A loop at its own period whose whole law is one `bundle` output (`r2_drake/layout.py`):
    the next loop and the loop's own update read it; named fields of it are outputs for
    users and logs. A subclass implements `_calc_bundle(context, out)`."""

    def __init__(self, period: float):
        super().__init__()
        self._period = period

    def _declare_bundle(self, fields: Layout, prerequisites, named) -> dict[str, OutputPort]:
        """Declares `bundle` and the named field outputs; returns the latter by name."""
        self._layout = fields
        self._bundle_port = self.DeclareVectorOutputPort(
            "bundle", fields.size, self._calc_bundle, prerequisites)
        return declare_field_outputs(self, self._bundle_port, fields, named, prerequisites)

    def _declare_update(self) -> None:
        """The loop's state update `_update(context, state)`, every period: an UNRESTRICTED
        update, like the discrete plant's step, so that all of them run from the same
        pre-update context (the sample the voltage was computed from; a discrete update would
        see the stepped plant beside the other loops' old states). Also a forced event, so a
        caller can apply one tick by hand (`CalcForcedUnrestrictedUpdate`; a diagram's
        `ExecuteForcedEvents` would step every loop once)."""
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)

    def _calc_bundle(self, context, out) -> None:
        raise NotImplementedError

    def _update(self, context, state) -> None:
        raise NotImplementedError

    @property
    def period(self) -> float:
        return self._period

    @property
    def layout(self) -> Layout:
        """The fields of the bundle output."""
        return self._layout

    def get_bundle_output_port(self) -> OutputPort:
        return self._bundle_port
