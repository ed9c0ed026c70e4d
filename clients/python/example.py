#!/usr/bin/python3
"""Starts a run on a running couav system, watches it, and prints its evaluation metrics as a
table (and writes them as CSV with --csv FILE).

  couav run --serve --method greedy &            # prints each service's address
  clients/python/example.py --fleet 127.0.0.1:PORT --metrics 127.0.0.1:PORT --method greedy

With --tls DIR (a keystore of `couav security init DIR`), mutual TLS as the ctl identity.
"""
import argparse
import csv
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import couav_client  # noqa: E402
from couav_client import pb  # noqa: E402

SHOWN = ("average_reward", "collection_rate", "completion_rate", "duplicate_visits")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fleet", required=True, help="fleet_sim's control address HOST:PORT")
    p.add_argument("--metrics", required=True, help="the collector's control address HOST:PORT")
    p.add_argument("--tls", help="keystore folder: mutual TLS as the ctl identity")
    p.add_argument("--method", default="greedy")
    p.add_argument("--episodes", type=int, default=0, help="training episodes")
    p.add_argument("--eval-episodes", type=int, default=3)
    p.add_argument("--run-id", default="python-example")
    p.add_argument("--csv", help="also write the table here")
    a = p.parse_args()

    fleet = couav_client.Fleet(a.fleet, a.tls)
    metrics = couav_client.Metrics(a.metrics, a.tls)
    run = fleet.start(a.method, a.episodes, a.eval_episodes, run_id=a.run_id)
    print(f"started {run}")

    def progress(s):
        print(f"  {pb.RunState.Name(s.state)} {pb.Phase.Name(s.phase)} episode {s.episode} "
              f"step {s.step}")
    status = fleet.wait(run, progress)
    print(f"{run}: {pb.RunState.Name(status.state)}, missed decisions {status.missed_decisions}")

    # The metrics reach the collector over DDS, just after the run ends: ten seconds at most.
    rounds = a.episodes + a.eval_episodes
    for _ in range(200):
        if metrics.count(run).episode_samples >= rounds:
            break
        time.sleep(0.05)
    else:
        raise couav_client.CouavError(f"the collector holds fewer than {rounds} rounds of {run}")
    names, rows = metrics.table(run, "eval")
    shown = [n for n in SHOWN if n in names]
    print("episode " + " ".join(f"{n:>18}" for n in shown))
    for row in rows:
        values = dict(zip(names, row[1:]))
        print(f"{row[0]:>7} " + " ".join(f"{values[n]:>18.4f}" for n in shown))
    if a.csv:
        tmp = a.csv + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["episode"] + names)
            w.writerows(rows)
        os.replace(tmp, a.csv)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except couav_client.CouavError as e:
        sys.stderr.write(f"example: {e}\n")
        sys.exit(1)
