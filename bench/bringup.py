"""Bring-up time of the whole graph: config read -> every component active.

    ./sarathi bench bringup [--runs N] [--config FILE]

Measures one process per component (the default) side by side with every
component composed into one process (the baseline: no per-process start cost).
Prints a table, then one JSON line with every figure.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import tempfile

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 50)  # never meet a system that is running
os.environ.setdefault("SARATHI_STATE_DIR", tempfile.mkdtemp(prefix="sarathi-bench-"))

from sarathi_core.bringup.config import load_config  # noqa: E402
from sarathi_core.bringup.manager import Bringup  # noqa: E402
from sarathi_core.bringup.runner import component_classes  # noqa: E402
from sarathi_core.cli.main import default_config  # noqa: E402


def measure(config, runs: int) -> list[float]:
    times = []
    for _ in range(runs):
        with Bringup(config) as bringup:
            bringup.start()
            failed = {o.name: o.message for o in bringup.outcomes.values() if not o.ok}
            if failed:
                raise SystemExit(f"components failed to come up: {failed}")
            times.append(bringup.startup_s)
    return times


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--config", default=str(default_config()))
    args = parser.parse_args()
    config = load_config(args.config, component_classes())
    separate = measure(dataclasses.replace(config, compose=False), args.runs)
    composed = measure(dataclasses.replace(config, compose=True), args.runs)
    n = len(config.components)
    print(f"bring-up of {n} components ({config.source}), {args.runs} runs each, to all active\n")
    print(f"{'mode':<28}{'median s':>10}{'max s':>10}")
    print(f"{'one process per component':<28}{statistics.median(separate):>10.2f}{max(separate):>10.2f}")
    print(f"{'composed (baseline)':<28}{statistics.median(composed):>10.2f}{max(composed):>10.2f}")
    print("\ntarget: whole graph active in under 10 s")
    print(
        json.dumps(
            {
                "components": n,
                "runs": args.runs,
                "separate_median_s": round(statistics.median(separate), 3),
                "separate_max_s": round(max(separate), 3),
                "composed_median_s": round(statistics.median(composed), 3),
                "composed_max_s": round(max(composed), 3),
                "target_s": 10.0,
                "meets_target": max(separate) < 10.0,
            }
        )
    )


if __name__ == "__main__":
    main()
