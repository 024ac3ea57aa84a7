"""Packaging checks: package.xml, setup.py's entry points and data files, and a ROS-free core.

The planning core (mobmanip_planner/core/**) and the recorder (mobmanip_planner/recording)
must import without rclpy or any generated *_msgs package, so that the offline runner,
the tests and the benchmarks work without a ROS installation. That check runs in a child
interpreter: this one may already hold rclpy from other tests.
"""

from __future__ import annotations

import ast
import json
import os
import re
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "mobmanip_planner"
CONTRACT = ROOT.parent / "shared" / "CONTRACT.md"  # CI lays shared/ beside the clone

# CONTRACT.md, "Command-line entry points": command -> module:function.
CONSOLE_SCRIPTS = {
    "mobmanip-run": "mobmanip_planner.run:main",
    "mobmanip-planner": "mobmanip_planner.ros.planner_node:main",
    "mobmanip-plant": "mobmanip_planner.ros.plant_node:main",
    "mobmanip-scenario": "mobmanip_planner.ros.scenario_node:main",
    "mobmanip-record": "mobmanip_planner.ros.record_node:main",
    "mobmanip-replay": "mobmanip_planner.ros.replay_node:main",
    "mobmanip-plot": "mobmanip_planner.plot:main",
    "mobmanip-sweep": "mobmanip_planner.sweep:main",  # named in the contract's 2026-12-20 section
}
#: commands the contract names outside its command table
CONTRACT_EXTRA_COMMANDS = {"mobmanip-sweep"}
EMAIL = re.compile(r"^[A-Za-z0-9._%+-]+@[A-Za-z0-9-]+(\.[A-Za-z0-9-]+)*\.[A-Za-z]{2,}$")


# --- package.xml ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def package():
    from catkin_pkg.package import parse_package

    return parse_package(str(ROOT / "package.xml"))  # validates; raises InvalidPackage


def test_package_xml_is_valid_format3_ament_python(package):
    assert package.name == "mobmanip_planner"
    assert package.package_format == 3
    assert package.version == "0.1.0"
    assert package.get_build_type() == "ament_python"
    assert [str(lic) for lic in package.licenses] == ["Apache-2.0"]
    assert package.maintainers, "package.xml needs a maintainer"
    for m in package.maintainers:
        assert m.email and EMAIL.match(m.email), f"maintainer e-mail {m.email!r} is not valid"


#: top-level import -> its rosdep key (None: pip only, named in a package.xml comment; "test": a test key)
IMPORT_KEYS = {
    "rclpy": "rclpy",
    "rcl_interfaces": "rcl_interfaces",
    "builtin_interfaces": "builtin_interfaces",
    "ament_index_python": "ament_index_python",
    "std_msgs": "std_msgs",
    "sensor_msgs": "sensor_msgs",
    "geometry_msgs": "geometry_msgs",
    "nav_msgs": "nav_msgs",
    "visualization_msgs": "visualization_msgs",
    "diagnostic_msgs": "diagnostic_msgs",
    "tf2_msgs": "tf2_msgs",
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "casadi": "casadi-pip",
    "mcap": "mcap-ros2-support",
    "mcap_ros2": "mcap-ros2-support",
    "rosbags": "python3-rosbags-pip",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "trimesh": "python3-trimesh",
    "ompl": "ompl",
    "toppra": "python3-toppra-pip",
    "adam": None,
    "mujoco": None,
    "ray": None,
    "launch": None,
    "launch_ros": None,
}


def _third_party_imports() -> set[str]:
    """Top-level modules imported anywhere in the package that are neither stdlib nor the package."""
    names = set()
    for path in PKG.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {
        n for n in names if n not in sys.stdlib_module_names and n not in ("mobmanip_planner", "__future__")
    }


