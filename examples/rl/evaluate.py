"""Evaluate the trained policy beside a random policy, the level surface and the PID.

All policies play the same ``--episodes`` tasks (seeds ``reach_task.EVAL_SEED0`` onwards,
apart from the learning curve's) of the raw environment. Prints a Markdown table (success
rate, median final error, median time to target among the successes, mean return, lost)
and writes every episode to ``--csv``. Usage::

    python examples/rl/evaluate.py [--model examples/rl/ppo_reach_tilt.zip] [--episodes 50]
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reach_task

DEFAULT_MODEL = Path(__file__).resolve().parent / "ppo_reach_tilt.zip"
POLICIES = ("ppo", "ppo_sampled", "pid", "random", "level")
"""``ppo``: the trained policy's mean action; ``ppo_sampled``: actions drawn from its
Gaussian, as during training (torch seeded with ``--seed0``)."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed0", type=int, default=reach_task.EVAL_SEED0)
    parser.add_argument(
        "--policies", default=",".join(POLICIES), help=f"comma-separated: {', '.join(POLICIES)}"
    )
    parser.add_argument("--csv", type=Path, default=None, help="write every episode here")
    args = parser.parse_args(argv)
    if args.episodes <= 0:
        parser.error("--episodes must be positive")
    args.policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    unknown = sorted(set(args.policies) - set(POLICIES))
    if unknown:
        parser.error(f"unknown policies {', '.join(unknown)}; choose from {', '.join(POLICIES)}")
    if {"ppo", "ppo_sampled"} & set(args.policies) and not args.model.is_file():
        parser.error(f"no model at {args.model}: train one with examples/rl/train_ppo.py")
    return args


def policy_for(name: str, env: Any, args: argparse.Namespace) -> reach_task.Policy:
    if name in ("ppo", "ppo_sampled"):
        import torch
        from stable_baselines3 import PPO

        torch.manual_seed(args.seed0)
        model = PPO.load(args.model, device="cpu")
        return reach_task.model_policy(model, env, deterministic=name == "ppo")
    if name == "pid":
        return reach_task.pid_policy(env)
    if name == "random":
        return reach_task.random_policy(env, args.seed0)
    return reach_task.level_policy()


def table(summaries: dict[str, reach_task.Summary]) -> str:
    lines = [
        "| policy | episodes | success | median final error (m) | median time to target (s) "
        "| mean return | lost |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in summaries.items():
        error = reach_task.fmt(s.median_final_error_m)
        time_s = reach_task.fmt(s.median_time_to_target_s, 1)
        lines.append(
            f"| {name} | {s.episodes} | {s.success_rate:.0%} | {error} | {time_s}"
            f" | {s.mean_return:.2f} | {s.lost} |"
        )
    return "\n".join(lines)


def evaluate(args: argparse.Namespace) -> dict[str, reach_task.Summary]:
    import torch

    torch.set_num_threads(1)
    env = reach_task.make_env()
    seeds = range(args.seed0, args.seed0 + args.episodes)
    summaries: dict[str, reach_task.Summary] = {}
    rows: list[dict[str, Any]] = []
    started = time.perf_counter()
    for name in args.policies:
        results = reach_task.run_episodes(env, policy_for(name, env, args), seeds)
        summaries[name] = reach_task.summarise(results)
        rows += [{"policy": name, **asdict(r)} for r in results]
    env.close()
    if args.csv is not None:
        with args.csv.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    print(table(summaries))
    print(f"\n{args.episodes} tasks per policy, {time.perf_counter() - started:.0f} s")
    return summaries


def main(argv: list[str] | None = None) -> int:
    reach_task.require_learn()
    evaluate(parse_args(argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
