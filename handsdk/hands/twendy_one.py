"""The TWENDY-ONE hand (Waseda, Sugano lab): what is known of it, and what we had to estimate.

Known (seed 000 Sec. III-A, seed 004 Sec. II, ``shared/reference/stage_twendy.md`` B.1): four
fingers (thumb, index, middle, little), 16 joints driven by 13 motors; the DIP and PIP joints of
index, middle and little are coupled; the DIP and MP1 joints have springs, the thumb none, so a
joint angle is its motor angle minus the spring displacement; MP1 flexes in the finger's sagittal
plane and MP2 abducts (seed 004 Sec. V: "abduction/adduction of the index MP2 joint"); a
silicone skin with 241 tactile sensors, a 6-axis F/T sensor in each fingertip, 8-bit sensor
resolution; fingernails; about 20 cm long with a 10 cm palm; sampled every 10 ms (seed 004).

Not known: no public kinematics, CAD, model or driver exists (reference B.2). Every other number
here is an :class:`Fact` with ``estimate`` saying how we chose it; each can be overridden by
name (:func:`twendy_parameters`, the ``model`` field of the TWENDY-ONE backends' configuration),
and ``docs/hardware/twendy-one.md`` lists them all (a test checks the list is complete).

Coordinates: 13 motors (what is commanded, ``HandSpec.joint_names``) and 16 joints
(``HandSpec.transmission.joint_names``), both finger by finger in the order index, middle,
little, thumb (the Allegro's order, thumb last).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.specs import HandSpec, Spring, Transmission, frozen_array

FINGERS = ("index", "middle", "little", "thumb")
COUPLED_FINGERS = ("index", "middle", "little")
FINGER_JOINTS = ("mp2", "mp1", "pip", "dip")  # abduction, flexion, flexion, flexion (coupled)
FINGER_MOTORS = ("mp2", "mp1", "pip")  # the DIP follows the PIP's motor
THUMB_JOINTS = ("cm1", "cm2", "mp", "ip")  # seed 000 Sec. III-B names CM1 and CM2
SPRUNG = ("mp1", "dip")  # seed 000 Sec. III-A

MOTOR_NAMES = tuple(f"{f}_{j}" for f in COUPLED_FINGERS for j in FINGER_MOTORS) + tuple(
    f"thumb_{j}" for j in THUMB_JOINTS)
JOINT_NAMES = tuple(f"{f}_{j}" for f in COUPLED_FINGERS for j in FINGER_JOINTS) + tuple(
    f"thumb_{j}" for j in THUMB_JOINTS)
SPRING_JOINTS = tuple(f"{f}_{j}" for f in COUPLED_FINGERS for j in SPRUNG)
# Seed 000 Sec. III-A: "the 3 motors of the index finger and the 4 motors of the thumb were controlled".
ACTIVE_MOTORS = tuple(MOTOR_NAMES.index(m) for m in MOTOR_NAMES if m.startswith(("index_", "thumb_")))

N_SKIN_SENSORS = 241  # seed 000 Sec. III-A, seed 004 Sec. II
SKIN_BITS = 8  # seed 000: "Each sensor has 1/256 (8 bit) resolution"
SAMPLE_PERIOD = 0.010  # s, seed 004 Sec. III: "The sampling rate is 10ms"
HAND_LENGTH = 0.20  # m, seed 000 Sec. III-A: "about 20 cm long"
PALM_WIDTH = 0.10  # m, seed 000 Sec. III-A: "the palm is 10 cm wide"


@dataclass(frozen=True)
class Fact:
    """One number of the hand, with where it comes from.

    Exactly one of ``source`` (a citation) and ``estimate`` (our reasoning, where no source gives
    the number) is set.
    """

    value: float
    unit: str
    source: str = ""
    estimate: str = ""

    @property
    def is_estimate(self) -> bool:
        return bool(self.estimate)


_FINGER_LEN = "an adult woman's finger (the press: 'sized like an average adult female hand', reference B.1) " \
              "scaled so palm plus middle finger make the published 20 cm"
_LIMIT = "a human finger's range, kept inside what the published photographs show (no range is published)"
_SPRING_K = ("chosen so a 10 N fingertip force (seed 000 Fig. 7 shows forces to 40 N) gives about 0.1 rad "
             "of displacement: visible, as in seed 004 where the spring angles are features")
_SPRING_RANGE = "a quarter of the joint's range each way; no range is published"

FACTS: dict[str, Fact] = {
    "hand_length": Fact(HAND_LENGTH, "m", source="seed 000 Sec. III-A, seed 004 Sec. II"),
    "palm_width": Fact(PALM_WIDTH, "m", source="seed 000 Sec. III-A, seed 004 Sec. II"),
    "sample_period": Fact(SAMPLE_PERIOD, "s", source="seed 004 Sec. III"),
    "palm_length": Fact(0.095, "m", estimate="hand length minus the middle finger (0.105 m), a human ratio"),
    "palm_thickness": Fact(0.028, "m", estimate="a woman's palm, about 28 mm thick"),
    "finger_radius": Fact(0.0085, "m", estimate="17 mm wide fingers: four across a 10 cm palm with gaps"),
    "finger_spacing": Fact(0.024, "m", estimate="palm width over four finger slots, minus the thumb side"),
    "proximal_length": Fact(0.045, "m", estimate=_FINGER_LEN),
    "middle_length": Fact(0.030, "m", estimate=_FINGER_LEN),
    "distal_length": Fact(0.030, "m", estimate=_FINGER_LEN + " (to the tip of the pad)"),
    "index_scale": Fact(0.95, "", estimate="the index a little shorter than the middle finger, as a human's"),
    "little_scale": Fact(0.80, "", estimate="the little finger 80% of the middle, as a human's"),
    "thumb_metacarpal_length": Fact(0.040, "m", estimate="human thumb proportions"),
    "thumb_proximal_length": Fact(0.035, "m", estimate="human thumb proportions"),
    "thumb_distal_length": Fact(0.030, "m", estimate="human thumb proportions (to the tip of the pad)"),
    "thumb_base_height": Fact(0.045, "m", estimate="the thumb's CM joints low on the palm, as a human's, "
                              "high enough that the thumb reaches under the index fingertip"),
    "thumb_base_depth": Fact(0.0084, "m", estimate="the thumb's CM joints just behind the palm's palmar face"),
    "palm_density": Fact(600.0, "kg/m^3", estimate="the palm a shell around wiring: half the links' density"),
    "thumb_base_inset": Fact(0.02, "m", estimate="the thumb's base in front of the palm, 2 cm in from its "
                             "index-side edge, so thumb and index pads can meet"),
    "index_base_inset": Fact(0.016, "m", estimate="the index's base 16 mm in from the palm's index-side edge"),
    "middle_radius_scale": Fact(0.95, "", estimate="fingers taper towards the tip, as a human's"),
    "distal_radius_scale": Fact(0.9, "", estimate="fingers taper towards the tip, as a human's"),
    "thumb_metacarpal_radius_scale": Fact(1.1, "", estimate="the thumb is thicker than a finger, as a human's"),
    "thumb_proximal_radius_scale": Fact(1.05, "", estimate="the thumb is thicker than a finger, as a human's"),
    "ft_mount_fraction": Fact(0.25, "", estimate="the F/T sensor sits a quarter along the distal link; the "
                              "fingertip (pad and nail) is the rest"),
    "joint_damping": Fact(0.02, "N*m*s/rad", estimate="gear friction of a small geared motor"),
    "nail_thickness": Fact(0.0015, "m", estimate="a thin hard plate on the dorsal side of each distal link"),
    "nail_width_fraction": Fact(0.75, "", estimate="the nail three quarters of the fingertip's radius wide (each way)"),
    "nail_length_fraction": Fact(0.7, "", estimate="the nail 70% of the fingertip's length, towards its tip"),
    "skin_thickness": Fact(0.003, "m", estimate="a few mm of silicone (seed 000: 'soft skin made from silicone')"),
    "skin_timeconst": Fact(0.004, "s", estimate="MuJoCo contact time constant: a few mm of give under a few N "
                           "on a light object, as a soft silicone skin shows"),
    "skin_friction": Fact(1.0, "", estimate="silicone on foam or plastic"),
    "nail_friction": Fact(0.2, "", estimate="a hard smooth nail slips (it picks coins by its edge, reference B.1)"),
    "link_density": Fact(1200.0, "kg/m^3", estimate="motors in the joints (seed 000) make the links dense: "
                         "plastic and metal, about 1.2 g/cm^3 over the link's volume"),
    "dip_pip_ratio": Fact(1.0, "", estimate="the DIP follows the PIP one to one, as a human's roughly does; "
                          "the ratio is not published (reference B.2)"),
    "mp1_stiffness": Fact(4.0, "N*m/rad", estimate=_SPRING_K + " at the MP1 (lever about 0.08 m)"),
    "dip_stiffness": Fact(1.0, "N*m/rad", estimate=_SPRING_K + " at the DIP (lever about 0.02 m)"),
    "mp1_spring_range": Fact(0.35, "rad", estimate=_SPRING_RANGE),
    "dip_spring_range": Fact(0.35, "rad", estimate=_SPRING_RANGE),
    "spring_damping": Fact(0.01, "N*m*s/rad", estimate="a little friction in the spring's guide, so it does not ring"),
    "motor_kp": Fact(6.0, "N*m/rad", estimate="a stiff position servo: 0.1 rad error gives 0.6 N*m"),
    "motor_kd": Fact(0.08, "N*m*s/rad", estimate="near-critical damping of kp with the armature below"),
    "motor_armature": Fact(0.001, "kg*m^2", estimate="reflected inertia of a small geared motor"),
    "motor_torque_limit": Fact(1.2, "N*m", estimate="a fingertip force near 15 N at 8 cm; seed 000's 40 N "
                               "readings come with both fingers squeezing"),
    "max_step": Fact(0.05, "rad", estimate="5 rad/s at 100 Hz, as the Allegro's limit in this SDK"),
    "skin_counts_per_newton": Fact(25.5, "counts/N", estimate="the 8-bit range (255) spans 10 N per sensor"),
    "skin_noise_counts": Fact(1.0, "counts", estimate="one count of noise: seed 004 found the skin noisier than F/T"),
    "ft_noise_force": Fact(0.02, "N", estimate="noise of a small 6-axis sensor"),
    "ft_noise_torque": Fact(0.0005, "N*m", estimate="noise of a small 6-axis sensor"),
}

# Joint limits, rad (lower, upper): all estimates (reference B.2: no ranges are published).
_FINGER_LIMITS = {"mp2": (-0.35, 0.35), "mp1": (-0.2, 1.57), "pip": (0.0, 1.75), "dip": (0.0, 1.75)}
_THUMB_LIMITS = {"cm1": (-0.2, 1.6), "cm2": (-0.3, 1.3), "mp": (-0.2, 1.4), "ip": (-0.2, 1.5)}
for _joint in JOINT_NAMES:
    _finger, _part = _joint.split("_", 1)
    _lo, _hi = (_THUMB_LIMITS if _finger == "thumb" else _FINGER_LIMITS)[_part]
    FACTS[f"{_joint}_lower"] = Fact(_lo, "rad", estimate=_LIMIT)
    FACTS[f"{_joint}_upper"] = Fact(_hi, "rad", estimate=_LIMIT)
del _joint, _finger, _part, _lo, _hi


class TwendyParameters(Mapping[str, float]):
    """The numbers of one TWENDY-ONE model: :data:`FACTS` with configured overrides.

    >>> p = twendy_parameters({"dip_stiffness": 2.0})
    >>> p["dip_stiffness"], p["mp1_stiffness"]
    (2.0, 4.0)
    """

    def __init__(self, values: Mapping[str, float]) -> None:
        self._values = dict(values)

    def __getitem__(self, key: str) -> float:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def limits(self, joint: str) -> tuple[float, float]:
        return self._values[f"{joint}_lower"], self._values[f"{joint}_upper"]

    def finger_scale(self, finger: str) -> float:
        return {"index": self["index_scale"], "little": self["little_scale"]}.get(finger, 1.0)

    def link_length(self, finger: str, link: str) -> float:
        """m, of ``link`` (proximal, middle, distal; the thumb's metacarpal, proximal, distal),
        the distal to the tip of its pad."""
        if finger == "thumb":
            return self[f"thumb_{link}_length"]
        return self[f"{link}_length"] * self.finger_scale(finger)

    def link_radius(self, finger: str, link: str) -> float:
        """m, of ``link``'s capsule (the distal's: its pad's)."""
        name = f"thumb_{link}_radius_scale" if finger == "thumb" else f"{link}_radius_scale"
        return self["finger_radius"] * self._values.get(name, 1.0)

    def fingertip_length(self, finger: str) -> float:
        """m, of the fingertip (pad and nail) beyond the F/T sensor."""
        return self.link_length(finger, "distal") * (1.0 - self["ft_mount_fraction"])


def twendy_parameters(overrides: Mapping[str, float] | None = None) -> TwendyParameters:
    """:data:`FACTS`' values with ``overrides`` by name.

    Raises:
        ConfigurationError: an unknown name, a non-finite value, or limits that cross.
    """
    values = {k: f.value for k, f in FACTS.items()}
    for key, value in (overrides or {}).items():
        if key not in FACTS:
            raise ConfigurationError(f"unknown TWENDY-ONE parameter {key!r}; known: {', '.join(sorted(FACTS))}")
        if not math.isfinite(float(value)):
            raise ConfigurationError(f"TWENDY-ONE parameter {key!r} must be finite, got {value!r}")
        values[key] = float(value)
    params = TwendyParameters(values)
    for joint in JOINT_NAMES:
        lo, hi = params.limits(joint)
        if not lo < hi:
            raise ConfigurationError(f"TWENDY-ONE {joint}: lower limit {lo} is not below upper {hi}")
    return params


def twendy_transmission(params: TwendyParameters) -> Transmission:
    """The coupling (DIP on the PIP's motor) and the MP1 and DIP springs, as data."""
    drive = []
    ratio = []
    for joint in JOINT_NAMES:
        finger, part = joint.split("_", 1)
        motor = f"{finger}_pip" if part == "dip" else joint
        drive.append(MOTOR_NAMES.index(motor))
        ratio.append(params["dip_pip_ratio"] if part == "dip" else 1.0)
    springs = []
    for joint in SPRING_JOINTS:
        part = joint.split("_", 1)[1]
        reach = params[f"{part}_spring_range"]
        springs.append(Spring(JOINT_NAMES.index(joint), params[f"{part}_stiffness"], -reach, reach))
    lower, upper = zip(*(params.limits(j) for j in JOINT_NAMES))
    return Transmission(JOINT_NAMES, tuple(drive), frozen_array(ratio), frozen_array(lower),
                        frozen_array(upper), tuple(springs))


def twendy_one_spec(params: TwendyParameters | None = None,
                    active_joints: tuple[int, ...] = ACTIVE_MOTORS) -> HandSpec:
    """The :class:`HandSpec`: 13 motors commanded, 16 joints through the transmission.

    >>> spec = twendy_one_spec()
    >>> spec.n_motors, spec.transmission.n_joints, spec.n_springs
    (13, 16, 6)
    """
    p = params if params is not None else twendy_parameters()
    lower, upper = zip(*(p.limits(m) for m in MOTOR_NAMES))
    return HandSpec(
        name="twendy_one_left",
        joint_names=MOTOR_NAMES,
        lower=frozen_array(lower),
        upper=frozen_array(upper),
        torque_limits=frozen_array(np.full(len(MOTOR_NAMES), p["motor_torque_limit"])),
        max_step=p["max_step"],
        active_joints=active_joints,
        transmission=twendy_transmission(p),
    )


def estimates() -> dict[str, Fact]:
    """Every number no source gives, by name (what ``docs/hardware/twendy-one.md`` lists)."""
    return {k: f for k, f in FACTS.items() if f.is_estimate}


# Home: fingers slightly flexed, thumb opposed below the index (motor order), rad; an estimate.
HOME = np.array([0.0, 0.3, 0.3, 0.0, 0.5, 0.6, 0.0, 0.5, 0.6, 1.0, 0.2, 0.2, 0.2])
