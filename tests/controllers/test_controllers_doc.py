"""docs/controllers.md against the controller interface: its Python blocks run as written (imports included)
and their controllers meet ``controllers.check_interface`` and track; the members it says a class without the
base class needs are exactly the ones the interface asks for; its TOML block is the shipped example's."""

from __future__ import annotations

import inspect
import re
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import wmr_mj as wm
from controllers import Controller, check_interface
from controllers.interface import ControllerInterfaceError
from wmr_mj.engines.setup import build_closed_loop

REPO = Path(__file__).resolve().parents[2]
DOC = (REPO / "docs" / "controllers.md").read_text(encoding="utf-8")
SHORT = {"simulation.duration_s": 1.0, "design.n_points": 10}


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", DOC, re.S)


def _quiet_run(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", wm.WmrWarning)
        return wm.run(*args, **kwargs)


@pytest.fixture(scope="module")
def context():
    return build_closed_loop(wm.load_scenario("paper_circle", SHORT), emit_warnings=False).context


def test_every_python_block_runs_and_its_controllers_meet_the_interface(context):
    blocks = _blocks("python")
    assert blocks
    for i, code in enumerate(blocks):
        ns = {"__name__": f"controllers_doc_block_{i}"}
        exec(compile(code, f"docs/controllers.md, python block {i + 1}", "exec"), ns)  # a missing import fails here
        classes = [v for v in ns.values() if inspect.isclass(v) and issubclass(v, Controller) and v is not Controller]
        assert classes, f"python block {i + 1} defines no controller"
        for cls in classes:
            check_interface(cls(context))
            r = _quiet_run(wm.load_scenario("paper_circle", SHORT), controller=cls)
            assert r.metrics["analytic"]["completed"]


def test_the_computed_torque_block_is_the_shipped_example():
    """The block's ComputedTorque and docs/examples/computed_torque.py give the same run (==), which tracks the
    exact model to below a nanometre (the document: 5e-11 m over 50 s)."""
    ns = {"__name__": "controllers_doc_ct"}
    exec(_blocks("python")[0], ns)
    sc = wm.load_scenario("paper_circle", SHORT)
    doc = _quiet_run(sc, controller=ns["ComputedTorque"], controller_params={"omega_n_rad_s": 60.0})
    shipped = _quiet_run(sc, engine="analytic", controller=f"file:{REPO / 'docs/examples/computed_torque.py'}:"
                         "ComputedTorque", controller_params={"omega_n_rad_s": 60.0})
    a, b = doc.series["analytic"].to_pandas(), shipped.series["analytic"].to_pandas()
    assert list(a.columns) == list(b.columns) and np.array_equal(a.to_numpy(), b.to_numpy())
    assert doc.metrics["analytic"]["max_dist_m"] < 1e-9
    (toml,) = _blocks("toml")
    example = tomllib.loads((REPO / "docs" / "examples" / "computed_torque.toml").read_text())
    snippet = tomllib.loads(toml)["controller"]
    assert snippet["kind"] == example["controller"]["kind"] and snippet["params"] == example["controller"]["params"]


def _required_members() -> list[str]:
    """The members the document says a class that does not derive from Controller must have."""
    m = re.search(r"or have everything `controllers\.check_interface` asks for:(.*?); `linear_law\(\)`", DOC, re.S)
    assert m, "the sentence on the interface's members is gone from docs/controllers.md"
    text = m.group(1)
    while re.search(r"\([^()]*\)", text):  # without what the parentheses say of each (call signatures included)
        text = re.sub(r"\([^()]*\)", "", text)
    return re.findall(r"`(\w+)`", text)


def _duck(members: list[str]):
    """A class with exactly ``members`` of the interface: it commands the feedforward voltages (open loop)."""
    impl = {"voltage": lambda self, m: tuple(self._ctx.v_ff[m.k]), "reset": lambda self: None,
            "encoder_voltage": lambda self, k, q_r, q_l, w_r, w_l: tuple(self._ctx.v_ff[k]),
            "context": property(lambda self: self._ctx), "feedforward_v": property(lambda self: self._ctx.v_ff)}
    body = {k: v for k, v in impl.items() if k in members}
    body["__init__"] = lambda self, context: setattr(self, "_ctx", context)
    return type("Duck", (), body)


def test_the_members_the_document_names_are_what_the_interface_needs(context):
    members = _required_members()
    assert members == ["voltage", "reset", "encoder_voltage", "context", "feedforward_v"]
    check_interface(_duck(members)(context))  # enough
    for gone in members:  # and each one needed
        with pytest.raises(ControllerInterfaceError):
            check_interface(_duck([m for m in members if m != gone])(context))
    # such a class runs on both engines (no linear_law: the engines call it tick by tick)
    mod = type(sys)("controllers_doc_duck")
    mod.Duck = _duck(members)
    mod.Duck.__module__ = mod.__name__
    sys.modules[mod.__name__] = mod
    try:
        r = _quiet_run(wm.load_scenario("paper_circle", SHORT), engine="both", controller=mod.Duck)
    finally:
        del sys.modules[mod.__name__]
    for e in ("analytic", "mujoco"):
        s = r.series[e]
        assert r.metrics[e]["completed"]
        # the commands are the feedforward, exactly (it stays far below any supply limit: none is set)
        assert np.array_equal(s.voltage_r_v, s.voltage_ff_r_v) and np.array_equal(s.voltage_l_v, s.voltage_ff_l_v)
        assert abs(r.metrics[e]["max_abs_voltage_v"] - float(np.abs(context.v_ff[:len(s)]).max())) < 1e-9
