#!/usr/bin/python3
"""One discrete-SAC update at batch 64, in PyTorch (Debian's python3-torch) and in couav's
libtorch code (bench/rl_bench --serve), pair by pair; prints both medians and the median of
the per-pair ratios with its spread. Target: the C++ update at most 0.7x the Python time (the
decision's bound is checked by rl_bench itself, docs/PERFORMANCE.md). Exit status 1 if the
target is missed, 3 if libtorch runs on the reference BLAS.

usage: bench/rl_vs_pytorch.py [path/to/rl_bench] [--pairs N] [--count UPDATES_PER_BATCH]
"""
import math
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as couav::rl::configure_torch(1) does
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402

# The network of the default configuration: 10 UAV features + 12 candidates x 16 features,
# two hidden layers of 256, 12 candidate slots + return. Table I: lr 1e-3, tau 0.005, gamma 0.99.
OBS, HIDDEN, ACTIONS, BATCH = 10 + 12 * 16, 256, 13, 64
LR, TAU, GAMMA, ALPHA0, ENTROPY_RATIO = 1e-3, 0.005, 0.99, 0.1, 0.5


def mlp():
    return nn.Sequential(nn.Linear(OBS, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, HIDDEN), nn.ReLU(),
                         nn.Linear(HIDDEN, ACTIONS))


def masked_log_softmax(logits, mask):
    return torch.log_softmax(logits.masked_fill(~mask, -math.inf), -1).masked_fill(~mask, 0.0)


class Sac:
    """Discrete SAC written the way Christodoulou's reference implementation (p-christ,
    Deep-Reinforcement-Learning-Algorithms-with-PyTorch, SAC_Discrete.py) writes it: two critic
    networks and two targets, every loss computed first (the actor loss re-evaluates the
    critics under no_grad), then the three optimiser steps and the soft updates. couav's
    update computes the same losses from the same networks (bench/rl_bench BM_SacUpdate)."""

    def __init__(self):
        torch.manual_seed(1)
        self.actor, self.q1, self.q2 = mlp(), mlp(), mlp()
        self.q1_t, self.q2_t = mlp(), mlp()
        self.q1_t.load_state_dict(self.q1.state_dict())
        self.q2_t.load_state_dict(self.q2.state_dict())
        for p in list(self.q1_t.parameters()) + list(self.q2_t.parameters()):
            p.requires_grad_(False)
        self.log_alpha = torch.full((1,), math.log(ALPHA0), requires_grad=True)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=LR)
        self.critic_opt = torch.optim.Adam(list(self.q1.parameters()) + list(self.q2.parameters()), lr=LR)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=LR)

    def update(self, obs, mask, action, reward, next_obs, next_mask, done):
        alpha = self.log_alpha.exp().item()
        with torch.no_grad():
            next_logp = masked_log_softmax(self.actor(next_obs), next_mask)
            next_p = next_logp.exp().masked_fill(~next_mask, 0.0)
            min_q = torch.min(self.q1_t(next_obs), self.q2_t(next_obs))
            target = reward + GAMMA * (1 - done) * (next_p * (min_q - alpha * next_logp)).sum(-1)
        q1 = self.q1(obs).gather(1, action).squeeze(1)
        q2 = self.q2(obs).gather(1, action).squeeze(1)
        q_loss = (q1 - target).pow(2).mean() + (q2 - target).pow(2).mean()
        logp = masked_log_softmax(self.actor(obs), mask)
        p = logp.exp().masked_fill(~mask, 0.0)
        with torch.no_grad():
            q1_all, q2_all = self.q1(obs), self.q2(obs)
        pi_loss = (p * (alpha * logp - torch.min(q1_all, q2_all))).sum(-1).mean()
        target_entropy = ENTROPY_RATIO * mask.sum(1).float().log()
        a_loss = (-self.log_alpha * ((p * logp).sum(-1).detach() + target_entropy)).mean()
        for opt in (self.critic_opt, self.actor_opt, self.alpha_opt):
            opt.zero_grad()
        q_loss.backward()
        pi_loss.backward()
        a_loss.backward()
        for opt in (self.critic_opt, self.actor_opt, self.alpha_opt):
            opt.step()
        with torch.no_grad():
            for t, s in ((self.q1_t, self.q1), (self.q2_t, self.q2)):
                for tp, sp in zip(t.parameters(), s.parameters()):
                    tp.mul_(1 - TAU).add_(sp, alpha=TAU)
        return q_loss.item()


