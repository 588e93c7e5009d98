"""Identifying one drive from its log: the two fits, the table, the overlay and the plot.

`identify(log, joint)` -> `Identification`; `write_outputs(result, out_dir)` writes
identified.yaml (an actuation overlay of the estimates), identify.json (`parameters`: each
figure's estimate, standard error and nominal value; `fit`: rms residuals per segment) and
identify.png (measured against predicted, per segment, for both fits).
"""

import dataclasses
import json
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.identification.fit import (
    MOTOR,
    WINDING,
    Fit,
    KnownFigures,
    fit_motor,
    fit_winding,
)
from r2_drake.io.drive_log import read_drive_log
from r2_drake.io.summary import Metric
from r2_drake.model.actuation_overlay import write_overlay
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.yaml_config import load_typed

DEFAULT_IDENTIFY_FILE = DIAGRAMS_DIR / "identify.yaml"
FIGURES = ("spring_stiffness", "spring_damping", "rotor_inertia", "coulomb_friction",
           "viscous_friction", "resistance", "inductance", "back_emf_constant")
UNITS = {"spring_stiffness": "N m/rad", "spring_damping": "N m s/rad",
         "rotor_inertia": "kg m^2", "coulomb_friction": "N m", "viscous_friction": "N m s/rad",
         "resistance": "ohm", "inductance": "H", "back_emf_constant": "V s/rad"}


@dataclasses.dataclass
class IdentifyConfig:
    coulomb_velocity_scale: float = 1.0  # rad/s, motor side: the Coulomb law's tanh width
    filter_cutoff: float = 150.0  # Hz, the motor fit's zero-phase low-pass
    filter_trim: float = 0.05  # s, dropped at each end of a filtered segment

    def check(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not value > 0:
                raise ConfigError(f"IdentifyConfig.{field.name} = {value}; must be > 0")


def load_identify_config(filename=DEFAULT_IDENTIFY_FILE) -> IdentifyConfig:
    config = load_typed(IdentifyConfig, filename=filename)
    config.check()
    return config


@dataclasses.dataclass(frozen=True)
class Identification:
    joint: str
    log: str
    estimate: dict  # figure -> value (SI, motor side as in actuation.yaml)
    standard_error: dict
    nominal: dict
    fits: dict  # "winding" | "motor" -> Fit


def identify(log, joint: str, config: IdentifyConfig | None = None) -> Identification:
    """Every figure of FIGURES from the drive log `log` of `joint` (sensed signals only)."""
    config = config or load_identify_config()
    config.check()
    description, segments = read_drive_log(log, joint)
    nyquist = 0.5 / description["period"]
    if not config.filter_cutoff < nyquist:
        raise ConfigError(f"IdentifyConfig.filter_cutoff = {config.filter_cutoff} Hz; must be "
                          f"below the log's Nyquist frequency {nyquist} Hz")
    known = KnownFigures(
        period=description["period"], gear_ratio=description["gear_ratio"],
        torque_constant=description["torque_constant"],
        bus_voltage=description["bus_voltage"], flange_inertia=description["flange_inertia"],
        coulomb_velocity_scale=config.coulomb_velocity_scale,
        filter_cutoff=config.filter_cutoff, filter_trim=config.filter_trim)
    nominal = {f: float(description["nominal"][f]) for f in FIGURES}
    winding = fit_winding(segments, known, nominal)
    motor = fit_motor(segments, known, winding.estimate)
    estimate = {**winding.estimate, **motor.estimate}
    error = {**winding.standard_error, **motor.standard_error}
    return Identification(joint=joint, log=str(log),
                          estimate={f: estimate[f] for f in FIGURES},
                          standard_error={f: error[f] for f in FIGURES}, nominal=nominal,
                          fits={"winding": winding, "motor": motor})


def to_json(result: Identification) -> dict:
    return {
        "joint": result.joint, "log": result.log,
        "parameters": {f: {"estimate": result.estimate[f],
                           "standard_error": result.standard_error[f],
                           "nominal": result.nominal[f], "unit": UNITS[f]} for f in FIGURES},
        "fit": {name: {"signal": fit.signal, "residual_rms": fit.residual_rms,
                       "figures": list(WINDING if name == "winding" else MOTOR)}
                for name, fit in result.fits.items()},
    }


def table(result: Identification) -> dict:
    """The printed table's rows (`format_table`): each figure as estimate +- standard error
    (its % of the estimate) beside the nominal value; each fit's rms residual per segment."""
    rows = {}
    for f in FIGURES:
        value, se, nominal = result.estimate[f], result.standard_error[f], result.nominal[f]
        rows[f] = Metric(f"{value:.5g} +- {se:.2g} ({100 * se / abs(value):.2g} %), "
                         f"nominal {nominal:.5g}", UNITS[f])
    for name, fit in result.fits.items():
        unit = "A" if name == "winding" else "N m"
        for segment, rms in fit.residual_rms.items():
            rows[f"{name} fit rms residual, {segment}"] = Metric(rms, unit)
    return rows


def write_outputs(result: Identification, out_dir) -> list[Path]:
    """identified.yaml, identify.json and identify.png under out_dir (created)."""
    from r2_drake.joint_bench.plots import plot_test

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    overlay = write_overlay(out / "identified.yaml", {result.joint: result.estimate},
                            header=f"identified by r2-sim identify from {result.log}")
    data = out / "identify.json"
    data.write_text(json.dumps(to_json(result), indent=2) + "\n")
    traces = {}
    for fit in result.fits.values():
        traces.update(_panels(fit))
    plot = plot_test(traces, out / "identify.png",
                     title=f"{result.joint}: measured and predicted, per segment")
    return [overlay, data, plot]


def _panels(fit: Fit) -> dict:
    return {f"{segment}: {fit.signal}": {"measured": (t, measured), "predicted": (t, predicted)}
            for segment, (t, measured, predicted) in fit.traces.items()}
