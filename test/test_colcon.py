"""`colcon build` and `colcon test` of the package, on a clean copy in a fresh workspace.

The copy holds the work tree's files that git knows or would add (tracked, and untracked but
not ignored), so build outputs, ``.venv`` and caches stay out. colcon-core, colcon-ros and
colcon-python-setup-py come from PyPI (requirements.txt, test-only). The build must install
every console script to ``lib/mobmanip_planner/`` (what ``ros2 run`` looks for), the URDFs,
robot files, launch file and params YAML under ``share/mobmanip_planner/``; ``colcon test``
must run real tests (here: ``test/test_package.py`` through ``--pytest-args``, to keep the
suite short; the full suite is ``make test``) and report more than 0 of them, all passing.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = (
    "mobmanip-run",
    "mobmanip-planner",
    "mobmanip-plant",
    "mobmanip-scenario",
    "mobmanip-record",
    "mobmanip-replay",
    "mobmanip-plot",
    "mobmanip-sweep",
)
COLCON_PYTEST_ARGS = ["test/test_package.py"]

pytestmark = pytest.mark.slow


def _colcon() -> list[str]:
    exe = Path(sys.executable).with_name("colcon")
    if exe.is_file():
        return [str(exe)]
    if shutil.which("colcon"):
        return ["colcon"]
    pytest.skip("colcon is not installed (requirements.txt: colcon-core, colcon-ros, colcon-python-setup-py)")


def _env() -> dict[str, str]:
    env = {
        k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")
    }
    env.pop("PYTHONPATH", None)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def _run(cmd: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess:
    """``cmd`` run in ``cwd`` with the package's environment, its output captured as text."""
    return subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)


def _copy_sources(target: Path) -> None:
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        timeout=60,
    )
    if listed.returncode != 0:
        shutil.copytree(
            ROOT,
            target,
            ignore=shutil.ignore_patterns(
                ".venv", "build", "install", "log", ".git", "__pycache__", "out", "*.egg-info"
            ),
        )
        return
    for rel in filter(None, listed.stdout.decode().split("\0")):
        src = ROOT / rel
        if src.is_file():
            dst = target / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


#: colcon's extensions that the README's lines need beyond colcon-core, colcon-ros and
#: colcon-python-setup-py (all in colcon-common-extensions, which apt's Jazzy colcon installs):
#: ``--packages-select`` and ``install/setup.bash``
README_EXTENSIONS = {"colcon_package_selection": "colcon-package-selection", "colcon_bash": "colcon-bash"}


def _missing_extensions() -> list[str]:
    from importlib.metadata import PackageNotFoundError, distribution

    missing = []
    for dist in README_EXTENSIONS.values():
        try:
            distribution(dist)
        except PackageNotFoundError:
            missing.append(dist)
    return missing


def readme_build_line() -> str:
    """The README's colcon line (section "Using it with ROS 2"): ``colcon build ... && source ...``."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Using it with ROS 2") :]
    start = section.index("`colcon build") + 1
    return section[start : section.index("`", start)]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    colcon = _colcon()
    ws = tmp_path_factory.mktemp("colcon_ws")
    _copy_sources(ws / "src" / "mobmanip_planner")
    # the README's selection where colcon-package-selection is installed
    select = [] if _missing_extensions() else ["--packages-select", "mobmanip_planner"]
    build = _run([*colcon, "build", *select, "--event-handlers", "console_direct-"], ws, 600)
    assert build.returncode == 0, build.stdout[-4000:] + build.stderr[-4000:]
    return colcon, ws


def test_colcon_build_installs_every_command_the_urdfs_and_launch(workspace):
    _, ws = workspace
    prefix = ws / "install" / "mobmanip_planner"
    for command in COMMANDS:
        path = prefix / "lib" / "mobmanip_planner" / command
        assert path.is_file() and os.access(path, os.X_OK), f"lib/mobmanip_planner/{command} is missing"
    share = prefix / "share" / "mobmanip_planner"
    urdfs = sorted(p.name for p in (share / "urdf").glob("*.urdf"))
    assert "paper_robot.urdf" in urdfs, urdfs
    assert "<robot" in (share / "urdf" / "paper_robot.urdf").read_text()
    assert (share / "launch" / "mobmanip.launch.py").is_file()
    for name in ("params.yaml", "paper_scenario.yaml", "paper_robot.yaml"):
        assert (share / "config" / name).is_file(), name
    assert (share / "package.xml").is_file() and (share / "LICENSE").is_file()
    assert (
        ws
        / "install"
        / "mobmanip_planner"
        / "share"
        / "ament_index"
        / "resource_index"
        / "packages"
        / "mobmanip_planner"
    ).is_file()


def test_colcon_test_runs_the_package_tests(workspace):
    colcon, ws = workspace
    run = _run(
        [*colcon, "test", "--event-handlers", "console_direct-", "--pytest-args", *COLCON_PYTEST_ARGS],
        ws,
        900,
    )
    results = _run([*colcon, "test-result", "--all", "--verbose"], ws, 120)
    report = ws / "build" / "mobmanip_planner" / "pytest.xml"
    assert report.is_file(), run.stdout[-4000:] + run.stderr[-4000:]
    suite = ET.parse(report).getroot()
    suite = suite if suite.tag == "testsuite" else suite.find("testsuite")
    tests, failures, errors = (int(suite.get(k, 0)) for k in ("tests", "failures", "errors"))
    print(
        f"\ncolcon test: {tests} tests, {failures} failures, {errors} errors; {results.stdout.strip()[-200:]}"
    )
    assert tests > 0, "colcon test ran no tests"
    assert failures == 0 and errors == 0, results.stdout[-4000:]
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-4000:]


def test_the_readmes_colcon_lines_work_as_written(workspace):
    """``colcon build --packages-select mobmanip_planner && source install/setup.bash`` (README), in
    bash: the package then imports from the install space and ``ros2 run``'s prefix is set."""
    missing = _missing_extensions()
    if missing:
        pytest.skip(f"colcon lacks {', '.join(missing)} (requirements.txt; apt's colcon has them)")
    _, ws = workspace
    line = readme_build_line()
    assert line.startswith("colcon build --packages-select mobmanip_planner") and "setup.bash" in line, line
    check = (
        'python -c "import mobmanip_planner, os; print(mobmanip_planner.__file__); '
        "print(os.environ['AMENT_PREFIX_PATH'])\""
    )
    run = _run(["bash", "-c", f"{line} && {check}"], ws, 600)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-4000:]
    module, prefix = run.stdout.strip().splitlines()[-2:]
    assert module.startswith(str(ws / "install" / "mobmanip_planner")), module
    assert str(ws / "install" / "mobmanip_planner") in prefix.split(os.pathsep), prefix
    assert (ws / "install" / "setup.bash").is_file()
