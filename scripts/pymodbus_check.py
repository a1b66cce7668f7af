#!/usr/bin/env python3
"""Our virtual cell's RG6 against a Modbus client others wrote: pymodbus (PyPI
`pymodbus==3.16.1`), as the community RG6 drivers drive a Compute Box.

    python3 scripts/pymodbus_check.py target/debug/blindgrasp

Starts `blindgrasp cell serve` (the default scene, the arm at home, the fingers open) on
127.0.0.1 and, as unit 65 on port 5020, reads the state block (258-275), grips to 100 mm and
then to 0 mm at 40 N with one write of registers 0-2 each, waits for the busy bit to rise and
fall, and checks the width the fingers report; a write into the state block and a request for
another unit are refused with Modbus exceptions. Exit status 0 when all hold.
"""
import subprocess
import sys
import time

from pymodbus.client import ModbusTcpClient

UNIT = 65
WIDTH, STATUS = 267 - 258, 268 - 258
BUSY, GRIP_DETECTED = 1, 2


def state(client):
    block = client.read_holding_registers(258, count=18, device_id=UNIT)
    assert not block.isError(), block
    return block.registers[WIDTH], block.registers[STATUS]


def grip(client, width_tenth_mm, force_decinewton):
    """One command, then the busy bit up and down again; the width and status at the end."""
    written = client.write_registers(0, [force_decinewton, width_tenth_mm, 1], device_id=UNIT)
    assert not written.isError(), written
    deadline = time.monotonic() + 20.0
    seen_busy = False
    while time.monotonic() < deadline:
        width, status = state(client)
        seen_busy |= bool(status & BUSY)
        if seen_busy and not status & BUSY:
            return width, status
        time.sleep(0.01)
    raise AssertionError(f"the grip to {width_tenth_mm} did not finish: {state(client)}")


def main(server_path):
    server = subprocess.Popen([server_path, "cell", "serve"], stdout=subprocess.PIPE, text=True)
    try:
        assert server.stdout.readline().startswith("virtual cell"), "the cell did not start"
        client = ModbusTcpClient("127.0.0.1", port=5020)
        assert client.connect()
        width, status = state(client)
        assert abs(width - 1500) <= 2 and not status & BUSY, (width, status)
        width, status = grip(client, 1000, 400)
        assert abs(width - 1000) <= 5 and not status & GRIP_DETECTED, (width, status)
        # Nothing between the fingers: they close fully, no grip detected.
        width, status = grip(client, 0, 400)
        assert width <= 60 and not status & GRIP_DETECTED, (width, status)
        refused = client.write_registers(267, [0], device_id=UNIT)
        assert refused.isError() and refused.exception_code == 2, refused
        other = client.read_holding_registers(258, count=18, device_id=1)
        assert other.isError() and other.exception_code == 0x0B, other
        client.close()
        print("pymodbus 3.16.1 against blindgrasp cell serve's RG6: state read, gripped to "
              f"100 mm and closed to {width / 10:.1f} mm, a bad write and another unit refused")
    finally:
        server.kill()


if __name__ == "__main__":
    main(sys.argv[1])
