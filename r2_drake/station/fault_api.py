"""Faults injected into, and cleared from, a running station (the Python side of `faults:`).

The station's FaultInjectors hold their faults as a parameter of their context, so a script
can change them between simulator steps (`World.inject_fault`, `clear_faults`). A
station has an injector on a vector only where its config names a fault on it, or on every
drive signal and the load cells with `fault_injection: true`.
"""

from r2_drake.plant.fault_injector import FaultConfig, FaultInjector
from r2_drake.plant.load_cell import LOAD_CELLS


class StationFaults:
    """The FaultInjectors of `station` (a Station) in `root_context`."""

    def __init__(self, station, root_context):
        self._root = root_context
        self._injectors = [system for system in station.diagram.GetSystems()
                           if isinstance(system, FaultInjector)]
        self._built_for_all = station.config.fault_injection

    def inject(self, signal, joint, kind, start, duration, value, now) -> FaultConfig:
        for field, text in (("signal", signal), ("joint", joint), ("kind", kind)):
            if not isinstance(text, str):
                raise ValueError(f"inject_fault.{field} = {text!r}; allowed: a string")
        for field, number in (("start", start), ("duration", duration), ("value", value)):
            if isinstance(number, bool) or not isinstance(number, int | float):
                raise ValueError(f"inject_fault.{field} = {number!r}; allowed: a number")
        fault = FaultConfig(signal, joint, kind, float(start), float(duration), float(value))
        fault.check("inject_fault")
        if not fault.start >= now:
            raise ValueError(f"inject_fault.start = {start} s; allowed: >= the time now "
                             f"({now:.4f} s)")
        carriers = [injector for injector in self._injectors if injector.accepts(fault)]
        if not carriers:
            raise ValueError(self._refusal(fault))
        for injector in carriers:
            context = self._context(injector)
            injector.set_faults(context, (*injector.faults(context), fault))
        return fault

    def clear(self) -> None:
        for injector in self._injectors:
            injector.set_faults(self._context(injector), ())

    def active(self) -> list[FaultConfig]:
        """Every fault now in the station (its config's and injected ones), once each."""
        faults = []
        for injector in self._injectors:
            for fault in injector.faults(self._context(injector)):
                if fault not in faults:  # a command link's is on two vectors
                    faults.append(fault)
        return faults

    def _context(self, injector):
        return injector.GetMyMutableContextFromRoot(self._root)

    def _refusal(self, fault: FaultConfig) -> str:
        """Why no injector takes `fault`: an unknown joint (with the allowed ones) or no
        injector built for its signal."""
        cell = fault.signal == "load_cell"
        names = sorted({name for injector in self._injectors for name in injector.names
                        if (name in LOAD_CELLS) == cell})
        if not self._built_for_all:
            return (f"inject_fault: no fault injector carries {fault.signal} of "
                    f"{fault.joint!r}: build the station with `fault_injection: true` (or "
                    "name a fault on it in its `faults:` list)")
        return f"inject_fault.joint = {fault.joint!r}; allowed for {fault.signal}: {names}"

