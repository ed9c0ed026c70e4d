#!/usr/bin/env python3
"""The lockstep step in compose under each deployment option, measured as a difference of steps.

Each variant is a compose stack brought up fresh (`down -v` before and after), one evaluation
run of the runner (COUAV_EPISODES=0, COUAV_EVAL_EPISODES=N, the same method and seed in every
variant), then fleet_sim's own step timing read with `couavctl status` (step_us_p50: the step
with the slowest station's compute taken off). Variants are interleaved round by round, so a
drift of the machine falls on all of them alike; the table gives each variant's median over the
rounds and its ratio to the default's.

Variants (docs/DEPLOYMENT.md, "The step in containers"):
  default       compose.yaml as shipped: bridge network, UDPv4, multicast discovery, healthchecks,
                DDS Security and mutual TLS
  nodds-security  the same with DDS Security off (COUAV_DDS_SECURITY_DIR=; gRPC keeps TLS)
  nohealth      the same with every healthcheck removed (the runner waits for the gRPC ports)
  discovery     + deploy/compose.discovery.yaml: the Fast DDS Discovery Server, unicast
  shared-netns  every service in fleet_sim's network namespace (`network_mode: service:`):
                containers, cgroups and UDPv4 as in default, but loopback instead of the bridge
  swarm         deploy/stack.yaml on a single-node swarm (deploy/swarm.sh up / run / down):
                overlay network, discovery by name, DDS Security; the swarm is left after the
                last round if this script made it

  bench/compose_step.py [--rounds 3] [--eval-episodes 10] [--variants default,nohealth,...]
  bench/compose_step.py --aged 15      # one stack kept up for 15 runs: step and memory per run

Needs the image (deploy/build-image.sh) and docker-compose; run on a quiet machine.
"""
import argparse
import copy
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMPOSE = [os.path.join(ROOT, "deploy", "compose.sh")]
CTL = os.path.join(ROOT, "build", "release", "bin", "couavctl")
# The stack's keystore (deploy/compose.sh makes it): the host's calls use its ctl identity.
KEYSTORE = os.environ.get("COUAV_KEYSTORE", os.path.join(ROOT, "keystore"))
KEYS = ("step_us_p50", "step_us_p90", "observe_us_p50", "actions_us_p50", "steps")


