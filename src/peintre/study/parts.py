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
        "questions 1-7",
        "A 4-joint arm draws a 2-D circle: two degrees of redundancy. Each method picks one joint velocity "
        "among the infinitely many that realise the task velocity, with closed-loop (CLIK) feedback on the "
        "task error e = r_d - f(q), integrated with a real integrator.",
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
            "joint_speed_max",
            "band_fraction_q1_q4",
            "jacobian_cond_max",
            "level2_error_rms",
            "level3_error_rms",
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
        "Bring the arm to a fixed q_d against gravity.",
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
        "Follow a joint spline q_d(t).",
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
        ("task_error_max", "task_error_rms", "joint_error_rms", "wall_time_s"),
    ),
)

_BY_KEY = {p.key: p for p in PARTS}


def part_of(key: str) -> Part:
    """The part called ``key``; unknown parts get a generic section at the end."""
    return _BY_KEY.get(key) or Part(key, key.replace("-", " ").capitalize(), "", "", ())