def test_package_xml_declares_every_imported_dependency(package):
    """Each module the code imports has a rosdep key in package.xml (or is named as pip-only)."""
    declared = {d.name for d in package.exec_depends} | {d.name for d in package.test_depends}
    text = (ROOT / "package.xml").read_text(encoding="utf-8")
    imported = _third_party_imports()
    unknown = sorted(imported - set(IMPORT_KEYS))
    assert not unknown, (
        f"imports without a known rosdep key: {unknown} (add them to IMPORT_KEYS and package.xml)"
    )
    for module in sorted(imported):
        key = IMPORT_KEYS[module]
        if key is None:
            continue
        assert key in declared, f"package.xml lacks the rosdep key {key!r} for `import {module}`"
    for pip_only in ("adam-robotics", "yourdfpy", "mujoco", "colcon-core", "ray"):
        assert pip_only in text, f"package.xml should name the pip-only dependency {pip_only} in a comment"
    for key in (
        "casadi-pip",
        "mcap-ros2-support",
        "python3-rosbags-pip",
        "python3-matplotlib",
        "python3-tqdm",
        "rcl_interfaces",
        "builtin_interfaces",
        "ament_index_python",
        "nav_msgs",
        "tf2_msgs",
    ):
        assert key in declared, key
    assert "python3-pytest" in {d.name for d in package.test_depends}


def test_license_file_matches_the_declared_licence(package):
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION" in text
    assert [str(lic) for lic in package.licenses] == ["Apache-2.0"]
    assert package.maintainers[0].name == "Mobmanip Planner Maintainers"
    assert "example" not in package.maintainers[0].email


# --- setup.py ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def setup_kwargs():
    """The keyword arguments setup.py passes to setuptools.setup (captured, not run)."""
    import setuptools

    captured: dict = {}
    real = setuptools.setup
    setuptools.setup = lambda **kw: captured.update(kw)
    cwd = os.getcwd()
    try:
        os.chdir(ROOT)
        runpy.run_path(str(ROOT / "setup.py"), run_name="__main__")
    finally:
        setuptools.setup = real
        os.chdir(cwd)
    return captured


def _scripts(kwargs) -> dict[str, str]:
    out = {}
    for spec in kwargs["entry_points"]["console_scripts"]:
        name, target = (s.strip() for s in spec.split("=", 1))
        out[name] = target.replace(" ", "")
    return out


def test_setup_declares_the_test_dependency_and_the_same_maintainer(setup_kwargs, package):
    """`colcon test` runs pytest only for a package that declares it."""
    assert "pytest" in setup_kwargs["extras_require"]["test"]
    assert setup_kwargs["license"] == "Apache-2.0"
    assert setup_kwargs["maintainer_email"] == package.maintainers[0].email
    assert setup_kwargs["maintainer"] == package.maintainers[0].name


def test_console_scripts_match_contract(setup_kwargs):
    assert _scripts(setup_kwargs) == CONSOLE_SCRIPTS
    if CONTRACT.is_file():
        text = CONTRACT.read_text(encoding="utf-8")
        section = text.split("## Command-line entry points", 1)[1].split("\n## ", 1)[0]
        commands = set(re.findall(r"^\|\s*`(mobmanip-[\w-]+)`\s*\|", section, flags=re.M))
        assert commands == set(CONSOLE_SCRIPTS) - CONTRACT_EXTRA_COMMANDS, (
            "CONTRACT.md's command table and setup.py differ"
        )
        for command in CONTRACT_EXTRA_COMMANDS:
            assert f"`{command}`" in text, f"CONTRACT.md does not name {command}"


