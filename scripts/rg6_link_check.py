#!/usr/bin/env python3
"""Our RG6 client against a Modbus server others wrote: `blindgrasp cell grip` (tokio-modbus
through `Rg6Link`) drives an RG6 emulated on pymodbus's own server (PyPI `pymodbus==3.16.1`,
its `SimDevice` with an action), as a Compute Box answers: unit 65, the command block at 0-2,
the state block at 258-275 (width in 0.1 mm at 267, busy and grip-detected bits at 268).

    python3 scripts/rg6_link_check.py target/debug/blindgrasp

The emulated fingers move at 100 mm/s toward the commanded width, busy until they arrive
(or, closing to 0, until they meet a 60 mm object, then grip-detected). The check: `cell
grip` opens to 110 mm and then closes at 40 N onto the object; each time the server saw one
write of the three command registers with the width and force in the RG6's units, and the
command printed the width the server's registers said. Exit status 0 when all hold.
"""
import asyncio
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from pymodbus.server import StartAsyncTcpServer
from pymodbus.simulator import DataType, SimData, SimDevice

UNIT = 65
PORT = 5021
WIDTH, STATUS = 267, 268
BUSY, GRIP_DETECTED = 1, 2
SPEED_TENTH_MM_S = 1000.0
OBJECT_TENTH_MM = 600


class Fingers:
    """The emulated RG6: where the fingers are, where they go, what was written."""

    def __init__(self):
        self.width = 1600.0
        self.target = 1600.0
        self.moved_at = time.monotonic()
        self.gripped = False
        self.commands = []

    def advance(self):
        now = time.monotonic()
        step = SPEED_TENTH_MM_S * (now - self.moved_at)
        self.moved_at = now
        stop_at = max(self.target, OBJECT_TENTH_MM) if self.target < self.width else self.target
        if self.width > stop_at:
            self.width = max(stop_at, self.width - step)
        else:
            self.width = min(stop_at, self.width + step)
        self.gripped = self.target == 0 and self.width <= OBJECT_TENTH_MM

    def busy(self):
        arrived = self.width == self.target or self.gripped
        return not arrived


FINGERS = Fingers()


async def action(function_code, start_address, address, count, registers, set_values):
    fingers = FINGERS
    if set_values is not None and address == 0 and len(set_values) == 3:
        force, width, control = set_values
        fingers.commands.append((force, width, control))
        fingers.advance()
        fingers.target = float(width)
    fingers.advance()

    def put(at, value):
        if start_address <= at < start_address + len(registers):
            registers[at - start_address] = value

    put(WIDTH, int(round(fingers.width)))
    put(STATUS, (BUSY if fingers.busy() else 0) | (GRIP_DETECTED if fingers.gripped else 0))
    return None


def serve():
    device = SimDevice(
        id=UNIT,
        simdata=[SimData(0, count=300, values=0, datatype=DataType.REGISTERS)],
        action=action,
    )
    asyncio.run(StartAsyncTcpServer(context=device, address=("127.0.0.1", PORT)))


def cell_file(blindgrasp, folder):
    """The virtual cell's file from `cell serve --write-cell`, its gripper moved to ours."""
    path = Path(folder) / "cell.toml"
    server = subprocess.Popen(
        [blindgrasp, "cell", "serve", "--any-ports", "--write-cell", str(path)],
        stdout=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 20
    while not path.exists():
        assert time.monotonic() < deadline, "the cell file was not written"
        time.sleep(0.05)
    server.terminate()
    server.wait()
    text = path.read_text()
    gripper = f"[gripper]\nhost = \"127.0.0.1\"\nport = {PORT}\ntimeout_s = 10.0\n"
    start = text.index("[gripper]")
    end = text.index("[", start + 1)
    path.write_text(text[:start] + gripper + "\n" + text[end:])
    return path


def grip(blindgrasp, cell, width_mm, force_n):
    out = subprocess.run(
        [blindgrasp, "cell", "grip", str(cell), str(width_mm), "--force-n", str(force_n), "--yes"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert out.returncode == 0, out
    return out.stdout.strip().splitlines()[-1]


def main(blindgrasp):
    threading.Thread(target=serve, daemon=True).start()
    time.sleep(1.0)
    with tempfile.TemporaryDirectory() as folder:
        cell = cell_file(blindgrasp, folder)
        opened = grip(blindgrasp, cell, 110, 120)
        assert opened == "gripper width 110.0 mm, grip detected false", opened
        closed = grip(blindgrasp, cell, 0, 40)
        assert closed == "gripper width 60.0 mm, grip detected true", closed
    assert FINGERS.commands == [(1200, 1100, 1), (400, 0, 1)], FINGERS.commands
    print(
        "pymodbus 3.16.1's server as an RG6 against blindgrasp cell grip (tokio-modbus): "
        f"opened to 110 mm, closed onto the 60 mm object with grip detected; commands {FINGERS.commands}"
    )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: rg6_link_check.py path/to/blindgrasp")
    main(sys.argv[1])
