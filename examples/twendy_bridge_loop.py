"""Drive a TWENDY-ONE controller over twendy-bridge at 100 Hz (here: the emulator, in-process).

On a real hand, point the config at the controller and leave out the emulator::

    TwendyBridgeConfig(host="192.168.1.20", port=50420)

The loop flexes the index MP1 motor and back, printing the motor, its spring's displacement and
the joint angle that follows (motor minus spring); ``with`` stops the servo however it exits.

    python examples/twendy_bridge_loop.py [SECONDS]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from handsdk.drivers.twendy_bridge import TwendyBridgeConfig, TwendyBridgeHand
from handsdk.hands import twendy_one as t1
from handsdk.interfaces import JointTarget
from handsdk.sim.emulators.twendy_bridge import TwendyBridgeEmulator


def main(seconds: float) -> None:
    motor = t1.MOTOR_NAMES.index("index_mp1")
    joint = t1.JOINT_NAMES.index("index_mp1")
    spring = t1.SPRING_JOINTS.index("index_mp1")
    with TwendyBridgeEmulator() as controller:
        host, port = controller.address
        with TwendyBridgeHand("hand", TwendyBridgeConfig(host=host, port=port)) as hand:
            hand.activate()
            start = np.array(hand.read().positions)
            period, next_tick = 0.01, time.monotonic()
            for k in range(int(seconds / period)):
                state = hand.read()
                if k % 50 == 0:
                    springs, joints = hand.spec.spring_displacements(state), hand.spec.joint_angles(state)
                    print(f"t {k * period:4.1f} s  motor {state.positions[motor]:+.3f}  spring "
                          f"{springs[spring]:+.4f}  joint {joints[joint]:+.3f} rad")
                target = start.copy()
                target[motor] += 0.4 * np.sin(np.pi * k * period)
                hand.command(JointTarget(target))
                next_tick += period
                time.sleep(max(0.0, next_tick - time.monotonic()))
            print(f"{hand.link.counters.states} states received, {hand.link.counters.late} late, "
                  f"{hand.link.counters.bad} bad")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
