"""The experiment's hardware (paper Sec. 3.2): geared DC motors, an H-bridge, encoders, a digital loop.

The paper names the parts but gives none of their numbers except the gear ratio: "a direct
current (DC) motor with a gearbox attached with a gear ratio of 127.7:1 and an encoder", an
STM32F407 computing the controllers and an L298 H-bridge driving the motors.  The Scorbot-ER's
parts list names the motor of joints 1-3 as a Pittman GM9413 gearmotor with that ratio.  No
datasheet of that motor could be found, so every motor number below is ``assumed``: a value of
the size a motor of that class has, with the range it could plausibly take (the robustness sweep
varies them), and what was found says so in its source.

One motor type drives all three joints (the parts list names the same gearmotor for joints 1-3).
Joint i's motor turns N times as fast as URDF joint q_i (the joints the motors drive; the paper's
angles are phi = T q, :mod:`assc_verify.model.angle_map`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from assc_verify.errors import OptionError, ParameterError
from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle

TORQUE_MAPS = ("model", "linear")
"""How a torque command becomes a voltage: the motor-model inversion or a plain proportional map."""
WARM_STARTS = ("sim", "zero")
"""Initial weights: the end of a seeded simulation run (the paper's "convergence weights") or zero."""
EFFECTS = ("back_emf", "rotor_inertia", "inductance", "saturation", "encoder", "pwm", "gear_losses")
"""Actuator effects that can be switched off one at a time (see :meth:`Hardware.without`)."""


@dataclass(frozen=True)
class Hardware:
    """Motor, gearbox, H-bridge and encoder of one joint (the same for joints 1-3).  SI units.

    The back-EMF constant equals the torque constant: in SI units (V s/rad and N m/A) they are
    the same number for any DC motor (power balance k_e omega i = k_t i omega), so it is one field,
    :attr:`torque_constant`, and :attr:`back_emf_constant` reads it.
    """

    gear_ratio: float = param_field(
        127.7,
        "1",
        "paper",
        "Sec. 3.2 (Scorbot-ER parts list: Pittman GM9413, 127.7:1)",
        "gear ratio N",
        what_if=Plausible(64.0, 255.0, "log", "half to twice the stated ratio"),
    )
    gear_efficiency: float = param_field(
        0.7,
        "1",
        "assumed",
        "docs/assumptions.md#experiment-hardware",
        "gearbox efficiency on the motor torque",
        plausible=Plausible(0.5, 0.9, "linear", "multi-stage spur gearheads of about 100:1"),
    )
    resistance: float = param_field(
        8.33,
        "ohm",
        "assumed",
        "GM9413 figure quoted in public motor-control code; docs/assumptions.md#experiment-hardware",
        "armature resistance R",
        plausible=Plausible(4.0, 16.0, "log", "12-24 V windings of a 40 mm brushed motor"),
    )
    inductance: float = param_field(
        6.17e-3,
        "H",
        "assumed",
        "GM9413 figure quoted in public motor-control code; docs/assumptions.md#experiment-hardware",
        "armature inductance L",
        plausible=Plausible(2e-3, 1.2e-2, "log", "electrical time constants L/R of 0.3 to 1.5 ms"),
    )
    torque_constant: float = param_field(
        0.025,
        "N m/A",
        "assumed",
        "docs/assumptions.md#experiment-hardware",
        "torque constant k_t (= back-EMF constant k_e in V s/rad)",
        plausible=Plausible(0.012, 0.05, "log", "windings of this motor size for 12 to 30 V"),
    )
    rotor_inertia: float = param_field(
        2.5e-6,
        "kg m^2",
        "assumed",
        "docs/assumptions.md#experiment-hardware",
        "rotor inertia J_m (motor side)",
        plausible=Plausible(1e-6, 1e-5, "log", "rotors of 30 to 40 mm brushed motors"),
    )
    rotor_friction: float = param_field(
        2e-6,
        "N m s/rad",
        "assumed",
        "docs/assumptions.md#experiment-hardware",
        "viscous friction of the rotor b_m (motor side)",
        plausible=Plausible(2e-7, 2e-5, "log", "brush and bearing drag of small motors"),
    )
    supply_voltage: float = param_field(
        12.0,
        "V",
        "assumed",
        "the Scorbot-ER's motors are 12 V motors; docs/assumptions.md#experiment-hardware",
        "H-bridge supply",
        plausible=Plausible(10.0, 24.0, "linear", "12 V motors driven from 10 to 24 V"),
    )
    bridge_drop: float = param_field(
        2.0,
        "V",
        "assumed",
        "L298 total saturation drop 1.8-3.2 V at 1 A; docs/assumptions.md#experiment-hardware",
        "voltage lost in the H-bridge's two conducting transistors",
        plausible=Plausible(1.0, 3.2, "linear", "the L298's drop from light load to 1 A"),
    )
    pwm_bits: float = param_field(
        12.0,
        "bit",
        "assumed",
        "an STM32 timer at 20 kHz from 84 MHz counts to 4200; docs/assumptions.md#experiment-hardware",
        "PWM duty resolution (duty step 2^-bits)",
        plausible=Plausible(8.0, 16.0, "linear", "8-bit to full 16-bit timer resolution"),
    )
    encoder_counts: float = param_field(
        80.0,
        "counts/rev",
        "assumed",
        "20-slot disk, quadrature x4; docs/assumptions.md#experiment-hardware",
        "encoder counts per motor revolution after quadrature decoding",
        plausible=Plausible(40.0, 2048.0, "log", "a 10-slot disk to a 512-line encoder, x4"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)
        if self.gear_efficiency > 1.0:
            raise ParameterError("gear_efficiency", self.gear_efficiency, "must be at most 1")
        if self.bridge_drop >= self.supply_voltage:
            raise ParameterError(
                "bridge_drop", self.bridge_drop, f"must be below the supply voltage {self.supply_voltage:g} V"
            )

    @property
    def back_emf_constant(self) -> float:
        """k_e [V s/rad], equal to k_t in SI units."""
        return self.torque_constant

    @property
    def joint_resolution(self) -> float:
        """One encoder count on the joint side, 2 pi / (counts N) [rad]."""
        return 2.0 * math.pi / (self.encoder_counts * self.gear_ratio)

    @property
    def reflected_inertia(self) -> float:
        """N^2 J_m [kg m^2]: the rotor's inertia as the joint sees it."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def back_emf_damping(self) -> float:
        """N^2 k_t k_e / R [N m s/rad]: the damping a short-circuited (or voltage-driven) motor adds at the joint."""
        return self.gear_ratio**2 * self.torque_constant * self.back_emf_constant / self.resistance

    @property
    def stall_torque(self) -> float:
        """eta N k_t (V_s - V_drop) / R [N m]: the largest joint torque at rest."""
        return (
            self.gear_efficiency
            * self.gear_ratio
            * self.torque_constant
            * (self.supply_voltage - self.bridge_drop)
            / self.resistance
        )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))


@dataclass(frozen=True)
class Effects:
    """Which actuator effects are in the emulated plant (all on by default).

    Switching one off removes it from the plant and from the torque map's model of the motor:
    ``back_emf`` (no back-EMF voltage), ``rotor_inertia`` (J_m = 0), ``inductance`` (the current
    follows the voltage at once, i = (V - k_e omega) / R), ``saturation`` (the duty is not clipped
    to [-1, 1]), ``encoder`` (the controller reads the exact angle), ``pwm`` (continuous duty),
    ``gear_losses`` (efficiency 1).  ``ideal=True`` replaces the whole actuator by a perfect torque
    source (the joint torque is the command), which with the encoder off, no delay and a short
    period is the continuous-time simulation again.
    """

    back_emf: bool = True
    rotor_inertia: bool = True
    inductance: bool = True
    saturation: bool = True
    encoder: bool = True
    pwm: bool = True
    gear_losses: bool = True
    ideal: bool = False

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if not isinstance(getattr(self, f.name), bool):
                raise OptionError(f.name, getattr(self, f.name), "must be True or False")

    def without(self, *names: str) -> Effects:
        """A copy with the named effects switched off."""
        for n in names:
            if n not in EFFECTS:
                raise OptionError("effect", n, f"unknown; choose from {', '.join(EFFECTS)}")
        return dataclasses.replace(self, **{n: False for n in names})


@dataclass(frozen=True)
class DigitalLoop:
    """How the microcontroller runs the law (the paper gives only the chip).

    Attributes:
        period: control period [s] (the paper's 0.01 s sampling time).
        delay: apply each command one period late (the computation takes a period) instead of at once.
        velocity_filter_hz: cut-off of a first-order low-pass (exponential smoothing,
            alpha = 1 - exp(-2 pi f_c T)) on the count-difference velocity; None for the raw difference.
        torque_map: ``"model"``: V = R tau_q / (eta N k_t) + k_e N dq_measured (the motor model
            inverted); ``"linear"``: V = R tau_q / (eta N k_t) (a plain proportional map).
        substeps: RK4 steps of the continuous plant per control period.
    """

    period: float = param_field(
        0.01,
        "s",
        "paper",
        "Sec. 3.1 sampling time, as the experiment's control period",
        "control period T",
        what_if=Plausible(2e-3, 0.02, "log", "from 2 ms to twice the stated period"),
    )
    delay: bool = False
    velocity_filter_hz: float | None = None
    torque_map: str = "model"
    substeps: int = 50

    def __post_init__(self) -> None:
        if isinstance(self.period, bool) or not isinstance(self.period, (int, float)):
            raise OptionError("period", self.period, "must be a number of seconds")
        if not (math.isfinite(self.period) and 1e-5 <= self.period <= 0.1):
            raise OptionError("period", self.period, "must be between 1e-05 and 0.1 s")
        if not isinstance(self.delay, bool):
            raise OptionError("delay", self.delay, "must be True or False")
        f = self.velocity_filter_hz
        if f is not None and (isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or f <= 0):
            raise OptionError("velocity_filter_hz", f, "must be a cut-off frequency > 0 Hz (or None)")
        if self.torque_map not in TORQUE_MAPS:
            raise OptionError("torque_map", self.torque_map, f"must be one of {', '.join(TORQUE_MAPS)}")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or not 4 <= self.substeps <= 1000:
            raise OptionError("substeps", self.substeps, "must be an integer from 4 to 1000")

    @property
    def step(self) -> float:
        """The plant's RK4 step, period / substeps [s]."""
        return self.period / self.substeps

    @property
    def filter_alpha(self) -> float:
        """The low-pass's smoothing factor (1: no filter)."""
        if self.velocity_filter_hz is None:
            return 1.0
        return 1.0 - math.exp(-2.0 * math.pi * self.velocity_filter_hz * self.period)


@dataclass(frozen=True)
class ExperimentSetup:
    """The run the paper's experiment is taken to be (Sec. 3.2 gives the reference and nothing else).

    The same circle as the simulation (eq. 19), no injected disturbance and no load change (the text
    mentions neither), the weights warm-started from a seeded simulation run ("we use the
    convergence weights in the simulation").
    """

    duration: float = param_field(
        50.0,
        "s",
        "assumed",
        "as the simulation; docs/assumptions.md#experiment-hardware",
        "length of the emulated experiment",
        plausible=Plausible(
            20.0, 100.0, "log", "from 0.4 to 2 periods of the 50 s circle (the paper runs one)", swept=False
        ),
    )
    convergence_time: float = param_field(
        10.0,
        "s",
        "assumed",
        "as the simulation; docs/assumptions.md#experiment-hardware",
        "errors 'after convergence' from",
        plausible=Plausible(
            5.0, 20.0, "linear", "half to twice the simulation's 10 s window, a tenth to two fifths of the 50 s circle"
        ),
    )
    warm_start: str = "sim"
    seed: int = 0
    phi0: tuple[float, ...] = (0.01, 0.01, 0.01)

    def __post_init__(self) -> None:
        for name in ("duration", "convergence_time"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise OptionError(name, v, "must be a finite number of seconds > 0")
        if self.duration > 3600:
            raise OptionError("duration", self.duration, "must be at most 3600 s")
        if self.warm_start not in WARM_STARTS:
            raise OptionError("warm_start", self.warm_start, f"must be one of {', '.join(WARM_STARTS)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise OptionError("seed", self.seed, "must be an integer >= 0")
        if len(self.phi0) == 0 or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in self.phi0
        ):
            raise OptionError("phi0", self.phi0, "must be finite angles [rad], one per joint")


PAPER_BOUNDS = (5e-3, 5e-3, 0.02)
"""The experiment's error bounds per joint [rad] (Sec. 3.2: ASSC's error "does not exceed" them)."""


register_bundle("hardware", Hardware, "experiment hardware (Sec. 3.2)", rank=80)
register_bundle("loop", DigitalLoop, "experiment digital loop", rank=85, assumptions=False)
register_bundle("experiment", ExperimentSetup, "experiment run", rank=90)