def sh(args, env=None, check=True, capture=False):
    out = subprocess.run(args, cwd=ROOT, env=env, check=False, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    if check and out.returncode != 0:
        sys.exit(f"compose_step: {' '.join(args)} failed ({out.returncode}):\n"
                 f"{out.stdout[-3000:]}{out.stderr[-3000:]}")
    return out.stdout if capture else ""


def resolved(files, env):
    """The merged compose file of `files` as compose itself resolves it (variables filled in)."""
    text = sh(COMPOSE + sum((["-f", f] for f in files), []) + ["config"], env=env, capture=True)
    return yaml.safe_load(text)


def without_healthchecks(doc):
    doc = copy.deepcopy(doc)
    for name, svc in doc["services"].items():
        svc["healthcheck"] = {"disable": True}
        deps = svc.get("depends_on")
        if isinstance(deps, dict):
            for dep in deps.values():
                dep["condition"] = "service_started"
    # Without health conditions the runner would call before the servers listen: it polls
    # their lifecycle state first (the fleet itself waits for its stations).
    runner = doc["services"]["runner"]
    wait = ("for t in fleet_sim:50051 metrics_collector:50051; do"
            " until couavctl --target $$t state 2>/dev/null | grep -q ACTIVE; do sleep 0.2; done;"
            " done\n")
    runner["command"] = [wait + runner["command"][0]]
    return doc


def shared_netns(doc):
    """Every service joins fleet_sim's network namespace; each gets its own gRPC port."""
    doc = copy.deepcopy(doc)
    services = doc["services"]
    others = sorted(n for n in services if n != "fleet_sim")
    port = {"fleet_sim": 50051, **{n: 50061 + i for i, n in enumerate(others)}}
    for name, svc in services.items():
        cmd = svc.get("command")
        if isinstance(cmd, list):
            svc["command"] = [c.replace("0.0.0.0:50051", f"0.0.0.0:{port[name]}") for c in cmd]
        hc = svc.get("healthcheck", {})
        if isinstance(hc.get("test"), list):
            hc["test"] = [str(port[name]) if t == "50051" else t for t in hc["test"]]
        if name != "fleet_sim":
            svc.pop("networks", None)
            svc.pop("ports", None)
            svc["network_mode"] = "service:fleet_sim"
            svc.setdefault("depends_on", {}).setdefault("fleet_sim",
                                                        {"condition": "service_started"})
    runner = services["runner"]
    script = runner["command"]
    if isinstance(script, list):
        runner["command"] = [s.replace("fleet_sim:50051", "127.0.0.1:50051").replace(
            "metrics_collector:50051", f"127.0.0.1:{port['metrics_collector']}") for s in script]
    return doc


def variant_file(name, env, tmp):
    base = [os.path.join(ROOT, "compose.yaml")]
    if name == "default":
        doc = resolved(base, env)
    elif name == "nodds-security":
        doc = resolved(base, dict(env, COUAV_DDS_SECURITY_DIR=""))
    elif name == "nohealth":
        doc = without_healthchecks(resolved(base, env))
    elif name == "discovery":
        doc = resolved(base + [os.path.join(ROOT, "deploy", "compose.discovery.yaml")], env)
    elif name == "shared-netns":
        doc = shared_netns(resolved(base, env))
    else:
        sys.exit(f"compose_step: unknown variant {name!r}")
    path = os.path.join(tmp, f"{name}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def status_timing():
    text = sh([CTL, "--target", "127.0.0.1:50051", "--tls", KEYSTORE, "status"], capture=True)
    timing = {}
    for key in KEYS:
        m = re.search(rf"\b{key}\b\D*?([0-9.]+)", text)
        if m:
            timing[key] = float(m.group(1))
    if "step_us_p50" not in timing:
        sys.exit(f"compose_step: no step_us_p50 in the status:\n{text}")
    return timing


def services_of(path):
    """The stack's long-running services: every one but the runner, in the active profiles."""
    with open(path) as f:
        doc = yaml.safe_load(f)
    active = set(os.environ.get("COMPOSE_PROFILES", "distributed").split(","))
    return [n for n, s in doc["services"].items()
            if n != "runner" and (not s.get("profiles") or active & set(s["profiles"]))]


def one_run(path, env, project):
    cmd = COMPOSE + ["-p", project, "-f", path]
    sh(cmd + ["down", "-v", "--remove-orphans"], env=env, check=False)
    try:
        sh(cmd + ["up", "-d"] + services_of(path), env=env)
        sh(cmd + ["run", "--rm", "runner"], env=env)
        return status_timing()
    finally:
        sh(cmd + ["down", "-v", "--remove-orphans"], env=env, check=False)


def swarm_run(env, tmp):
    swarm = [os.path.join(ROOT, "deploy", "swarm.sh")]
    e = dict(env, COUAV_STACK="couavstep", COUAV_RESULTS_DIR=tmp)
    sh(swarm + ["down", "--volumes"], env=e, check=False)
    try:
        sh(swarm + ["up"], env=e)
        sh(swarm + ["run"], env=e)
        return status_timing()
    finally:
        sh(swarm + ["down", "--volumes"], env=e, check=False)


def swarm_state():
    return sh(["docker", "info", "--format", "{{.Swarm.LocalNodeState}}"], capture=True).strip()


def memory_by_container():
    text = sh(["docker", "stats", "--no-stream", "--format", "{{.Name}} {{.MemUsage}}"],
              capture=True)
    return {line.split()[0]: line.split()[1] for line in text.splitlines() if line.strip()}


def aged(args, env, tmp):
    path = variant_file("default", env, tmp)
    cmd = COMPOSE + ["-p", "couavstep", "-f", path]
    sh(cmd + ["down", "-v", "--remove-orphans"], env=env, check=False)
    sh(cmd + ["up", "-d"] + services_of(path), env=env)
    try:
        for k in range(args.aged):
            run_env = dict(env, COUAV_RUN_ID=f"aged-{k}")
            sh(cmd + ["run", "--rm", "runner"], env=run_env)
            t = status_timing()
            mem = memory_by_container()
            print(json.dumps({"run": k, **t, "memory": mem}), flush=True)
    finally:
        sh(cmd + ["down", "-v", "--remove-orphans"], env=env, check=False)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--variants", default="default,nohealth,discovery,shared-netns")
    ap.add_argument("--aged", type=int, default=0, help="runs on one stack kept up")
    args = ap.parse_args()
    env = dict(os.environ, COUAV_EPISODES="0", COUAV_EVAL_EPISODES=str(args.eval_episodes),
               COUAV_METHOD=os.environ.get("COUAV_METHOD", "couav-pro"),
               COUAV_SEED=os.environ.get("COUAV_SEED", "1"))
    with tempfile.TemporaryDirectory() as tmp:
        if args.aged:
            aged(args, env, tmp)
            return
        variants = args.variants.split(",")
        files = {v: variant_file(v, env, tmp) for v in variants if v != "swarm"}
        swarm_before = swarm_state()
        runs = {v: [] for v in variants}
        for r in range(args.rounds):
            for v in variants:
                t0 = time.time()
                t = swarm_run(env, tmp) if v == "swarm" else one_run(files[v], env, "couavstep")
                runs[v].append(t)
                print(json.dumps({"round": r, "variant": v, "wall_s": round(time.time() - t0, 1),
                                  **t}), flush=True)
        if swarm_before != "active" and swarm_state() == "active":
            sh(["docker", "swarm", "leave", "--force"], check=False)
    ref = statistics.median(t["step_us_p50"] for t in runs[variants[0]])
    print(f"\n| variant | step p50 (runs) | median | ratio to {variants[0]} | observe p50 |"
          " actions p50 |\n|---|---|---:|---:|---:|---:|")
    for v in variants:
        p50 = [t["step_us_p50"] for t in runs[v]]
        med = statistics.median(p50)
        obs = statistics.median(t.get("observe_us_p50", 0) for t in runs[v])
        act = statistics.median(t.get("actions_us_p50", 0) for t in runs[v])
        print(f"| {v} | {', '.join(f'{x:.0f}' for x in p50)} | {med:.0f} | {med / ref:.2f} |"
              f" {obs:.0f} | {act:.0f} |")


if __name__ == "__main__":
    main()
