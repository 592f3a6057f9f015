"""The parts of the study, in report order, with what each shows and its defining equations."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Part", "PARTS", "part_of"]


@dataclass(frozen=True)
class Part:
    """A section of the report."""

    key: str
    title: str
    questions: str
    intro: str
    equations: tuple[str, ...]
    #: metrics shown first in the comparison table (others follow alphabetically)
    headline: tuple[str, ...] = ()


PARTS: tuple[Part, ...] = (
    Part(
        "redundancy",
        "Redundancy resolution at the velocity level",
        "questions 4-7",
        "The arm draws a 2-D circle (centre (0.5, 0.5) m, radius 0.5 m, one turn in 10 s): with 4 joints, two "
        "degrees of redundancy. Each method picks one joint velocity among the infinitely many that realise the "
        "task velocity, with closed-loop (CLIK) feedback on the task error e = r_d - f(q) of gain K, integrated "
        "with a real integrator (RK4, dt = 1 ms). Question 6 (ik-plan) plans with K = 0 from a start on the "
        "circle and checks the plan by integrating it; question 7 starts off the circle, at q(0) = (π/6, π/6, "
        "π/6, π/6), and the error decays at the rate K.",
        (
            "pseudo-inverse: q̇ = J⁺ (ṙ_d + K e)",
            "null space: q̇ = J⁺ (ṙ_d + K e) + (I − J⁺J) (−k₀ ∇H(q))",
            "augmentation: J_A q̇ = [ṙ_d; ẋ₂; ẋ₃] + K_A e_A,  J_A = [J; J₂; J₃]",
            "priority: q̇_k = q̇_{k−1} + (J_k P_{k−1})⁺ (ẋ_k − J_k q̇_{k−1}),  "
            "P_k = P_{k−1} − (J_k P_{k−1})⁺ (J_k P_{k−1})",
            "damped least squares: J* = Jᵀ (J Jᵀ + λ² I)⁻¹",
        ),
        (
            "task_error_max",
            "task_error_rms",
            "task_error_max_tracking",
            "task_lost_fraction",
            "drift_max",
            "drift_max_check",
            "drift_max_discrete",
            "joint_speed_max",
            "band_fraction_q1_q4",
            "jacobian_cond_max",
            "sigma_min_level1",
            "sigma_min_level2",
            "sigma_min_level3",
            "level2_error_rms",
            "level2_fraction_met",
            "level3_error_rms",
            "level3_fraction_met",
            "cyclicity",
        ),
    ),
    Part(
        "dynamics",
        "Lagrange dynamics and forward simulation",
        "questions 8-9",
        "M(q), C(q, q̇) (Christoffel symbols) and G(q) from the Lagrangian, integrated forward from rest.",
        (
            "M(q) q̈ + C(q, q̇) q̇ + G(q) = τ",
            "C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k",
            "q̈ = M⁻¹ (τ − C q̇ − G)",
        ),
        ("energy_drift_rel", "static_drift"),
    ),
    Part(
        "regulation",
        "Regulation to a configuration",
        "question 10",
        "Bring the arm to a fixed q_d against gravity. Default gains from a natural frequency (ω = 20 rad/s, ζ = 1) "
        "scaled by the inertia each joint sees, at 1 kHz; the course's gains (K_p = diag(10000, 5000, 2500, 1250), "
        "K_d = K_p / 20, K_i = K_p) run at the rate stated in the table.",
        (
            "PD: τ = K_p (q_d − q) − K_d q̇",
            "PID: τ = K_p e − K_d q̇ + K_i ∫e dt (with anti-windup)",
            "PD + gravity: τ = K_p e − K_d q̇ + G(q)",
        ),
        ("steady_state_error", "settling_time", "overshoot", "torque_peak", "torque_rms"),
    ),
    Part(
        "tracking",
        "Joint trajectory tracking",
        "question 11",
        "Follow a joint spline q_d(t): q1 sweeps a quarter turn in 5 s (quintic) while the other joints hold. "
        "The course's gains run at the rate stated in the table.",
        (
            "PD + gravity: τ = K_p e + K_d ė + G(q)",
            "PD + feedforward: τ = M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + G(q_d) + K_p e + K_d ė",
            "computed torque: τ = M(q) (q̈_d + K_p e + K_d ė) + C(q, q̇) q̇ + G(q)",
        ),
        ("joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms"),
    ),
    Part(
        "task-space",
        "Task-space control of the dynamic robot",
        "questions 12-16",
        "The circle again, now on the dynamic arm: the acceleration-level resolution gives q̈_d, integrated "
        "to q_d, q̇_d for a joint controller (two layers), or used directly in computed torque (one layer).",
        ("q̈_d = J⁺ (r̈_d + K_d,t ė + K_p,t e − J̇ q̇) + (I − J⁺J)(−K_N q̇)",),
        ("task_error_max", "task_error_rms", "joint_error_rms", "wall_time_s", "compile_time_s"),
    ),
)

_BY_KEY = {p.key: p for p in PARTS}


def part_of(key: str) -> Part:
    """The part called ``key``; unknown parts get a generic section at the end."""
    return _BY_KEY.get(key) or Part(key, key.replace("-", " ").capitalize(), "", "", ())