class PythonSide:
    def __init__(self):
        torch.set_num_threads(1)
        g = torch.Generator().manual_seed(0)
        self.obs, self.next_obs = torch.rand(BATCH, OBS, generator=g), torch.rand(BATCH, OBS, generator=g)
        self.mask = torch.ones(BATCH, ACTIONS, dtype=torch.bool)
        self.action = torch.randint(0, ACTIONS, (BATCH, 1), generator=g)
        self.reward, self.done = torch.rand(BATCH, generator=g), torch.zeros(BATCH)
        self.sac = Sac()
        for _ in range(40):  # steady state first, as rl_bench --serve warms its side up
            self.update()

    def update(self):
        return self.sac.update(self.obs, self.mask, self.action, self.reward, self.next_obs,
                               self.mask, self.done)

    def seconds(self, count):
        start = time.perf_counter()
        for _ in range(count):
            self.update()
        return time.perf_counter() - start


class CppSide:
    """rl_bench --serve: a live process that runs N iterations of a named kernel on request,
    so that each of its batches sits right next to a PyTorch batch in time."""

    def __init__(self, binary):
        self.proc = subprocess.Popen([binary, "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.seconds("SacUpdate", 1)  # fails here if the binary refused to start

    def seconds(self, kernel, count):
        self.proc.stdin.write(f"{kernel} {count}\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            err = self.proc.stderr.read()
            sys.stderr.write(err)
            sys.exit(3 if self.proc.wait() == 3 else 1)
        if line.startswith("ERROR"):
            sys.exit(f"rl_bench: {line.strip()}")
        return float(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def quantile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def main():
    binary = "build/release/bench/rl_bench"
    pairs, count = 1001, 2
    args = sys.argv[1:]
    while args:
        arg = args.pop(0)
        if arg in ("--pairs", "--repetitions"):
            pairs = int(args.pop(0))
        elif arg == "--count":
            count = int(args.pop(0))
        else:
            binary = arg
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()} -> 1, "
          f"BLAS: {'OpenBLAS' if 'openblas' in torch.__config__.show().lower() else 'see torch.__config__'}")
    # Pair by pair: a batch of `count` PyTorch updates next to a batch of `count` couav updates
    # (which goes first alternates), so that the load on this shared machine affects both
    # halves of a pair alike; the figure is the median of the per-pair ratios.
    python, cpp = PythonSide(), CppSide(binary)
    ratios, py, cc = [], [], []
    for p in range(pairs):
        if p % 2 == 0:
            t_py, t_cc = python.seconds(count), cpp.seconds("SacUpdate", count)
        else:
            t_cc, t_py = cpp.seconds("SacUpdate", count), python.seconds(count)
        py.append(t_py / count * 1e6)
        cc.append(t_cc / count * 1e6)
        ratios.append(t_cc / t_py)
    cpp.close()
    ratio = statistics.median(ratios)
    q1, q3 = quantile(ratios, 0.25), quantile(ratios, 0.75)
    print(f"SAC update, batch {BATCH}: PyTorch {statistics.median(py):.0f} us, couav "
          f"{statistics.median(cc):.0f} us (medians over {pairs} pairs of {count} updates); "
          f"median ratio {ratio:.3f} (IQR {q1:.3f}-{q3:.3f}, spread {100 * (q3 - q1) / ratio:.1f} %; "
          f"target <= 0.70)")
    ok = ratio <= 0.70
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
