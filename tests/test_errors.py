"""One error family: every error peintre raises on bad input is a PeintreError that is also the built-in a
Python user would catch, and the same mistake gets the same class from every public entry point."""

from __future__ import annotations

import ast
import builtins
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import peintre
import peintre.symbolic
from peintre import Circle, EndEffectorTask, Gains, PlanarArm
from peintre.control import joint_inertia
from peintre.description import robot_from_toml, robot_to_toml
from peintre.description.urdf import to_urdf
from peintre.errors import (
    ArgumentTypeError,
    ConfigError,
    ExperimentFailed,
    IntegrationFailed,
    OutOfRangeError,
    PeintreError,
    RenderFailed,
    ShapeError,
    SimulationDiverged,
    UnknownNameError,
)
from peintre.experiments import registry
from peintre.study import parse_study

SRC = Path(__file__).resolve().parents[1] / "src" / "peintre"
ARM = PlanarArm.default()
Z = np.zeros(4)
CIRCLE = Circle((0.5, 0.5), 0.5, 0.02)

#: Raises of a bare built-in exception that are no error on user input, with the reason.
#: Keyed by (file relative to src/peintre, enclosing function, exception).
ALLOWED = {
    ("cli.py", "_Parser.error", "SystemExit"): "argparse's protocol: a usage error exits with code 2",
    ("symbolic/__init__.py", "__getattr__", "AttributeError"): "the module __getattr__ protocol (lazy names)",
    ("redundancy/inequalities.py", "InequalityTask.bounds", "NotImplementedError"):
        "an abstract method: each kind of inequality task defines its own bounds",
    ("symbolic/codegen.py", "_compile", "TypeError"):
        "validates generated or cached code; the caller catches it and generates the code again",
    ("symbolic/codegen.py", "_check_kernels", "ValueError"):
        "validates cached code; the caller catches it and generates the code again",
    ("symbolic/derivation.py", "_load", "ValueError"):
        "validates the disk cache; caught in the same function, which derives again",
    ("symbolic/derivation.py", "_product_to_sum", "AssertionError"):
        "an internal invariant of the derivation (a planar-arm term has at most two trigonometric factors)",
}
BUILTIN_EXCEPTIONS = {
    name for name, obj in vars(builtins).items() if isinstance(obj, type) and issubclass(obj, BaseException)
}