def test_installed_entry_points_are_current(setup_kwargs):
    """A stale editable install (setup.py changed, `make venv` not re-run) shows up here."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        dist = distribution("mobmanip_planner")
    except PackageNotFoundError:
        pytest.skip("mobmanip_planner is not installed in this interpreter (run `make venv`)")
    installed = {
        ep.name: ep.value.replace(" ", "") for ep in dist.entry_points if ep.group == "console_scripts"
    }
    assert installed == _scripts(setup_kwargs)


@pytest.mark.parametrize("command", sorted(CONSOLE_SCRIPTS))
def test_entry_point_targets_exist(command):
    """Each target module exists, defines main() and runs as `python -m` (read, not imported)."""
    module, func = CONSOLE_SCRIPTS[command].split(":")
    path = ROOT.joinpath(*module.split(".")).with_suffix(".py")
    assert path.is_file(), f"{command}: {path.relative_to(ROOT)} does not exist"
    for parent in path.relative_to(ROOT).parents:
        if parent != Path("."):
            assert (ROOT / parent / "__init__.py").is_file(), f"{command}: {parent}/__init__.py missing"
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    assert any(isinstance(n, ast.FunctionDef) and n.name == func for n in tree.body), (
        f"{module} has no {func}()"
    )
    guards = [
        n
        for n in tree.body
        if isinstance(n, ast.If) and "__main__" in ast.unparse(n.test) and "__name__" in ast.unparse(n.test)
    ]
    assert guards, f"{module} lacks `if __name__ == '__main__':` (contract: also `python -m {module}`)"


def test_setup_installs_packages_and_data_files(setup_kwargs):
    packages = set(setup_kwargs["packages"])
    expected = {
        ".".join(p.relative_to(ROOT).parts)
        for p in (PKG, *(d.parent for d in PKG.rglob("__init__.py")))
        if "__pycache__" not in p.parts
    }
    assert expected <= packages, f"find_packages misses {sorted(expected - packages)}"
    assert not any(p == "test" or p.startswith("test.") for p in packages)

    data = {dest: list(srcs) for dest, srcs in setup_kwargs["data_files"]}
    assert data["share/ament_index/resource_index/packages"] == ["resource/mobmanip_planner"]
    assert (ROOT / "resource" / "mobmanip_planner").is_file()
    assert "package.xml" in data["share/mobmanip_planner"]
    assert "LICENSE" in data["share/mobmanip_planner"]
    for folder, pattern in (
        ("config", "*.yaml"),
        ("config/robots", "*.yaml"),
        ("urdf", "*.urdf"),
        ("launch", "*.py"),
        ("msg_docs", "*.md"),
        ("bags", "*"),
    ):
        want = sorted(str(p.relative_to(ROOT)) for p in (ROOT / folder).glob(pattern) if p.is_file())
        assert sorted(data[f"share/mobmanip_planner/{folder}"]) == want, folder
    assert data["share/mobmanip_planner/msg_docs"], "msg_docs/*.md should ship with the package"
    assert data["share/mobmanip_planner/urdf"] and data["share/mobmanip_planner/launch"]
    assert "config/params.yaml" in data["share/mobmanip_planner/config"]


def test_launch_file_starts_plant_planner_scenario_and_optional_recorder():
    """Read, not run (``launch`` is not required): the four executables, and nothing imports it."""
    text = (ROOT / "launch" / "mobmanip.launch.py").read_text(encoding="utf-8")
    ast.parse(text)
    for executable in ("mobmanip-plant", "mobmanip-planner", "mobmanip-scenario", "mobmanip-record"):
        assert f'executable="{executable}"' in text, executable
    assert "IfCondition" in text and "PushRosNamespace" in text
    for path in PKG.rglob("*.py"):
        assert "launch_ros" not in path.read_text(encoding="utf-8"), f"{path} needs launch_ros"


# --- the ROS-free core ---------------------------------------------------------------------
_CHILD = r"""
import importlib, json, re, sys, traceback
FORBIDDEN = re.compile(r"^(rclpy|rcl_interfaces|builtin_interfaces|rosidl_\w+|\w+_msgs)$")
def leaked():
    return {m for m in sys.modules if FORBIDDEN.match(m.split(".")[0])}
base = leaked()
errors, leaks = {}, {}
for name in json.loads(sys.argv[1]):
    before = leaked()
    try:
        importlib.import_module(name)
    except BaseException:
        errors[name] = traceback.format_exc(limit=3)
    new = sorted(leaked() - before)
    if new:
        leaks[name] = sorted({m.split(".")[0] for m in new})
print(json.dumps({"base": sorted(base), "errors": errors, "leaks": leaks}))
"""


def _modules_under(*folders: Path) -> list[str]:
    names = []
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            names.append(".".join(parts))
    return names


@pytest.fixture(scope="module")
def ros_free_import():
    modules = _modules_under(PKG / "core", PKG / "recording")
    assert "mobmanip_planner.core" in modules
    env = {
        k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")
    }
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps(modules)],
        cwd=str(ROOT),
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return modules, json.loads(proc.stdout.strip().splitlines()[-1])


def test_core_and_recording_modules_import(ros_free_import):
    _, result = ros_free_import
    assert not result["errors"], "\n".join(f"{k}:\n{v}" for k, v in result["errors"].items())


def test_core_and_recording_do_not_import_ros(ros_free_import):
    modules, result = ros_free_import
    assert result["base"] == [], f"the bare interpreter already holds {result['base']}"
    assert result["leaks"] == {}, (
        f"ROS modules imported by: {result['leaks']} (checked {len(modules)} modules)"
    )
