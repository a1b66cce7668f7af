#!/usr/bin/env python3
"""Our virtual cell against a client others wrote: SDU's ur_rtde (PyPI `ur_rtde==1.6.5`) —
its RTDEReceiveInterface with its default recipe (58 fields at 500 Hz), and its
DashboardClient.

    python3 scripts/ur_rtde_check.py target/debug/blindgrasp

Starts `blindgrasp cell serve` (the default scene, the arm at home) on 127.0.0.1 (ports 30004 and
29999, ur_rtde's fixed ones), and checks that the RTDE client connects, reads the simulated
arm's joints, sees the controller's clock advance as the wall clock does, and refuses a field
the controller does not know; and that the dashboard client reads the version, the robot
mode and the safety status, has an unlock acknowledged, and plays and stops the program.
Exit status 0 when all hold.
"""
import math
import subprocess
import sys
import time

import dashboard_client
import rtde_receive

# `Ur10e::HOME`: upper arm up, forearm forward, the tool pointing down.
HOME = [math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]


def main(server_path):
    server = subprocess.Popen([server_path, "cell", "serve"], stdout=subprocess.PIPE, text=True)
    try:
        assert server.stdout.readline().startswith("virtual cell"), "the cell did not start"
        receive = rtde_receive.RTDEReceiveInterface("127.0.0.1")
        assert receive.isConnected()
        joints = receive.getActualQ()
        assert all(abs(a - b) < 1e-9 for a, b in zip(joints, HOME)), joints
        first = receive.getTimestamp()
        # urcl waits for a controller up 40 s; ours starts at 50.
        assert first >= 40.0, first
        time.sleep(1.0)
        elapsed = receive.getTimestamp() - first
        assert 0.9 < elapsed < 1.1, f"the controller's clock moved {elapsed} s in 1 s"
        receive.disconnect()
        try:
            rtde_receive.RTDEReceiveInterface("127.0.0.1", 500.0, ["timestamp", "no_such_field"])
        except RuntimeError as refused:
            assert "no_such_field" in str(refused), refused
        else:
            raise AssertionError("an unknown field was accepted")
        dashboard = dashboard_client.DashboardClient("127.0.0.1")
        dashboard.connect()
        assert dashboard.polyscopeVersion() == "5.15.0.0", dashboard.polyscopeVersion()
        assert dashboard.robotmode() == "Robotmode: RUNNING", dashboard.robotmode()
        assert dashboard.safetystatus() == "Safetystatus: NORMAL", dashboard.safetystatus()
        dashboard.unlockProtectiveStop()
        assert dashboard.isInRemoteControl()
        dashboard.play()
        assert dashboard.running() and dashboard.programState().startswith("PLAYING")
        dashboard.stop()
        assert not dashboard.running()
        dashboard.disconnect()
        print("ur_rtde 1.6.5 against blindgrasp cell serve: RTDE connected, the simulated joints "
              f"read, clock {elapsed:.3f} s per s, an unknown field refused; dashboard read, "
              "an unlock acknowledged, the program played and stopped")
    finally:
        server.kill()


if __name__ == "__main__":
    main(sys.argv[1])
