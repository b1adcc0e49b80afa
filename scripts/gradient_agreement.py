"""Analytic gradient (eq. 15) against central differences on steps of the shipped scenes.

    python3 -m scripts.gradient_agreement [--steps 20] [--params n7] [--h 1e-5]

Runs the deterministic episodes of the scenes (`--scenes`, optimised as `lola run
--deterministic` and heuristic as with `--no-optimize`: other swings, other steps), takes
every planned step, and for each computes the analytic gradient of
the predicted cost as the loop builds it (`StepOptimizer.problem` with `--gradient
analytic`) and central differences (H(p + h e_j) - H(p - h e_j)) / 2h of the same cost at
the planner's set p. It prints, per step, the ratio |g_analytic - g_cd| / |g_cd|, the pair
groups active in the step (env: swing leg against an obstacle, body: upper body against an
obstacle, self) and whether the active pair set of some perturbed rollout differs from the
nominal one (a switch: such a parameter is differenced again with a ten times smaller step,
down to 1e-7; a switch that remains is printed). First paper_simulation's stepping-over
step (the one `lola bench` times), then the steps of the episodes: those with all three
groups active first, then those with more active pair evaluations, up to `--steps`.

Measured (n7, h = 1e-5): the stepping-over step 8e-7; the 20 steps 1e-7 .. 1.9e-3, the
largest on slalom's step 7 where the arms pass the poles (upper-body pairs against
cylinders, whose witness points are held on their bodies); two steps (paper_experiment 5,
bar_step_over 2) needed h = 1e-6 for a parameter whose +-1e-5 rollouts let a foot's pair
enter the activation distance (2.6 and 18 % with 1e-5, 1e-5 and 2e-6 with 1e-6).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The deterministic courses with obstacles whose episodes give the steps (CI courses, clutter).
SCENES = (
    "paper_simulation",
    "paper_experiment",
    "slalom",
    "bar_step_over",
    "clutter",
    "moving_obstacle",
    "walled_in_goal",
)
#: The agreement asked for: |g_analytic - g_cd| / |g_cd| below this.
AGREEMENT_RTOL = 0.05


@dataclass
class Agreement:
    """One step's comparison.

    Attributes:
        scene, step: Where the step comes from.
        ratio: |g_analytic - g_cd| / |g_cd| over the analytic components (on a step-over
            the base set's; the pitch and toe-off are forward differences).
        groups: Pair evaluations per group over the nominal rollout {"env", "body", "self"}.
        switches: Parameters j whose perturbed rollouts (p +- h e_j) change the pair set
            even at the smallest step.
        grad, grad_cd: The two gradients (m,).
        h: The difference step of each parameter (m,): smaller where the pair set switched.
    """

    scene: str
    step: int
    ratio: float
    groups: dict
    switches: list
    grad: np.ndarray
    grad_cd: np.ndarray
    h: list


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


def agreement(
    scene, detail, parameterization: str = "n7", h: float = 1e-5, h_min: float = 1e-7
) -> Agreement:
    """Analytic against central differences on the episode's step `detail`.

    A parameter whose perturbed rollouts (p +- h e_j) change the active pair set (or the set
    of joints the law clamps at their limits) is differenced again with h / 10, down to
    h_min: a pair that enters the activation distance between them makes the difference a
    secant over the kink of the potential's second derivative, a joint that reaches its
    bound one over the clamp's kink; while the sets stay the same, the cost is smooth
    there. On a step-over the gradient is the loop's mixed one: eq. (15) for the base set,
    forward differences for the swing pitch and the toe-off.
    """
    from scripts.bench import step_problem

    prob, law = step_problem(scene, detail, parameterization, "analytic")
    grad = prob.gradient  # as the loop builds it (mixed on a step-over: pitch, toe-off by FD)
    est = grad(prob.p0, prob.predict(prob.p0).cost, prob.lo, prob.hi)
    res = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(prob.p0))

    def sets(r):
        """What the cost is smooth within: the active pairs and the clamped joints."""
        return r.active_pairs, r.prediction.clamped_steps

    g_cd = np.empty(prob.p0.size)
    switches, steps = [], []
    for j in range(prob.p0.size):
        h_j = h
        while True:
            e = np.zeros(prob.p0.size)
            e[j] = h_j
            # one-sided at a bound (a pitch or toe-off of zero): the set must stay valid
            lo_j = prob.p0 - e if prob.p0[j] - h_j >= prob.lo[j] else prob.p0
            hi_j = prob.p0 + e if prob.p0[j] + h_j <= prob.hi[j] else prob.p0
            plus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(hi_j))
            minus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(lo_j))
            g_cd[j] = (plus.cost - minus.cost) / (hi_j[j] - lo_j[j])
            same = sets(plus) == sets(res) == sets(minus)
            if same or h_j / 10.0 < h_min * (1.0 - 1e-9):
                break
            h_j /= 10.0
        steps.append(h_j)
        if not same:
            switches.append(j)
    # the analytic components only: on a step-over the pitch and the toe-off are forward
    # differences (MixedGradient), which a kink within their step can bias; those are not
    # what this checks
    k = getattr(grad, "n_analytic", prob.p0.size)
    # nor the vertical offsets that a step-over's toe floor holds up at p0 or just below it
    # (`FootPitchExtension.toe_floor`): the cost is flat below the floor, which eq. (15), a
    # derivative of the unprojected pattern, does not see
    judged = np.ones(k, dtype=bool)
    toe_floor = getattr(prob.parameterization, "toe_floor", None)  # FootPitchExtension
    if toe_floor is not None:
        step0 = detail.plan.params[0]
        for j in range(k):  # held when p0 - h e_j is lifted back (the floor at or above it)
            p = prob.p0.copy()
            p[j] -= h
            judged[j] = np.isclose(toe_floor(p, step0)[j], p[j], rtol=0.0, atol=1e-12)
    diff, ref = (est.grad[:k] - g_cd[:k])[judged], g_cd[:k][judged]
    ratio = float(np.linalg.norm(diff) / np.linalg.norm(ref))
    groups = pair_groups(law, res.active_pairs)
    return Agreement(scene.name, detail.index, ratio, groups, switches, est.grad, g_cd, steps)


def convergence(scene, detail, parameterization: str, hs, log=print) -> None:
    """Central differences of each parameter at the steps `hs` against the analytic gradient,
    with the pairs that enter or leave the active set between p - h e_j and p + h e_j (where
    in the rollout, and the distance there): a disagreement that does not shrink with h is
    a kink of the cost, not a differencing error."""
    from optimizer.sensitivity import cost_gradient
    from scripts.bench import step_problem

    prob, law = step_problem(scene, detail, parameterization, "analytic")
    grad = prob.gradient
    res = cost_gradient(grad.sensitivity, grad.q0, grad.pattern_of, grad.apply, prob.p0)
    log(f"{scene.name} step {detail.index}: analytic {np.array2string(res.grad, precision=5)}")
    for h in hs:
        g_cd = np.empty(prob.p0.size)
        notes = []
        for j in range(prob.p0.size):
            e = np.zeros(prob.p0.size)
            e[j] = h
            plus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(prob.p0 + e))
            minus = value_pass(grad.sensitivity, grad.q0, grad.pattern_of(prob.p0 - e))
            g_cd[j] = (plus.cost - minus.cost) / (2.0 * h)
            for i, (a, b) in enumerate(zip(plus.active_pairs, minus.active_pairs, strict=True)):
                if a != b:
                    changed = sorted(set(a) ^ set(b))
                    names = [law.collision.pair_names[k] for k in changed]
                    notes.append(f"p{j} step {i}: {names}")
                    break
        ratio = float(np.linalg.norm(res.grad - g_cd) / np.linalg.norm(g_cd))
        log(f"  h {h:7.0e}: ratio {ratio:8.2e}  cd {np.array2string(g_cd, precision=5)}")
        for note in notes:
            log(f"    first switch {note}")


def episode_steps(scene_name: str, log=print, optimize: bool = True, out_dir: Path | None = None):
    """The scene and the planned steps of its deterministic episode (optimised or heuristic),
    whose summary goes to out_dir (default outputs/gradient_agreement/<scene>)."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(scene_name))
    log(f"running {scene.name} ({'optimised' if optimize else 'heuristic'}, deterministic) ...")
    options = EpisodeOptions(
        out_dir=out_dir or Path("outputs") / "gradient_agreement" / scene.name,
        progress=False,
        record=False,
        optimizer=StepOptimizerConfig(optimize=optimize, deterministic=True),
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
    log(f"{r.scene:26s} step {r.step:3d}  ratio {r.ratio:8.2e}  env {g['env']:4d} body "
        f"{g['body']:4d} self {g['self']:4d}  h_min {min(r.h):.0e}  switches {r.switches}  "
        f"{verdict}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20, help="steps of the episodes (default 20)")
    ap.add_argument("--params", choices=["n3", "n7"], default="n7", help="parameter set")
    ap.add_argument("--h", type=float, default=1e-5, help="central-difference step")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help="the episodes' scenes")
    ap.add_argument("--diagnose", metavar="SCENE:STEP", help="central differences of one "
                    "step at h = 1e-4 .. 1e-8 and the pairs switching between them")  # fmt: skip
    args = ap.parse_args(argv)
    from scripts.bench import stepping_over_step

    if args.diagnose:
        name, _, step = args.diagnose.partition(":")
        if not step.isdigit():
            ap.error(f"--diagnose takes SCENE:STEP (a step index), got {args.diagnose!r}")
        scene, steps = episode_steps(name)
        detail = next((d for d in steps if d.index == int(step)), None)
        if detail is None:
            ap.error(f"{name} has no step {step}; steps: {[d.index for d in steps]}")
        convergence(scene, detail, args.params, (1e-4, 1e-5, 1e-6, 1e-7, 1e-8))
        return 0

    rows: list[Agreement] = []
    for name, optimize in [(n, o) for o in (True, False) for n in args.scenes]:
        scene, steps = episode_steps(name, optimize=optimize)
        if name == "paper_simulation" and optimize:
            over = stepping_over_step(steps)
            print("paper_simulation's stepping-over step:")
            print_row(agreement(scene, over, args.params, args.h))
        for d in steps:
            r = agreement(scene, d, args.params, args.h)
            r.scene += "" if optimize else " (heur.)"
            rows.append(r)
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
