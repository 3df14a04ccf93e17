"""The codebase stays `ruff check` and `ruff format` clean and keeps its import rules
(config in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.procs import REPO


def test_ruff_check_and_format_are_clean():
    for args in (["check", "."], ["format", "--check", "."]):
        out = subprocess.run(
            [sys.executable, "-m", "ruff", *args], cwd=REPO, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stdout + out.stderr


def test_the_import_rules_hold():
    # pyproject's tool.importlinter contracts; checked by hand to fail when core imports a
    # service or zenoh
    lint = Path(sys.executable).parent / "lint-imports"
    out = subprocess.run([str(lint)], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 broken" in out.stdout


def _lint_with(tmp_path: Path, module: str, line: str) -> subprocess.CompletedProcess:
    """lint-imports over a copy of the tree with ``line`` planted at the top of ``module``."""
    import shutil

    for package in ("afford", "bus_schema", "core", "services", "sim"):
        shutil.copytree(
            REPO / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__")
        )
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / (module.replace(".", "/") + ".py")
    target.write_text(line + "\n" + target.read_text())
    lint = Path(sys.executable).parent / "lint-imports"
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(tmp_path)}
    return subprocess.run(
        [str(lint), "--no-cache"], cwd=tmp_path, capture_output=True, text=True, env=env
    )


@pytest.mark.parametrize(
    "module, line, contract, chain",
    [
        (  # a service importing another's module
            "services.planner.plan",
            "import services.concept.som  # noqa",
            "no service imports another",
            "services.planner.plan -> services.concept.som",
        ),
        (  # the CLI reaching into a service's handlers
            "afford.experiment.demo",
            "import services.planner.service  # noqa",
            "the CLI reaches a service only over the bus",
            "afford.experiment.demo -> services.planner.service",
        ),
        (  # a bus tool reaching up into the experiment's commands
            "afford.bus.hz",
            "import afford.experiment.collect  # noqa",
            "the CLI's rooms are layered",
            "afford.bus.hz -> afford.experiment.collect",
        ),
        (  # the report reading a service's model from its module, not over the bus
            "afford.report.words",
            "import services.concept.som  # noqa",
            "the report reads the services' results over the bus",
            "afford.report.words -> services.concept.som",
        ),
        (  # the simulation reaching up into the CLI
            "sim.world",
            "import afford.bus.hz  # noqa",
            "core, bus_schema and sim import no service and no CLI",
            "sim.world -> afford.bus.hz",
        ),
        (  # the neutral simulation calling an engine's package past the seam
            "sim.behaviors",
            "import pybullet  # noqa",
            "the neutral sim imports no engine",
            "sim.behaviors -> pybullet",
        ),
        (  # one engine borrowing another's code
            "sim.engines.mujoco.engine",
            "import sim.engines.pybullet.bodies  # noqa",
            "one engine imports no other",
            "sim.engines.mujoco.engine -> sim.engines.pybullet.bodies",
        ),
        (  # the shared maths opening the bus
            "core.matching",
            "import zenoh  # noqa",
            "core is bus-free",
            "core.matching -> zenoh",
        ),
    ],
)
def test_the_import_rules_fail_on_a_planted_violation(tmp_path, module, line, contract, chain):
    out = _lint_with(tmp_path, module, line)
    assert out.returncode != 0, out.stdout + out.stderr
    broken = out.stdout.split(contract)[1].split("\n")[0:3]
    assert any("BROKEN" in part for part in broken), out.stdout
    assert chain in out.stdout


def lock() -> dict[str, str]:
    """constraints.txt (the lock scripts/setup.sh installs from): name -> pinned version."""
    pins = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, pin = line.partition("==")
            assert pin, f"constraints.txt: {line!r} is not pinned (name==version)"
            pins[name.lower().replace("_", "-")] = pin
    return pins


def test_the_environment_is_the_lock_and_the_report_names_it():
    """Every package of the lock is installed at its pinned version (a set-up that
    ignored the lock, or a lock not refreshed with ./scripts/lock.sh after pyproject
    changed, fails here), and every package the report's provenance names is pinned."""
    from importlib.metadata import PackageNotFoundError, version

    from afford.report.provenance import PACKAGES

    pins = lock()
    assert {"pybullet", "scikit-learn", "numpy", "scipy", "eclipse-zenoh"} <= set(pins)
    wrong = {}
    for name, pin in pins.items():
        try:
            found = version(name)
        except PackageNotFoundError:
            found = "not installed"
        if found != pin:
            wrong[name] = (pin, found)
    assert not wrong, f"installed versions differ from constraints.txt (pinned, found): {wrong}"
    assert set(PACKAGES) - {"afford"} <= set(pins)  # the provenance's are all locked


