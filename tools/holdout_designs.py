#!/usr/bin/env python3
"""Writes the hold-out EGO designs used to check ego_bench beyond the 20 shared ones.

40 seeds per problem, same design sizes as the shared set (Branin and Goldstein-Price 5,
Hartmann-3 7, Hartmann-6 13), unit-cube rows, PROBLEM_seedNN.csv. Each design is the best of
50 random Latin hypercubes by minimum pairwise distance (maximin). Python's seeded Mersenne
Twister makes the files reproducible.

    python3 tools/holdout_designs.py /tmp/holdout
    cargo run --release --no-default-features --example ego_bench -- --problem hartmann6 --designs /tmp/holdout
"""
import os
import random
import sys


def lhs(n, d, rng):
    cols = []
    for _ in range(d):
        perm = list(range(n))
        rng.shuffle(perm)
        cols.append([(perm[i] + rng.random()) / n for i in range(n)])
    return [[cols[k][i] for k in range(d)] for i in range(n)]


def min_dist2(x):
    return min(
        sum((a - b) ** 2 for a, b in zip(x[i], x[j]))
        for i in range(len(x))
        for j in range(i)
    )


def main(out):
    os.makedirs(out, exist_ok=True)
    for problem, n, d in [("branin", 5, 2), ("goldstein_price", 5, 2), ("hartmann3", 7, 3), ("hartmann6", 13, 6)]:
        for seed in range(40):
            rng = random.Random(1000 + seed * 7 + d)
            best = max((lhs(n, d, rng) for _ in range(50)), key=min_dist2)
            with open(os.path.join(out, f"{problem}_seed{seed:02d}.csv"), "w") as f:
                for row in best:
                    f.write(",".join(f"{v:.17f}" for v in row) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "holdout-designs")
