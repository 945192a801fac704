"""Train PPO (stable-baselines3, CPU) on the example's reach task and log its learning curve.

Every ``--eval-every`` timesteps (and before the first update) the deterministic policy
plays the 20 fixed tasks of :data:`reach_task.CURVE_SEEDS`; each evaluation is a row of
``curve.csv`` (timesteps, wall time, mean return, success rate, median final error, and the
mean return and success of the last 100 training episodes). ``baselines.csv`` holds the
random policy and the geometric PID controller on the same 20 tasks. The model is saved as
``model.zip``. Usage::

    python examples/rl/train_ppo.py [--timesteps 100000] [--out examples/rl/run]
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reach_task

CURVE_FIELDS = (
    "timesteps",
    "wall_s",
    "eval_mean_return",
    "eval_success_rate",
    "eval_median_final_error_m",
    "train_mean_return",
    "train_success_rate",
    "train_episodes",
    "load_1min",
)
BASELINE_FIELDS = ("policy", *reach_task.Summary.__dataclass_fields__)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--n-envs", type=int, default=1, help="environments stepped per update")
    parser.add_argument("--subproc", action="store_true", help="one process per environment")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-steps", type=int, default=1024, help="PPO rollout per environment")
    parser.add_argument("--batch-size", type=int, default=128)
    parser.add_argument("--gamma", type=float, default=0.98)
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument(
        "--log-std-init",
        type=float,
        default=-0.5,
        help="initial log std of the Gaussian policy (of actions in [-1, 1])",
    )
    parser.add_argument("--curve-episodes", type=int, default=len(reach_task.CURVE_SEEDS))
    parser.add_argument("--out", type=Path, default=Path("examples/rl/run"))
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out (its model.zip and curve.csv) up to --timesteps",
    )
    args = parser.parse_args(argv)
    if args.timesteps <= 0 or args.eval_every <= 0 or args.n_envs <= 0:
        parser.error("--timesteps, --eval-every and --n-envs must be positive")
    if not 1 <= args.curve_episodes <= len(reach_task.CURVE_SEEDS):
        parser.error(f"--curve-episodes must be in 1..{len(reach_task.CURVE_SEEDS)}")
    if args.resume and not all((args.out / n).is_file() for n in ("model.zip", "curve.csv")):
        parser.error(f"--resume: no model.zip and curve.csv in {args.out}")
    return args


def write_rows(path: Path, fields: tuple[str, ...], rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Train, writing ``curve.csv``, ``baselines.csv`` and ``model.zip`` under ``args.out``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = reach_task.CURVE_SEEDS[: args.curve_episodes]
    eval_env = reach_task.make_env()

    if not args.resume:
        baselines = []
        for name, policy in (
            ("random", reach_task.random_policy(eval_env, args.seed)),
            ("level", reach_task.level_policy()),
            ("pid", reach_task.pid_policy(eval_env)),
        ):
            summary = reach_task.summarise(reach_task.run_episodes(eval_env, policy, seeds))
            baselines.append({"policy": name, **summary.row()})
            print(f"{name}: {summary}", flush=True)
        write_rows(args.out / "baselines.csv", BASELINE_FIELDS, baselines)

    rows: list[dict[str, Any]] = []
    wall_before = 0.0
    if args.resume:
        rows = [dict(r) for r in csv.DictReader((args.out / "curve.csv").open(newline=""))]
        wall_before = float(rows[-1]["wall_s"])
    vec_env = make_vec_env(
        lambda: reach_task.make_learning_view(reach_task.make_env()),
        n_envs=args.n_envs,
        # a resumed run draws other training tasks than the first session did
        seed=args.seed + len(rows) * 1000 if args.resume else args.seed,
        vec_env_cls=SubprocVecEnv if args.subproc else DummyVecEnv,
    )
    if args.resume:
        model = PPO.load(args.out / "model.zip", env=vec_env, device="cpu")
    else:
        model = PPO(
            "MlpPolicy",
            vec_env,
            device="cpu",
            seed=args.seed,
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            gamma=args.gamma,
            learning_rate=args.learning_rate,
            policy_kwargs={"log_std_init": args.log_std_init, "net_arch": [64, 64]},
            verbose=0,
        )
    started = time.perf_counter() - wall_before

    def evaluate(timesteps: int, infos: list[dict[str, Any]]) -> None:
        results = reach_task.run_episodes(eval_env, reach_task.model_policy(model, eval_env), seeds)
        summary = reach_task.summarise(results)
        recent = infos[-100:]
        row = {
            "timesteps": timesteps,
            "wall_s": round(time.perf_counter() - started, 1),
            "eval_mean_return": round(summary.mean_return, 4),
            "eval_success_rate": summary.success_rate,
            "eval_median_final_error_m": round(summary.median_final_error_m, 4),
            "train_mean_return": round(sum(i["r"] for i in recent) / len(recent), 4)
            if recent
            else "",
            "train_success_rate": round(sum(i["success"] for i in recent) / len(recent), 4)
            if recent
            else "",
            "train_episodes": len(infos),
            "load_1min": round(os.getloadavg()[0], 2),
        }
        rows.append(row)
        write_rows(args.out / "curve.csv", CURVE_FIELDS, rows)
        print(
            f"{timesteps:>8} steps {row['wall_s']:>7.1f} s  return {row['eval_mean_return']:7.3f}"
            f"  success {summary.success_rate:.2f}  error {summary.median_final_error_m:.3f} m",
            flush=True,
        )

    class Curve(BaseCallback):  # type: ignore[misc]
        """Evaluates every ``eval_every`` timesteps; keeps every training episode's end."""

        def __init__(self) -> None:
            super().__init__()
            self.next_eval = model.num_timesteps + args.eval_every
            self.episodes: list[dict[str, Any]] = []

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
                if done and "episode" in info:
                    self.episodes.append(
                        {"r": info["episode"]["r"], "success": bool(info.get("is_success"))}
                    )
            if self.num_timesteps >= self.next_eval:
                evaluate(self.num_timesteps, self.episodes)
                self.next_eval += args.eval_every
            return True

    if not args.resume:
        evaluate(0, [])
    callback = Curve()
    remaining = args.timesteps - model.num_timesteps
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callback, reset_num_timesteps=False)
    if int(rows[-1]["timesteps"]) != model.num_timesteps:
        evaluate(model.num_timesteps, callback.episodes)
    wall = time.perf_counter() - started
    model.save(args.out / "model.zip")
    vec_env.close()
    eval_env.close()
    info = {
        "timesteps": model.num_timesteps,
        "wall_s": round(wall, 1),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
    }
    print(f"trained {info['timesteps']} steps in {wall:.0f} s; load {info['load_average']}")
    return info


def main(argv: list[str] | None = None) -> int:
    reach_task.require_learn()
    train(parse_args(argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
