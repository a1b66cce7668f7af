#!/usr/bin/python3
"""Our skin topic against ROS 1's own tools: Debian's rosmaster and rospy (`apt-get install
ros-core python3-rospy`; run with Debian's python3, where they live).

    /usr/bin/python3 scripts/ros1_check.py target/debug/blindgrasp

Starts a rosmaster on 127.0.0.1:11311 and `blindgrasp cell serve --ros-master` (the default
scene; any ports), which registers `/airskin_status` with it. Checks that genpy's MD5 of
`float32[] pressures` is the one our publisher sends; that a rospy subscriber of that type
receives the simulated pads (one value each); and that our subscriber, finding a rospy
publisher's `/skin_check` through the master (`cell check --connect` on the cell file with
that topic), reads the pressures rospy sends. Exit status 0 when all hold.
"""
import math
import os
import subprocess
import sys
import tempfile
import threading
import time

MASTER = "http://127.0.0.1:11311"
os.environ["ROS_MASTER_URI"] = MASTER
os.environ["ROS_IP"] = "127.0.0.1"

import genpy.dynamic  # noqa: E402
import rospy  # noqa: E402

OUR_MD5 = "f07803ec936ff4605f313dd88545e5bb"  # crates/real/src/tcpros.rs, SKIN_MD5
PADS = 11


def wait_for(what, condition, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"{what} did not happen"
        time.sleep(0.05)


def main(server_path):
    work = tempfile.mkdtemp()
    cell = os.path.join(work, "cell.toml")
    master = subprocess.Popen(["rosmaster", "--core", "-p", "11311"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    server = None
    try:
        time.sleep(1.0)
        server = subprocess.Popen([server_path, "cell", "serve", "--any-ports", "--ros-master",
                                   MASTER, "--write-cell", cell], stdout=subprocess.DEVNULL)
        wait_for("the cell file", lambda: os.path.exists(cell))
        status = genpy.dynamic.generate_dynamic("airskin/AirskinStatus",
                                                "float32[] pressures")["airskin/AirskinStatus"]
        assert status._md5sum == OUR_MD5, status._md5sum
        rospy.init_node("ros1_check", anonymous=True, disable_signals=True)
        received = []
        rospy.Subscriber("/airskin_status", status, lambda m: received.append(m.pressures))
        wait_for("ten skin messages", lambda: len(received) >= 10)
        assert all(len(p) == PADS for p in received), received[:3]
        assert any(all(math.isfinite(v) for v in p) for p in received), received[:3]

        publisher = rospy.Publisher("/skin_check", status, queue_size=1)
        sent = [float(i + 1) for i in range(PADS)]
        stop = threading.Event()

        def publish():
            while not stop.is_set():
                publisher.publish(status(pressures=sent))
                time.sleep(1 / 30)

        threading.Thread(target=publish, daemon=True).start()
        with open(cell) as f:
            text = f.read().replace('topic = "/airskin_status"', 'topic = "/skin_check"')
        checked = os.path.join(work, "check.toml")
        with open(checked, "w") as f:
            f.write(text)
        time.sleep(0.5)
        out = subprocess.run([server_path, "cell", "check", checked, "--connect"],
                             capture_output=True, text=True, timeout=60)
        stop.set()
        assert out.returncode == 0, out.stderr
        pads = next(line for line in out.stdout.splitlines() if line.startswith("pads"))
        read = [float(v) for v in pads[len("pads ["):-1].split(", ")]
        assert read == sent, (read, sent)
        print(f"rosmaster and rospy against blindgrasp: genpy's MD5 is ours, rospy received "
              f"{len(received)} skin messages of {PADS} pads, and our subscriber found "
              "rospy's publisher through the master and read what it sent")
    finally:
        if server:
            server.kill()
        master.kill()


if __name__ == "__main__":
    main(sys.argv[1])