#: the bounds on size the code keeps (outside tests): a module a reader takes in whole, a
#: function that fits a screen
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 400, 80


def _sources():
    for folder in ("afford", "bus_schema", "core", "services", "sim", "benchmarks", "scripts"):
        yield from sorted((REPO / folder).rglob("*.py"))


def test_no_module_over_400_lines_and_no_function_over_80():
    import ast

    long_modules, long_functions = [], []
    for path in _sources():
        text = path.read_text()
        name = path.relative_to(REPO)
        if len(text.splitlines()) > MAX_MODULE_LINES:
            long_modules.append(f"{name}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long_functions.append(f"{name}:{node.lineno} {node.name}: {lines} lines")
    assert not long_modules and not long_functions, "\n".join(long_modules + long_functions)


def test_no_typed_reply_is_turned_back_into_a_dict():
    """In services/ and afford/ a typed message is read by attribute: ``to_builtins`` only
    inside a ``json.dumps`` (JSON printed or written), never to index a reply by key."""
    import ast

    def is_call(node: ast.AST, name: str) -> bool:
        if not isinstance(node, ast.Call):
            return False
        func = node.func
        return (isinstance(func, ast.Attribute) and func.attr == name) or (
            isinstance(func, ast.Name) and func.id == name
        )

    found, bad = 0, []
    for folder in ("afford", "services"):
        for path in sorted((REPO / folder).rglob("*.py")):
            tree = ast.parse(path.read_text())
            inside_dumps = set()
            for node in ast.walk(tree):
                if is_call(node, "dumps"):
                    inside_dumps |= {id(n) for n in ast.walk(node)}
            for node in ast.walk(tree):
                if is_call(node, "to_builtins"):
                    found += 1
                    if id(node) not in inside_dumps:
                        bad.append(f"{path.relative_to(REPO)}:{node.lineno}")
    assert found > 0  # the check sees the JSON printers' calls
    assert not bad, "to_builtins outside json.dumps: " + ", ".join(bad)


#: top-level names defined in two modules on purpose, and why (none now: each was renamed
#: for its room; a name added here says why two things share it)
SAME_NAME_ALLOWED: dict[str, str] = {}


def _defined_twice(paths, root: Path = REPO) -> dict[str, list[str]]:
    """Top-level class names (and type aliases of the form ``Name = A | B``) defined in
    more than one module of ``paths``, with the modules."""
    import ast
    from collections import defaultdict

    where = defaultdict(list)
    for path in paths:
        for node in ast.parse(path.read_text()).body:
            names = []
            if isinstance(node, ast.ClassDef):
                names = [node.name]
            elif isinstance(node, ast.Assign) and isinstance(node.value, ast.BinOp):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            for name in names:
                where[name].append(str(path.relative_to(root)))
    return {n: ms for n, ms in where.items() if len(set(ms)) > 1}


def test_no_class_name_is_defined_twice_for_two_things():
    twice = _defined_twice(_sources())
    assert set(twice) <= set(SAME_NAME_ALLOWED), {
        n: ms for n, ms in twice.items() if n not in SAME_NAME_ALLOWED
    }
    assert set(SAME_NAME_ALLOWED) <= set(twice)  # the allow-list holds no stale name


def test_a_class_defined_twice_is_found(tmp_path):
    first, second, third = (tmp_path / f"{n}.py" for n in "abc")
    first.write_text("class Planted:\n    pass\n\n\nclass Alone:\n    pass\n")
    second.write_text("Planted = int | str\n")
    third.write_text("def Planted():\n    pass\n")  # a function: not a class
    assert _defined_twice([first, second, third], tmp_path) == {"Planted": ["a.py", "b.py"]}


def test_an_error_code_with_its_own_exception_is_raised_by_it():
    """``NotReady(...)``, not ``RequestError(..., code="not_ready")``: each code that has an
    exception of its own (``bus_schema.errors``) is raised through it."""
    import ast

    from bus_schema import errors

    own = {
        cls.code
        for cls in vars(errors).values()
        if isinstance(cls, type) and issubclass(cls, errors.RequestError)
        if cls is not errors.RequestError
    }
    assert {"not_ready", "not_found", "bad_request"} <= own
    by_hand = []
    for path in _sources():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "RequestError":
                for kw in node.keywords:
                    if kw.arg == "code" and isinstance(kw.value, ast.Constant):
                        if kw.value.value in own:
                            by_hand.append(f"{path.relative_to(REPO)}:{node.lineno}")
    assert not by_hand, by_hand
