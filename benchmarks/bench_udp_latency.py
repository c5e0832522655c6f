"""Benchmark: end-to-end latency from a UDP packet to the change of the commanded TCP
velocity, in the drinking diagram running live (realtime rate 1).

    python benchmarks/bench_udp_latency.py [--packets 100] [--period 0.2]

A sender thread sends 50 Hz packets whose velocity switches every ``--period`` s and notes
the wall time of each switch; a simulator monitor notes the wall time at which the planner's
``V_WT_commanded`` first shows it (the UDP source drains its socket every 20 ms, the planner
runs at 50 Hz). JSON lines: the latency's median and 99th percentile, and the realtime rate.
"""

import argparse
import socket
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from common import emit

from assistive_drake import build_diagram, load_scenario
from assistive_drake.hmi import pack_packet


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packets", type=int, default=100, help="velocity switches")
    parser.add_argument("--period", type=float, default=0.2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "udp.scenario.yaml"
        path.write_text("base: drinking\nhmi: {participant: null, udp: {port: 0}}\n"
                        "recording: {html: false}\nsimulation: {target_realtime_rate: 1.0}\n")
        built = build_diagram(load_scenario(str(path)))
    source = built.parts["hmi"].systems["hmi"]
    planner = built.parts["planner"]
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.set_target_realtime_rate(1.0)
    pc = planner.GetMyContextFromRoot(context)
    speeds = [0.02 * (1 + k % 2) for k in range(args.packets)]  # ±y, alternating size
    sent, seen = {}, {}

    def monitor(root):
        vy = round(float(planner.get_output_port_V_WT_commanded().Eval(pc)[4]), 6)
        for k, speed in enumerate(speeds):
            if k in sent and k not in seen and abs(vy + speed) < 1e-9 and \
                    (k == 0 or speeds[k - 1] != speed):
                seen[k] = time.perf_counter()
        return None

    def sender():
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        seq, start = 0, time.perf_counter()
        for k, speed in enumerate(speeds):
            sent[k] = time.perf_counter()
            while time.perf_counter() - sent[k] < args.period:
                sock.sendto(pack_packet(seq, [0.0, -speed, 0.0], timestamp=time.perf_counter()
                                        - start), ("127.0.0.1", source.port))
                seq += 1
                time.sleep(0.02)
        sock.close()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    thread = threading.Thread(target=sender)
    simulator.ResetStatistics()
    wall = time.perf_counter()
    thread.start()
    t_end = context.get_time() + args.packets * args.period + 0.5
    simulator.AdvanceTo(t_end)
    wall = time.perf_counter() - wall
    thread.join()
    source.close()
    latency = np.array([seen[k] - sent[k] for k in sorted(seen)])
    emit(figure="udp_to_command_latency_median_ms", value=1e3 * float(np.median(latency)),
         p99_ms=1e3 * float(np.percentile(latency, 99)), n=int(latency.size),
         missed=len(speeds) - int(latency.size))
    emit(figure="udp_live_realtime_rate", value=(t_end - 0.5) / wall)


if __name__ == "__main__":
    main()
