#!/usr/bin/env python3
"""Runs the engine benchmarks, each case in its own process, and prints time, peak memory and
ratios against the baseline case of the same size measured in the same invocation.

  /usr/bin/python3 scripts/bench.py [--bench build/engine/engine_bench] [--filter REGEX]
                                    [--baseline NAME=BASELINE ...]

Pairs given by --baseline (default: SimulateClosedForm=SimulateRk4Baseline) are reported as
baseline_time / time for equal arguments.
"""
import argparse
import json
import os
import platform
import re
import subprocess
import sys


def list_cases(bench, regex):
    out = subprocess.run([bench, "--benchmark_list_tests", f"--benchmark_filter={regex}"],
                         capture_output=True, text=True, check=True).stdout
    return [line.strip() for line in out.splitlines() if line.strip()]


def run_case(bench, case, min_time):
    args = [bench, f"--benchmark_filter=^{re.escape(case)}$", "--benchmark_format=json",
            f"--benchmark_min_time={min_time}", "--benchmark_repetitions=3",
            "--benchmark_report_aggregates_only=true"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit(f"{case}: benchmark exited with status {status}")
    data = json.loads(out)
    median = next(b for b in data["benchmarks"] if b.get("aggregate_name") == "median")
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[median["time_unit"]]
    return median["real_time"] * scale, usage.ru_maxrss / 1024.0, data["context"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default="build/engine/engine_bench")
    ap.add_argument("--filter", default="BM_Specify|BM_Simulate")
    ap.add_argument("--min-time", default="0.2")
    ap.add_argument("--baseline", action="append", default=None)
    opts = ap.parse_args()
    pairs = opts.baseline or ["SimulateClosedForm=SimulateRk4Baseline"]
    results = {}
    context = None
    for case in list_cases(opts.bench, opts.filter):
        ms, mib, context = run_case(opts.bench, case, opts.min_time)
        results[case] = (ms, mib)
    print(f"machine: {platform.node()} {context.get('num_cpus')} cpus @ {context.get('mhz_per_cpu')} MHz, "
          f"{platform.platform()}")
    print(f"{'case':45s} {'median ms':>12s} {'peak RSS MiB':>13s}")
    for case, (ms, mib) in results.items():
        print(f"{case:45s} {ms:12.3f} {mib:13.1f}")
    for pair in pairs:
        fast, slow = pair.split("=")
        for case, (ms, _) in results.items():
            if f"BM_{fast}/" not in case:
                continue
            other = case.replace(f"BM_{fast}/", f"BM_{slow}/")
            if other in results:
                print(f"ratio {slow}/{fast} {case.split('/', 1)[1]:>8s}: {results[other][0] / ms:8.1f}x")


if __name__ == "__main__":
    sys.exit(main())
