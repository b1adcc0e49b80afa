"""Analytic gradient (eq. 15) against central differences on steps of the shipped scenes.

    python3 -m scripts.gradient_agreement [--steps 20] [--params n7] [--h 1e-5]

Runs the deterministic episodes of the scenes (`--scenes`, optimised mode as `lola run
--deterministic`), takes every planned step, and for each computes the analytic gradient of
the predicted cost as the loop builds it (`StepOptimizer.problem` with `--gradient
analytic`) and central differences (H(p + h e_j) - H(p - h e_j)) / 2h of the same cost at
the planner's set p. It prints, per step, the ratio |g_analytic - g_cd| / |g_cd|, the pair
groups active in the step (env: swing leg against an obstacle, body: upper body against an
obstacle, self) and whether the active pair set of some perturbed rollout differs from the
nominal one (a switch: the cost is then not differentiable at that resolution, or the pair
chatters). First paper_simulation's stepping-over step (the one `lola bench` times), then
the steps of the episodes: steps with all three groups active first, then those with more
active pair evaluations, up to `--steps`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

#: The deterministic CI courses whose episodes give the steps (with obstacles).
SCENES = ("paper_simulation", "walled_in_goal", "slalom", "paper_experiment", "bar_step_over")
#: The agreement asked for: |g_analytic - g_cd| / |g_cd| below this.
AGREEMENT_RTOL = 0.05


@dataclass
class Agreement:
    """One step's comparison.

    Attributes:
        scene, step: Where the step comes from.
        ratio: |g_analytic - g_cd| / |g_cd|.
        groups: Pair evaluations per group over the nominal rollout {"env", "body", "self"}.
        switches: Parameters j whose perturbed rollouts (p +- h e_j) change the pair set.
        grad, grad_cd: The two gradients (m,).
    """

    scene: str
    step: int
    ratio: float
    groups: dict
    switches: list
    grad: np.ndarray
    grad_cd: np.ndarray


def value_pass(sens, q0, pattern):
    """The sensitivity pass with no parameter columns: the prediction's cost and, per step,
    its active pair set."""
    from optimizer.prediction import time_grid_size
    from optimizer.sensitivity import ReferenceSensitivity

    n = time_grid_size(pattern, sens.predictor.config.dt_s)
    empty = ReferenceSensitivity(np.zeros((n, 9, 0)), np.zeros((n, 18, 0)))
    return sens.run(q0, pattern, empty)


def pair_groups(law, active_pairs) -> dict:
    """Pair evaluations per group over a rollout's active pair sets."""
    out = {"env": 0, "body": 0, "self": 0}
    for pairs in active_pairs:
        for p in pairs:
            key = "self" if law.is_self_pair[p] else "body" if law.is_body_pair[p] else "env"
            out[key] += 1
    return out


def agreement(scene, detail, parameterization: str = "n7", h: float = 1e-5) -> Agreement:
    """Analytic against central differences on the episode's step `detail`."""
    from optimizer.sensitivity import cost_gradient
    from scripts.bench import step_problem

    prob, law = step_problem(scene, detail, parameterization, "analytic")
    grad = prob.gradient
    res = cost_gradient(grad.sensitivity, grad.q0, grad.pattern_of, grad.apply, prob.p0)
    g_cd = np.empty(prob.p0.size)
    switches = []
    for j in range(prob.p0.size):
        e = np.zeros(prob.p0.size)
        e[j] = h
        plus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(prob.p0 + e))
        minus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(prob.p0 - e))
        g_cd[j] = (plus.cost - minus.cost) / (2.0 * h)
        if not (plus.active_pairs == res.active_pairs == minus.active_pairs):
            switches.append(j)
    ratio = float(np.linalg.norm(res.grad - g_cd) / np.linalg.norm(g_cd))
    groups = pair_groups(law, res.active_pairs)
    return Agreement(scene.name, detail.index, ratio, groups, switches, res.grad, g_cd)


def episode_steps(scene_name: str, log=print):
    """The scene and the planned steps of its deterministic optimised episode."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(scene_name))
    log(f"running {scene.name} (optimised, deterministic) ...")
    options = EpisodeOptions(
        out_dir=f"outputs/gradient_agreement/{scene.name}",
        progress=False,
        record=False,
        optimizer=StepOptimizerConfig(deterministic=True),
    )
    result = run_episode(scene, options)
    return scene, [d for d in result.step_details if d.plan is not None and not d.plan.is_stop]


def _order(rows: list[Agreement]) -> list[Agreement]:
    """All three groups active first, then by the number of active pair evaluations."""
    return sorted(rows, key=lambda r: (-sum(v > 0 for v in r.groups.values()),
                                       -sum(r.groups.values())))  # fmt: skip


def print_row(r: Agreement, log=print) -> None:
    g = r.groups
    verdict = "ok" if r.ratio < AGREEMENT_RTOL else "DISAGREES"
    log(f"{r.scene:18s} step {r.step:3d}  ratio {r.ratio:8.2e}  env {g['env']:4d} body "
        f"{g['body']:4d} self {g['self']:4d}  switches {r.switches}  {verdict}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20, help="steps of the episodes (default 20)")
    ap.add_argument("--params", choices=["n3", "n7"], default="n7", help="parameter set")
    ap.add_argument("--h", type=float, default=1e-5, help="central-difference step")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help="the episodes' scenes")
    args = ap.parse_args(argv)
    from scripts.bench import stepping_over_step

    rows: list[Agreement] = []
    for name in args.scenes:
        scene, steps = episode_steps(name)
        if name == "paper_simulation":
            over = stepping_over_step(steps)
            print("paper_simulation's stepping-over step:")
            print_row(agreement(scene, over, args.params, args.h))
        rows += [agreement(scene, d, args.params, args.h) for d in steps]
    active = [r for r in _order(rows) if sum(r.groups.values())][: args.steps]
    print(f"{len(active)} steps with active pairs ({args.params}, h = {args.h}):")
    for r in active:
        print_row(r)
    bad = [r for r in active if r.ratio >= AGREEMENT_RTOL]
    covered = {k for r in active for k, v in r.groups.items() if v}
    print(f"{len(active) - len(bad)}/{len(active)} within {AGREEMENT_RTOL:.0%}; groups active "
          f"over the steps: {sorted(covered)}")  # fmt: skip
    return 0 if not bad else 1


if __name__ == "__main__":
    raise SystemExit(main())
