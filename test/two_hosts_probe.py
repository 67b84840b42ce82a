"""Records what the cell host sees, for test_two_hosts.py: run inside the cell's namespace with
$SARATHI_HOST_CONFIG set, it writes one JSON line per message to the file it is given:
the simulator's ground truth (``truth``: header stamp s, positions and velocities of the arm, rad,
rad/s), every set-point on /sarathi/robot/command (``cmd``: header stamp s, sequence, accelerations rad/s^2) and every
event (``event``: type, severity, message, data). Runs until SIGTERM or SIGINT."""

from __future__ import annotations

import json
import signal
import sys
import threading


def main(out_path: str) -> int:
    from sarathi_core.bringup.hosts import host_from_environment
    from sarathi_core.framework.settings import state_dir

    host_from_environment(state_dir() / "hosts")  # before rclpy: this host's DDS set-up
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC
    from sarathi_msgs.msg import Event, JointCommand

    stream = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
    out = open(out_path, "w", buffering=1)
    lock = threading.Lock()

    def write(record: dict) -> None:
        with lock:
            out.write(json.dumps(record) + "\n")

    def stamp(header) -> float:
        return header.stamp.sec + header.stamp.nanosec * 1e-9

    rclpy.init()
    node = rclpy.create_node("two_hosts_probe")
    node.create_subscription(
        JointState,
        "/sarathi_sim/ground_truth",
        lambda m: write({"k": "truth", "s": stamp(m.header), "p": list(m.position[:6]), "v": list(m.velocity[:6])}),
        stream,
    )
    node.create_subscription(
        JointCommand,
        "/sarathi/robot/command",
        lambda m: write({"k": "cmd", "s": stamp(m.header), "seq": int(m.sequence), "a": list(m.accelerations)}),
        stream,
    )
    node.create_subscription(
        Event,
        EVENTS_TOPIC,
        lambda e: write(
            {
                "k": "event",
                "type": e.type,
                "severity": int(e.severity),
                "message": e.error.message,
                "data": {kv.key: kv.value for kv in e.data},
            }
        ),
        EVENTS_QOS,
    )
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    try:
        while not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
