"""Speed of the learning environments on the surface backend.

Prints environment steps per second (one step = one 0.1 s control period) of
:class:`~mantagrid.rl.ReachEnv` on 1x1 and 2x2 (random tilt actions, episodes reset as they
end), of :func:`~mantagrid.rl.make_vector_env` with 1 and 2 worker processes (steps of all
environments together), and of :class:`~mantagrid.rl.modules_env.ModulesEnv` on 2x2 with two
objects. Usage::

    python benchmarks/rl_speed.py [--steps 500]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from mantagrid.rl import ReachEnv, make_vector_env
from mantagrid.rl.modules_env import ModulesEnv


def single(grid: str, steps: int) -> float:
    env = ReachEnv(grid=grid, action="tilt")
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def vector(n: int, steps: int) -> float:
    env = make_vector_env(n, grid="1x1", action="tilt")
    env.reset(seed=0)
    env.action_space.seed(0)
    rounds = max(1, steps // n)
    start = time.perf_counter()
    for _ in range(rounds):
        env.step(env.action_space.sample())  # autoreset inside the workers
    elapsed = time.perf_counter() - start
    env.close()
    return rounds * n / elapsed


def modules(steps: int) -> float:
    env = ModulesEnv(grid="2x2", objects=2, action="tilt")
    env.reset(seed=0)
    done = 0
    start = time.perf_counter()
    while done < steps:
        if not env.agents:
            env.reset()
        env.step({a: env.action_space(a).sample() * 0.3 for a in env.agents})
        done += 1
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    args = parser.parse_args()
    np.set_printoptions(precision=1)
    print(f"{'environment':<36} {'steps/s':>8}")
    for grid in ("1x1", "2x2"):
        print(f"{'ReachEnv ' + grid:<36} {single(grid, args.steps):8.0f}")
    for n in (1, 2):
        label = f"make_vector_env({n}) 1x1, all envs"
        print(f"{label:<36} {vector(n, args.steps):8.0f}")
    print(f"{'ModulesEnv 2x2, 2 objects':<36} {modules(args.steps):8.0f}")


if __name__ == "__main__":
    main()
