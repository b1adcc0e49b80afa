"""The kinematic model of the paper, eqs. (10)-(13): resolved motion rate control.

    qd = J_w^# (wd_d + K (w_d - w(q))) - (I - J_w^# J_w) grad H_y              (10)

One implementation serves both places where the law runs: the whole-body controller at
1.5 ms (`sim/controller.py`, which sends the integrated q to the position servos) and the
prediction of a whole step at 9 ms (`optimizer/`). Both call :meth:`ControlLaw.velocity`.

Task space w (m = 18 rows, world frame): CoM position (3), upper-body (`torso`)
orientation (3), left sole 6D pose (3 + 3), right sole 6D pose (3 + 3).
Joint space: the floating base (6) and the joints except the toes and the head (20), n = 26,
solve the tasks. The toe joints follow the pattern's toe angle (a joint-space task outside
the solve: qd_toe = qd_toe,d + K (q_toe,d - q_toe); the toe segment carries no task, so it
is decoupled but for its small share of the CoM, which the CoM row's feedback absorbs): zero
while walking, the toe-off angle while the heel of a rear foot rises. The head is held where
it is (it only carries the camera).

After the solve, joints that would leave their margined ranges are clamped there and the
rest re-solve the tasks (`robot/joint_limits.py`).

The swing reference's offset (eqs. 11-13) is a stiff ODE: near an obstacle its rate grows
with the potential's slope, (2 k / d_a^2) per metre of penetration of the activation
distance, a time constant of a few milliseconds. Forward Euler at the prediction's 9 ms
oscillates there. The offset is therefore advanced linearly implicitly: the rate is
multiplied by (I + dt M)^-1, M = d(-rate)/d(offset) = (2 k / d_a^2) B B^T + I / T_return
with B = (J_s J_s^T + lambda^2 I)^-1 J_s J_d^T (the swing foot follows its offset one to one,
so the pairs' distances move by B^T d(offset)); at the 1.5 ms tick this changes little, and
the swing reference's velocity uses the rate of the same call (no one-step delay).

J_w^# is the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1; the closed-loop term
K (w_d - w(q)) corrects task drift of the integration. H_y, minimised in the nullspace, sums
- joint-limit avoidance: k_jl * sum_i ((q_i - q_c,i) / (q_max,i - q_min,i))^2 with q_c the
  nominal posture `home` (which lies well inside every range) instead of the range's middle:
  the middle of the shoulders' ranges (-60..170, -120..1.5 degrees) would lift the arms
  sideways and forward,
- nominal posture: k_post * 1/2 sum_i (q_i - q_c,i)^2 over the active joints, a weak pull
  that keeps the redundant joints (pelvis, arms) from drifting under the other criteria,
- vertical angular momentum: k_am * 1/2 L_z^2 with L_z = A_z qd (A_z the z row of the
  centroidal momentum matrix), evaluated with the previous call's qd (a velocity criterion
  has no position gradient; this is its gradient with respect to qd),
- (self-collision avoidance comes with the collision model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robot.control_law_kernel import (
    BETA,
    DBETA,
    DT,
    F_PARAMS,
    HAS_DISTANCES,
    I_OUT,
    I_PARAMS,
    N_CLAMPED_BEFORE,
    SWING,
    advance_offset,
    task_error_kernel,
    velocity_kernel,
)
from robot.exceptions import RobotError
from robot.joint_limits import SWING_ROTATION_WEIGHT, JointLimitClamp
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import JOINT_NAMES, TOE_JOINTS, home_qpos
from robot.model import SIDES as FEET  # index 0 left, 1 right in per-foot arrays
from robot.task_jacobian_kernel import TaskJacobian

HELD_JOINTS = ("head_pan", "head_tilt")
N_TASK = 18
#: Whether this process's first law has compiled (or loaded) the law's kernel.
_kernel_warm = False


@dataclass(frozen=True)
class ControlConfig:
    """Gains of the control law.

    Attributes:
        damping: lambda of the damped pseudo-inverse [-].
        k_task_per_s: Drift correction gain K [1/s] (position and orientation rows).
        k_joint_limit: Weight of the joint-limit criterion [rad^2/s per unit H].
        k_angular_momentum: Weight of the vertical angular momentum criterion.
        k_posture_per_s: Weight of the nominal-posture criterion [1/s].
        avoidance: Environment collision avoidance of the swing leg, eqs. (11)-(12).
        self_collision: Self-collision criterion in H_y.
        activation_distance_m: d_a: pairs closer than this enter the potentials [m].
        k_avoid_m2_per_s: Gain of xd_coll: the swing reference moves by
            k * xd_coll per second, xd_coll = [(S* J_w)^#]^T grad H_RCA [1/m].
        k_self_collision: Weight of the self-collision criterion in H_y.
        k_body_collision: Weight of the upper body's (arms, trunk) obstacle potential in
            H_y (with `avoidance`): the swing-foot term cannot move those links.
        offset_return_s: Time constant with which the swing reference returns to w_d
            when nothing pushes it [s].
        pull_back_phase: From this fraction of the swing on, the reference's offset is
            blended out (smoothstep), so that the foot lands on its foothold.
    """

    damping: float = 1e-3
    k_task_per_s: float = 20.0
    k_joint_limit: float = 0.2
    k_angular_momentum: float = 0.05
    k_posture_per_s: float = 2.0
    avoidance: bool = True
    self_collision: bool = True
    activation_distance_m: float = 0.05
    k_avoid_m2_per_s: float = 0.3
    k_self_collision: float = 0.002
    k_body_collision: float = 0.02
    offset_return_s: float = 0.3
    pull_back_phase: float = 0.8

    def __post_init__(self) -> None:
        if self.damping < 0:
            raise RobotError(f"damping must be >= 0, got {self.damping}")
        if self.k_task_per_s < 0:
            raise RobotError(f"k_task_per_s must be >= 0, got {self.k_task_per_s}")


#: The arrays of a `TaskReference` in its flat buffer, in order: name, shape.
REFERENCE_LAYOUT = (
    ("pos", (9,)), ("rot", (3, 3, 3)), ("vel", (N_TASK,)), ("toe_rad", (2,)),
    ("toe_rate_radps", (2,)), ("cop_m", (2,)),
)  # fmt: skip
#: name -> (start, end, shape) in the flat buffer.
REFERENCE_VIEWS: dict[str, tuple[int, int, tuple[int, ...]]] = {}
_end = 0
for _name, _shape in REFERENCE_LAYOUT:
    _size = int(np.prod(_shape))
    REFERENCE_VIEWS[_name] = (_end, _end + _size, _shape)
    _end += _size
#: Doubles in a `TaskReference`'s flat buffer.
REFERENCE_SIZE = _end


class TaskReference:
    """w_d and wd_d at one instant (world frame), in flat arrays that are overwritten in place.

    Storage: `pos` holds the CoM (3) and both soles' positions (2 x 3); `rot` the rotations
    R_world_torso, R_world_left_sole, R_world_right_sole (3, 3, 3); `vel` the task velocity
    wd_d in the row order of the task Jacobian (18,). The named attributes are views.
    """

    def __init__(self) -> None:
        #: Every array of the reference in one buffer (:data:`REFERENCE_LAYOUT`), so that a
        #: table row is copied in with one assignment; the arrays below are views into it.
        self.flat = np.zeros(REFERENCE_SIZE)
        views = {
            name: self.flat[a:b].reshape(shape) for name, (a, b, shape) in REFERENCE_VIEWS.items()
        }
        self.pos, self.rot, self.vel = views["pos"], views["rot"], views["vel"]
        self.rot[:] = np.eye(3)
        self.com_pos_m = self.pos[0:3]  # (3,)
        self.foot_pos_m = self.pos[3:9].reshape(2, 3)  # (2, 3) left, right sole origins
        self.torso_rot = self.rot[0]  # (3, 3)
        self.foot_rot = self.rot[1:3]  # (2, 3, 3)
        self.com_vel_mps = self.vel[0:3]
        self.torso_omega_radps = self.vel[3:6]
        self.foot_vel_mps = self.vel[6:18].reshape(2, 6)[:, 0:3]  # (2, 3)
        self.foot_omega_radps = self.vel[6:18].reshape(2, 6)[:, 3:6]  # (2, 3)
        self.toe_rad = views["toe_rad"]  # toe joint angles (left, right) [rad]
        self.toe_rate_radps = views["toe_rate_radps"]
        self.swing = -1  # index of the swinging foot (0 left, 1 right), -1: none
        self.swing_phase = 0.0  # progress of the swing in [0, 1]
        self.swing_duration_s = 1.0  # duration of the swing [s]
        #: The desired centre of pressure (world x, y) [m]: the pattern's, moved by the
        #: stabiliser; the servos' feed-forward splits a double support's load by it.
        self.cop_m = views["cop_m"]
        #: The arrays `velocity_kernel` reads, as the one tuple it takes (built once).
        self.kernel_arrays = (self.pos, self.rot, self.vel, self.toe_rad, self.toe_rate_radps)

    @classmethod
    def zeros(cls) -> TaskReference:
        return cls()

    def copy(self) -> TaskReference:
        other = TaskReference()
        other.flat[:] = self.flat
        other.swing, other.swing_phase = self.swing, self.swing_phase
        other.swing_duration_s = self.swing_duration_s
        return other


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(pitch: float) -> np.ndarray:
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class ControlLaw:
    """Eq. (10) on Lola's pinocchio model; one instance per thread of integration.

    One forward-Euler step of eq. (13)-(14) is :meth:`velocity` (qd at q, and the rate of the
    swing reference's offset) followed by :meth:`advance` (offset and configuration);
    :meth:`step` is the two. The prediction and its forward sensitivities
    (`optimizer/rollout.py`, `optimizer/sensitivity.py`) call them one by one and read:

    - after :meth:`velocity`: `v` (nv,), `J` (18, nv; held columns zero), `xd` (18,),
      `grad_h` (nv,), `error` (18,), `offset` (6, the offset the call used, after a reset)
      and `offset_rate` (6), `tracked_reference` (w_d with the offset applied), `data` (the
      kinematics at q), `distances` (the call's DistanceResult when
      :meth:`pair_mask_for` gave a mask), `h_coll`, `min_env_distance_m`,
      `min_self_distance_m`, `com_m`, `sole_positions_m`;
    - before :meth:`velocity`: `v_prev` (the previous call's qd, read by the angular-momentum
      criterion) and :meth:`resets_offset`;
    - after :meth:`velocity`, for the clamp at the joint limits and the offset's implicit
      step: `limits` (its `n_clamped`, `clamped`, `gain`, `J_free`, `g_free`,
      `v_clamped`), `implicit` (6, 6); `toe_dofs` (the prescribed toes' v indices);
    - constants: `nominal_posture` (q_c of the active joints' criteria, nv - 6),
      `joint_limit_gain` (the diagonal d grad H_y / dq of the joint-limit and posture
      criteria, nv - 6), `held_dofs` (the held joints' v indices), `active_dofs`,
      `is_self_pair` / `is_body_pair` (masks over the collision model's pairs), :meth:`blend`.
    """

    def __init__(
        self,
        config: ControlConfig = ControlConfig(),
        model: pin.Model | None = None,
        collision=None,
    ):
        """`collision`: an `robot.collision_model.CollisionModel` (or None: no distances)."""
        self.config = config
        self.model = model if model is not None else load_pin_model()
        self.collision = collision
        if collision is not None:
            self._build_pair_masks(collision)
        self.data = self.model.createData()
        m = self.model
        self.torso_frame = m.getFrameId("torso", pin.BODY)
        self.sole_frames = [m.getFrameId(f"{foot}_sole") for foot in FEET]
        # live views into `data` (reading them back through the bindings costs per call)
        frames = [self.data.oMf[f] for f in (self.torso_frame, *self.sole_frames)]
        self._frame_rotations = [f.rotation for f in frames]  # torso, left, right
        #: The soles' positions (left, right) [m], world: live views of `data`, valid after
        #: :meth:`kinematics` (and so after :meth:`velocity`).
        self.sole_positions_m = [f.translation for f in frames[1:]]
        self._task_jacobian = TaskJacobian(m, self.data, [self.torso_frame, *self.sole_frames])
        held = {6 + JOINT_NAMES.index(j) for j in HELD_JOINTS}
        self.toe_dofs = np.array([6 + JOINT_NAMES.index(j) for j in TOE_JOINTS])
        self.active_dofs = np.array([i for i in range(m.nv) if i not in held])  # (28,)
        self.n_active = self.active_dofs.size
        # the joints outside the task solve: held ones and the prescribed toes
        held |= set(self.toe_dofs.tolist())
        # joint-limit criterion on the active joints (base rows: zero)
        lo = m.lowerPositionLimit[7:]
        hi = m.upperPositionLimit[7:]
        self.nominal_posture = mj_to_pin_q(home_qpos())[7:]  # nominal posture q_c
        self._inv_range2 = 1.0 / (hi - lo) ** 2
        self.joint_limit_gain = (
            2.0 * config.k_joint_limit * self._inv_range2 + config.k_posture_per_s
        )
        # preallocated work arrays
        self.J = np.zeros((N_TASK, m.nv))  # full task Jacobian (world frame)
        self.error = np.zeros(N_TASK)  # w_d - w(q)
        self.xd = np.zeros(N_TASK)
        self.grad_h = np.zeros(m.nv)  # zero on the base and the held joints
        self.held_dofs = np.array(sorted(held))
        self._build_solve_constants()
        self._lam2_eye = self.config.damping**2 * np.eye(N_TASK)
        self.v = np.zeros(m.nv)
        self.v_prev = np.zeros(m.nv)
        self.com_m = np.zeros(3)
        self._R = np.zeros((3, 3, 3))
        # eq. (11)-(13): the swing foot's reference offset w - w_d is part of the state
        self.offset = np.zeros(6)  # (position 3, rotation vector 3) [m, rad]
        self.offset_rate = np.zeros(6)
        self._offset_swing = -1
        self._offset_phase = 0.0
        self.tracked_reference = TaskReference()  # the reference with the offset applied
        self.distances = None  # last DistanceResult (self and swing-leg pairs)
        self.min_env_distance_m = np.inf
        self.min_self_distance_m = np.inf
        self.h_coll = 0.0  # collision potential (environment + self) at the last call
        limited = np.ones(m.nv - 6, bool)
        limited[self.held_dofs - 6] = False
        self.limits = JointLimitClamp(lo, hi, limited)
        self.n_clamped = 0  # joints clamped at their bounds in the last call
        self.implicit = np.eye(6)  # (I + dt M), the offset's implicit factor of the last call
        self.implicit_coupling = 0.0  # dt 2 k / d_a^2 of the last call's pairs in it
        self._build_kernel_args()
        self._warm_kernel()

    def _build_pair_masks(self, collision) -> None:
        """The collision pairs each velocity call asks, per (swing, with self pairs)."""
        env = [collision.pair_mask("env", side=foot) for foot in FEET]
        slf = collision.pair_mask("self")
        body = collision.pair_mask("body")
        self.is_self_pair = slf  # (n_pairs,) bool
        self.is_body_pair = body  # (n_pairs,) bool: upper body against an obstacle
        self._pair_masks = {}
        for swing in (-1, 0, 1):
            for with_self in (False, True):
                m = env[swing].copy() if swing >= 0 else np.zeros_like(slf)
                if with_self:
                    m |= slf
                if self.config.avoidance:
                    m |= body
                self._pair_masks[(swing, with_self)] = m if m.any() else None
        # the same masks' cull data, resolved once (the collision model's lookup per call)
        self._pair_selections = {
            key: collision.selection(m) for key, m in self._pair_masks.items() if m is not None
        }

    def _build_solve_constants(self) -> None:
        """Column masks, the toes' q indices and the clamp's row weights per swing."""
        nv = self.model.nv
        # the columns held out of the task solve (and, for grad H, the base's too)
        self._held_columns = np.zeros(nv, bool)
        self._held_columns[self.held_dofs] = True
        self._zero_gradient = self._held_columns.copy()
        self._zero_gradient[:6] = True
        self._toe_q = self.toe_dofs + 1  # the toes' indices in q
        # W of the clamped solve per swing (-1 none, 0 left, 1 right): the swing foot's
        # orientation rows yield first
        self._row_weights = {-1: np.ones(N_TASK)}
        for k in (0, 1):
            self._row_weights[k] = np.ones(N_TASK)
            self._row_weights[k][9 + 6 * k : 12 + 6 * k] = SWING_ROTATION_WEIGHT
        for w in self._row_weights.values():
            w.setflags(write=False)  # shared by every call: `limits.row_weight` is one of them

    def _warm_kernel(self) -> None:
        """Compile `velocity_kernel` (about 30 s from a cold cache, then a second or two to
        load it from `robot/__pycache__`) when the process's first law is made, with the
        argument types every call has, so that no step's clock pays for it: one call of a
        throwaway law without collisions (the kernel compiles whole, its collision branch
        included; `tests/test_control_law_kernel.py` checks that later calls compile nothing)."""
        global _kernel_warm
        if _kernel_warm:
            return
        _kernel_warm = True
        q = mj_to_pin_q(home_qpos())
        ControlLaw(self.config, self.model).velocity(q, TaskReference(), 0.0015)
        advance_offset(np.zeros(6), np.zeros(6), 0.0015)

    def _build_kernel_args(self) -> None:
        """The arrays `velocity_kernel` reads and writes (robot/control_law_kernel.py): the
        law's own attributes, so that what the kernel writes is what callers read."""
        cfg, lim, nv = self.config, self.limits, self.model.nv
        self._consts = (
            self._held_columns, self._zero_gradient, self.joint_limit_gain,
            self.nominal_posture, self._lam2_eye,
            getattr(self, "is_self_pair", np.zeros(0, bool)),
            getattr(self, "is_body_pair", np.zeros(0, bool)), self.toe_dofs, self._toe_q,
        )  # fmt: skip
        self._exp_rot = np.eye(3)  # exp3 of the swing offset's rotation (the kernel sets it)
        t = self.tracked_reference
        self._state = (
            self.offset, self.offset_rate, self.implicit, self._exp_rot, t.pos, t.rot, t.vel,
            self.error, self.xd, self.v,
        )  # fmt: skip
        self._J_free = np.zeros((N_TASK, nv))  # the clamp's W J without the clamped columns
        self._clamp_args = {
            k: (lim.lo, lim.hi, lim.limited, w, lim.lam2_eye, lim.clamped, lim.gain,
                lim.v_clamped, self._J_free, lim.g_free)
            for k, w in self._row_weights.items()
        }  # fmt: skip
        self._rotation_args = (self.com_m, *self._frame_rotations, *self.sole_positions_m, self._R)
        self._no_momentum = np.zeros(nv)  # A_z when the momentum criterion is off
        self._step_v = np.zeros(nv)  # advance's increment v dt
        self._no_distances = (np.zeros(0), np.zeros(0, np.intp), np.zeros((0, nv)))
        f = dict(
            k_task_per_s=cfg.k_task_per_s, activation_distance_m=cfg.activation_distance_m,
            k_self_collision=cfg.k_self_collision, k_body_collision=cfg.k_body_collision,
            k_avoid_m2_per_s=cfg.k_avoid_m2_per_s, offset_return_s=cfg.offset_return_s,
            dt_s=0.0, beta=1.0, dbeta=0.0, k_angular_momentum=cfg.k_angular_momentum,
            clamp_return_time_s=lim.return_time_s,
        )  # fmt: skip
        self._fparams = np.array([f[name] for name in F_PARAMS])
        i = dict(swing=-1, has_collision=int(self.collision is not None), has_distances=0,
                 clamp_rounds=lim.max_rounds, n_clamped_before=0)  # fmt: skip
        self._iparams = np.array([i[name] for name in I_PARAMS], np.int64)
        self._fout = np.array([0.0, np.inf, np.inf, 0.0])  # F_OUT
        #: swing -> the PairSelection of pair_mask_for at that swing, or None (no call)
        self._selection_of_swing = {
            k: self._pair_selections.get(self._pair_key(k)) if self.collision is not None else None
            for k in (-1, 0, 1)
        }
        self._iout = np.zeros(len(I_OUT), np.int64)

    # ------------------------------------------------------------------------------------
    def kinematics(self, q: np.ndarray) -> None:
        """Forward kinematics, the task Jacobian J (18 x nv) and the task values at q."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        # pinocchio's jacobianCenterOfMass and getFrameJacobian(LOCAL_WORLD_ALIGNED) of the
        # three frames, to the bit, in one compiled call (robot/task_jacobian_kernel.py)
        self._task_jacobian(self.J, self.com_m)

    def task_error(self, ref: TaskReference) -> np.ndarray:
        """w_d - w(q) (18,) after :meth:`kinematics`.

        Positions: differences. Orientations: e_o = 1/2 vee(R_e - R_e^T) with
        R_e = R_d R^T, i.e. sin(angle) * axis of the rotation from the current to the desired
        frame (Luh, Walker and Paul's orientation error): equal to the rotation vector to
        first order, and cheap; the errors the law corrects are small.
        """
        task_error_kernel(ref.pos, ref.rot, self.com_m, *self._frame_rotations,
                          *self.sole_positions_m, self._R, self.error)  # fmt: skip
        return self.error

    def blend(self, phase: float, swing_s: float) -> tuple[float, float]:
        """beta and d(beta)/dt [1/s]: 1 until pull_back_phase, smoothstep to 0 at touch-down."""
        p0 = self.config.pull_back_phase
        if phase <= p0:
            return 1.0, 0.0
        u = min(1.0, (phase - p0) / (1.0 - p0))
        return 1.0 - u * u * (3.0 - 2.0 * u), -6.0 * u * (1.0 - u) / ((1.0 - p0) * swing_s)

    def pair_mask_for(self, ref: TaskReference) -> np.ndarray | None:
        """The collision pairs a :meth:`velocity` call for `ref` asks (n_pairs,) or None.

        The self pairs (with `self_collision`), the upper body's obstacle pairs and the swing
        leg's (with `avoidance`); None: no distance call (then `distances` is an older result).
        """
        if self.collision is None:
            return None
        return self._pair_masks[self._pair_key(ref.swing)]

    def _pair_key(self, swing: int) -> tuple[int, bool]:
        """The key of `_pair_masks` and `_pair_selections` for a call with this swing."""
        cfg = self.config
        return (swing if swing >= 0 and cfg.avoidance else -1, cfg.self_collision)

    def resets_offset(self, ref: TaskReference) -> bool:
        """Whether a :meth:`velocity` call for `ref` (asked before it) starts a new swing, which
        sets the offset back to zero."""
        return ref.swing != self._offset_swing or ref.swing_phase < self._offset_phase

    def velocity(self, q: np.ndarray, ref: TaskReference, dt_s: float) -> np.ndarray:
        """Eq. (10)-(12): qd (nv,) at q for a forward-Euler step of dt_s [s] (the clamp at
        the joint limits and the offset's implicit factor depend on it); also sets
        `offset_rate`, the swing reference's rate.

        The reference actually tracked is w = w_d + offset on the swing foot's rows. The
        pinocchio and coal calls run here, the arithmetic between them compiled
        (`robot/control_law_kernel.py`, to the bit numpy's).
        """
        k, phase = ref.swing, ref.swing_phase
        if k != self._offset_swing or phase < self._offset_phase:  # resets_offset(ref)
            self.offset[:] = 0.0  # a new swing starts on its planned path
        self._offset_swing, self._offset_phase = k, phase
        m, data = self.model, self.data
        pin.computeJointJacobians(m, data, q)  # self.kinematics(q), inlined
        pin.updateFramePlacements(m, data)
        self._task_jacobian(self.J, self.com_m)
        cfg = self.config
        f, i = self._fparams, self._iparams
        f[DT], i[SWING] = dt_s, k
        A_z = self._no_momentum
        if cfg.k_angular_momentum > 0.0:
            A_z = pin.computeCentroidalMap(m, data, q)[5]  # (nv,)
        d, pair_index, J_d = self._no_distances
        i[HAS_DISTANCES] = 0
        # the pairs of pair_mask_for(ref), resolved once (absent where that mask is None)
        selection = self._selection_of_swing[k]
        if selection is not None:
            res = self.collision.distances(data, cfg.activation_distance_m, selection)
            self.distances = res
            d, pair_index, J_d = res.distance_m, res.pair_index, res.J_d
            i[HAS_DISTANCES] = 1
        if k >= 0:
            f[BETA], f[DBETA] = self.blend(phase, ref.swing_duration_s)  # the kernel: exp3
        lim = self.limits
        lim.row_weight = self._row_weights[k]
        i[N_CLAMPED_BEFORE] = lim.n_clamped
        iout = self._iout
        velocity_kernel(q, self.J, A_z, self.v_prev, self.grad_h, d, pair_index, J_d,
                        self._consts, ref.kernel_arrays, self._state, self._clamp_args[k],
                        self._rotation_args, f, i, self._fout, iout)  # fmt: skip
        self.h_coll, self.min_env_distance_m, self.min_self_distance_m, coupling = (
            self._fout.tolist()
        )
        self.implicit_coupling = coupling
        self.tracked_reference.swing = k
        self.tracked_reference.swing_phase = phase
        if iout[0]:
            raise np.linalg.LinAlgError(f"task-space system not positive definite (info {iout[0]})")
        lim.n_clamped = int(iout[2])
        if iout[1]:
            raise np.linalg.LinAlgError(f"clamped task system not positive definite ({iout[1]})")
        self.n_clamped = lim.n_clamped
        if lim.n_clamped:
            lim.J_free = self._J_free
        return self.v

    def advance(self, q: np.ndarray, v: np.ndarray, ref: TaskReference, dt_s: float) -> np.ndarray:
        """The rest of one forward-Euler step of eq. (13)-(14) after :meth:`velocity`:

            q_{i+1} = q_i (+) dt qd_i,   offset_{i+1} = offset_i + dt offset_rate_i

        (the offset only during a swing; zero otherwise). Returns q_{i+1} (nq,).
        """
        if ref.swing >= 0:
            advance_offset(self.offset, self.offset_rate, dt_s)  # offset += dt_s * rate
        else:
            self.offset[:] = 0.0
        return pin.integrate(self.model, q, np.multiply(v, dt_s, out=self._step_v))

    def step(self, q: np.ndarray, ref: TaskReference, dt_s: float) -> np.ndarray:
        """One forward-Euler step of eq. (13) for (q, w): returns q_next, advances w."""
        return self.advance(q, self.velocity(q, ref, dt_s), ref, dt_s)

    def reset(self) -> None:
        self.v_prev[:] = 0.0
        self.offset[:] = 0.0
        self._offset_swing, self._offset_phase = -1, 0.0
