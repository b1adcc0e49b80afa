"""Collision pairs for the forward sensitivities: the distance Jacobian's derivative.

Witness points: J_d = sum_sides +-[n; c x n]^T J_world[:, support] with c the witness point of
each shape's core (segment of a capsule, box, sphere centre; n^T J_p is the same for the
surface point p = c +- r n). Its derivative needs dn and dc. On each side the closest
feature of the core is an affine set c + U s (a point: U empty; a capsule's segment interior
or a box edge: one column; a box face: two), fixed on its link; the optimality conditions
U_i^T (c2 - c1) = 0, differentiated, give the sliding ds and so dc_i = J_c,i dq + U_i ds_i and
dn = (I - n n^T) d(c2 - c1) / D with D = |c2 - c1|. This is exact for the shapes in use
(capsule, sphere, box, with or without swept-sphere rounding) while the closest features stay
the same and D > 0; for parallel features (a face parallel to a face or an edge, parallel
segments) the witness point is not unique and the distance is not twice differentiable: the
minimum-norm sliding is used (counted in `SensitivityResult.degenerate_pairs`). Shapes with
curved closest features that are not spheres (an obstacle cylinder's rim, convex meshes) are
treated with the witness point held fixed on its body (counted in `approximate_pairs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

#: Witness points closer than this to a face of a box core (or to a capsule's segment end)
#: count as on it [m].
FEATURE_TOL_M = 1e-6


@dataclass
class ActivePair:
    """One active pair's data for the derivatives (copied out of a DistanceResult).

    Attributes:
        distance_m: Signed distance d [m].
        normal: Unit normal from object 1 to object 2, world (3,).
        J_d: dd/dq w.r.t. pinocchio's v (nv,).
        c: Core witness points, world [m] (3,) per side.
        U: The closest features' directions (3, k) per side (k = 0, 1, 2).
        joint: Parent joints of the two geometries.
        support: 0/1 masks (nv,) of the columns moving each side.
        exact: False when a shape's witness motion is not modelled (held on its body).
        index: Pair index in the collision model.
        degenerate: Parallel closest features met (minimum-norm sliding).
    """

    distance_m: float
    normal: np.ndarray  # (3,) unit, object 1 -> object 2
    J_d: np.ndarray  # (nv,)
    c: tuple  # core witness points (3,) per side
    U: tuple  # closest features' directions (3, k) per side
    joint: tuple  # parent joints
    support: tuple  # (nv,) 0/1 masks
    exact: bool
    index: int = -1  # pair index in the collision model
    degenerate: bool = False


def active_pairs(res, geom_model, geom_data, support: np.ndarray) -> list[ActivePair]:
    """Copy a DistanceResult (views into shared buffers) with the features of each pair.

    Args:
        res: The `DistanceResult` of the control law's call.
        geom_model, geom_data: The collision model's pinocchio geometry (placements of that
            call).
        support: `robot.kinematics.joint_supports` of the model (njoints, nv).
    """
    gm, gd = geom_model, geom_data
    out = []
    for i, p in enumerate(res.pair_index.tolist()):
        cp = gm.collisionPairs[p]
        n = np.array(res.normal[i], float)
        n /= np.linalg.norm(n)
        c, U, joint, exact = [], [], [], True
        for side, g in enumerate((cp.first, cp.second)):
            obj = gm.geometryObjects[g]
            out_normal = n if side == 0 else -n
            pt = np.array(res.p1[i] if side == 0 else res.p2[i], float)
            ci, Ui, ok = core_feature(obj.geometry, gd.oMg[g], pt, out_normal)
            c.append(ci)
            U.append(Ui)
            joint.append(obj.parentJoint)
            exact &= ok
        out.append(
            ActivePair(
                float(res.distance_m[i]),
                n,
                np.array(res.J_d[i], float),
                tuple(c),
                tuple(U),
                tuple(joint),
                (support[joint[0]], support[joint[1]]),
                exact,
                p,
            )
        )
    return out


def pair_motion(pair: ActivePair, dq: np.ndarray, J_world: np.ndarray, dJ_world) -> np.ndarray:
    """dJ_d (nv, m) of one pair along the directions dq (nv, m) (module docstring).

    Args:
        pair: The pair (its `degenerate` flag is set when the features are parallel).
        dq: Tangent-space directions (nv, m).
        J_world: WORLD joint Jacobians `data.J` at q (6, nv).
        dJ_world: Their time variations along each direction (m, 6, nv).
    """
    n = pair.normal
    c1, c2 = pair.c
    U1, U2 = pair.U
    s1, s2 = pair.support
    # rigid motion of the body-fixed points at c1, c2 and the links' rotations
    tw1 = (J_world * s1) @ dq  # (6, m) world twists of link 1 (at the origin)
    tw2 = (J_world * s2) @ dq
    v1 = tw1[:3] + cross(tw1[3:], c1[:, None])  # (3, m)
    v2 = tw2[:3] + cross(tw2[3:], c2[:, None])
    delta = c2 - c1
    D = float(n @ delta)
    rel = v2 - v1
    W = np.hstack([U1, U2])  # (3, k1 + k2)
    k1 = U1.shape[1]
    if W.shape[1]:
        b = np.vstack(
            [U1.T @ cross(delta[:, None], tw1[3:]), U2.T @ cross(delta[:, None], tw2[3:])]
        )  # (k, m)
        G = W.T @ W
        rhs = -b - W.T @ rel
        ev = np.linalg.eigvalsh(G)
        if ev[0] < 1e-8 * ev[-1]:  # parallel features: the witness point is not unique
            pair.degenerate = True
            s = np.linalg.lstsq(G, rhs, rcond=1e-8)[0]
        else:
            s = np.linalg.solve(G, rhs)
        ddelta = rel + W @ s
        dc1 = v1 - U1 @ s[:k1]
        dc2 = v2 + U2 @ s[k1:]
    else:
        ddelta, dc1, dc2 = rel, v1, v2
    if D > 1e-9:
        dn = (ddelta - np.outer(n, n @ ddelta)) / D
    else:
        dn = np.zeros_like(ddelta)
    nn = n[:, None]
    # d [n; c x n] per side (6, m), then through the Jacobian and its variation
    w1 = -np.vstack([dn, cross(dc1, nn) + cross(c1[:, None], dn)])
    w2 = np.vstack([dn, cross(dc2, nn) + cross(c2[:, None], dn)])
    out = (J_world.T @ w1) * s1[:, None] + (J_world.T @ w2) * s2[:, None]
    a1 = -np.r_[n, np.cross(c1, n)]
    a2 = np.r_[n, np.cross(c2, n)]
    out += np.einsum("jan,a->nj", dJ_world, a1) * s1[:, None]
    out += np.einsum("jan,a->nj", dJ_world, a2) * s2[:, None]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise cross products of (3, k) arrays (broadcasting k)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def core_feature(shape, M: pin.SE3, point: np.ndarray, out_normal: np.ndarray):
    """Core witness point c (3,), closest-feature directions U (3, k) and exactness.

    `point` is the witness point on the shape's surface, `out_normal` the unit normal out of
    the shape towards the other one; c = point - r out_normal with r the swept radius.
    """
    R, o = M.rotation, M.translation
    empty = np.zeros((3, 0))
    if isinstance(shape, coal.Sphere):
        return o.copy(), empty, True
    if isinstance(shape, coal.Capsule):
        c = point - shape.radius * out_normal
        z = float(R[:, 2] @ (c - o))
        if abs(z) < shape.halfLength - FEATURE_TOL_M:
            return c, R[:, 2:3].copy(), True
        return o + np.sign(z) * shape.halfLength * R[:, 2], empty, True
    if isinstance(shape, coal.Box):
        r = shape.getSweptSphereRadius()
        c = point - r * out_normal
        local = R.T @ (c - o)
        free = np.abs(np.abs(local) - shape.halfSide) > FEATURE_TOL_M
        if free.all():  # inside the core: penetration, no face identified
            return c, empty, False
        return c, R[:, free].copy(), True
    return point.copy(), empty, False
