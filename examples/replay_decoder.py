"""Replays a recorded decoder output into a running simulation's UDP HMI (stdlib only).

    python examples/replay_decoder.py examples/decoder_output.csv [--port 47474] [--rate 50]

The file: CSV with a header ``t,vx,vy,vz,trigger`` (s, m/s in the world frame, 0/1). Each
row becomes one 44-byte packet of the documented format (``assistive_drake.hmi.
udp_hmi_source``: ``<4sBBHId3d``: magic ADHM, version 1, flags bit 0 = trigger, reserved 0,
sequence, timestamp, vx, vy, vz), sent at the row's time; between rows the last one is
repeated at ``--rate`` Hz, so the link never goes stale. A lab's own decoder sends the same
packets from its own loop.
"""
import argparse
import csv
import socket
import struct
import time

PACKET = struct.Struct("<4sBBHId3d")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=47474)
    parser.add_argument("--rate", type=float, default=50.0, help="packets per second")
    args = parser.parse_args()
    with open(args.file, newline="") as f:
        rows = [(float(r["t"]), float(r["vx"]), float(r["vy"]), float(r["vz"]),
                 int(float(r["trigger"]))) for r in csv.DictReader(f)]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    start, sequence, k = time.monotonic(), 0, 0
    while k < len(rows):
        now = time.monotonic() - start
        while k + 1 < len(rows) and rows[k + 1][0] <= now:
            k += 1
        t, vx, vy, vz, trigger = rows[k]
        sock.sendto(PACKET.pack(b"ADHM", 1, trigger, 0, sequence & 0xFFFFFFFF, now,
                                vx, vy, vz), (args.host, args.port))
        sequence += 1
        if k == len(rows) - 1:
            break
        time.sleep(1.0 / args.rate)
    print(f"sent {sequence} packets in {time.monotonic() - start:.2f} s")


if __name__ == "__main__":
    main()