def _bare_raises_in(rel: str, text: str) -> list[tuple[str, str, str, int]]:
    """(file, function, exception, line) of every ``raise Builtin(...)`` / ``raise Builtin`` in ``text``."""
    found = []

    def visit(node: ast.AST, scope: tuple[str, ...]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                visit(child, (*scope, child.name))
                continue
            if isinstance(child, ast.Raise) and child.exc is not None:
                f = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
                if name in BUILTIN_EXCEPTIONS:
                    found.append((rel, ".".join(scope), name, child.lineno))
            visit(child, scope)

    visit(ast.parse(text, filename=rel), ())
    return found


def _bare_raises() -> list[tuple[str, str, str, int]]:
    return [r for path in sorted(SRC.rglob("*.py"))
            for r in _bare_raises_in(path.relative_to(SRC).as_posix(), path.read_text(encoding="utf-8"))]


def test_no_bare_built_in_exception_is_raised_outside_the_allow_list():
    raises = _bare_raises()
    bad = [f"{f}:{line} in {fn}: raise {exc}" for f, fn, exc, line in raises if (f, fn, exc) not in ALLOWED]
    assert not bad, "raise a peintre.errors class (it also subclasses the built-in):\n" + "\n".join(bad)


def test_the_allow_list_has_no_stale_entry():
    present = {(f, fn, exc) for f, fn, exc, _ in _bare_raises()}
    assert set(ALLOWED) <= present, f"stale entries: {sorted(set(ALLOWED) - present)}"
    assert all(len(reason) > 20 for reason in ALLOWED.values())


def test_the_scanner_sees_bare_raises_and_lets_peintre_errors_pass():
    text = ("class A:\n    def f(self, x):\n        if x:\n            raise ValueError('bad')\n"
            "        raise builtins.KeyError\n"
            "def g():\n    raise ConfigError('fine')\n")
    assert _bare_raises_in("m.py", text) == [("m.py", "A.f", "ValueError", 4), ("m.py", "A.f", "KeyError", 5)]


@pytest.mark.parametrize(
    "cls, builtin",
    [
        (ConfigError, ValueError),
        (ShapeError, ValueError),
        (UnknownNameError, ValueError),
        (UnknownNameError, KeyError),
        (OutOfRangeError, ValueError),
        (OutOfRangeError, IndexError),
        (ArgumentTypeError, TypeError),
        (SimulationDiverged, RuntimeError),
        (IntegrationFailed, RuntimeError),
        (ExperimentFailed, RuntimeError),
        (RenderFailed, RuntimeError),
    ],
)
def test_each_class_is_a_peintre_error_and_the_built_in(cls, builtin):
    assert issubclass(cls, PeintreError) and issubclass(cls, builtin)
    exc = cls("expected 4, got 3", source="f.toml", key="q0", value=[1, 2, 3]) if cls not in (
        SimulationDiverged, IntegrationFailed) else cls("expected 4, got 3")
    assert "expected 4, got 3" in str(exc)
    assert isinstance(pickle.loads(pickle.dumps(exc)), cls)


def test_located_errors_name_the_file_and_key_and_keep_the_value():
    exc = UnknownNameError("unknown key 'mas'", source="arm.toml", key="link[0].mas", value="mas")
    assert str(exc) == "arm.toml: link[0].mas: unknown key 'mas'"  # not KeyError's quoted repr
    assert (exc.source, exc.key, exc.value) == ("arm.toml", "link[0].mas", "mas")


# -- the same mistake, the same class, from every entry point --------------------------------------
ENTRY = {
    "forward_kinematics": lambda arm, q: peintre.forward_kinematics(arm, q),
    "jacobian": lambda arm, q: peintre.jacobian(arm, q),
    "mass_matrix": lambda arm, q: peintre.mass_matrix(arm, q),
    "inverse_dynamics": lambda arm, q: peintre.inverse_dynamics(arm, q, Z, Z),
    "forward_dynamics": lambda arm, q: peintre.forward_dynamics(arm, q, Z, Z),
    "symbolic_mass_matrix": lambda arm, q: peintre.symbolic.symbolic_mass_matrix(arm, q),
    "joint_inertia": lambda arm, q: joint_inertia(arm, q),
    "solve_ik": lambda arm, q: peintre.solve_ik(arm, [1.0, 0.5], q),
    "simulate": lambda arm, q: peintre.simulate(arm, q, None, 0.01),
    "simulate_kinematic": lambda arm, q: peintre.simulate_kinematic(arm, EndEffectorTask(CIRCLE), q),
    "simulate_batch": lambda arm, q: peintre.simulate_batch(arm, np.stack([q, q]), None, 0.01),
    "experiment ik-pinv": lambda arm, q: registry.get("ik-pinv").run(arm, q0=np.asarray(q).tolist(), duration=0.01),
    "experiment reg-pd": lambda arm, q: registry.get("reg-pd").run(arm, q0=np.asarray(q).tolist(), duration=0.01),
}
MISTAKES = {
    "a non-arm": (ArgumentTypeError, lambda f: f({"n": 4}, Z)),
    "a wrong-length joint vector": (ShapeError, lambda f: f(ARM, np.zeros(3))),
    "a NaN": (ShapeError, lambda f: f(ARM, np.array([0.0, math.nan, 0.0, 0.0]))),
}


@pytest.mark.parametrize("entry", list(ENTRY))
@pytest.mark.parametrize("mistake", list(MISTAKES))
def test_the_same_mistake_gets_the_same_class_everywhere(mistake, entry):
    cls, make = MISTAKES[mistake]
    with pytest.raises(PeintreError) as info:
        make(ENTRY[entry])
    assert type(info.value) is cls, f"{entry}: {type(info.value).__name__}: {info.value}"


@pytest.mark.parametrize(
    "call",
    [
        lambda: to_urdf("arm"),
        lambda: robot_to_toml({"n": 4}),
        lambda: Gains.from_frequency(10.0, arm="arm"),
        lambda: peintre.control.PD(Z, gains=object()).resolved_gains(ARM),
        lambda: peintre.simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Z + 0.1, resolver="pinv"),
        lambda: peintre.simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), "q4"], Z + 0.1),
        lambda: peintre.PseudoInverse(inverse=0.1),
        lambda: robot_from_toml(b"[[link]]\nlength = 1.0\nmass = 1.0\n"),
    ],
    ids=["to_urdf", "robot_to_toml", "Gains.from_frequency", "PD gains", "resolver", "task",
         "inverse", "robot text"],
)
def test_a_wrong_type_is_an_argument_type_error(call):
    with pytest.raises(ArgumentTypeError):
        call()


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: registry.get("ik-pinvv"), "did you mean ik-pinv"),
        (lambda: registry.get("ik-pinv").run(ARM, gian=1.0), "did you mean 'gain'"),
        (lambda: parse_study({"titel": "t"}), "did you mean 'title'"),
        (lambda: peintre.simulate(ARM, Z, None, 0.01, integrator="rk5"), "unknown integrator 'rk5'"),
        (lambda: Gains.preset("stiff"), "got 'stiff'"),
        (lambda: peintre.redundancy.make_resolver("pinvv"), "got 'pinvv'"),
        (lambda: Circle((0.5, 0.5), 0.5, 1.0, timing="cubicc"), "got 'cubicc'"),
        (lambda: robot_from_toml("[[link]]\nlength = 1.0\nmass = 1.0\nmas = 2.0\n"), "did you mean 'mass'"),
        (lambda: peintre.simulate(ARM, Z, None, 0.002)["nope"], "no series 'nope'"),
    ],
    ids=["experiment", "parameter", "study key", "integrator", "preset", "resolver", "timing", "robot key",
         "series"],
)
def test_an_unknown_name_is_an_unknown_name_error(call, words):
    with pytest.raises(UnknownNameError, match=words):
        call()


@pytest.mark.parametrize(
    "call",
    [
        lambda: registry.get("ik-pinv").run(ARM, gain=math.nan, duration=0.01),
        lambda: parse_study({"experiment": [{"name": "ik-pinv", "params": {"gain": math.nan}}]}),
        lambda: Gains.from_frequency(math.nan, inertia="unit"),
        lambda: ARM.with_payload(math.nan),
        lambda: robot_from_toml("[[link]]\nlength = 1.0\nmass = nan\n"),
    ],
    ids=["experiment gain", "study file", "omega", "payload", "robot file"],
)
def test_a_nan_scalar_is_a_shape_error_too(call):
    with pytest.raises(ShapeError):
        call()


@pytest.mark.parametrize(
    "call",
    [
        lambda: peintre.JointTask(7, 0.0).check(ARM),
        lambda: registry.get("ik-nullspace").run(ARM, band_joints=[0, 9], duration=0.01),
    ],
    ids=["joint task", "band joints"],
)
def test_a_joint_index_past_the_arm_is_out_of_range(call):
    with pytest.raises(OutOfRangeError, match="out of range|0..3"):
        call()
