"""The package's types (the stubs of the native module and the annotated Python layer,
PEP 561 `py.typed`) check a typed use of the whole public API with `mypy --strict`, and
catch a wrong one (one mypy run over both files)."""

import pathlib
import shutil
import subprocess
import sys

import pytest

pytest.importorskip("mypy")

HERE = pathlib.Path(__file__).parent / "typing"

BAD = """\
import deadzone
import deadzone.control
n: int = deadzone.analyze('flex')[0].verdict
deadzone.montecarlo('mc.toml', runs='ten')
deadzone.Controller([1.0], [1.0]).step([0.0], [0.0], 1.0, 0.0, 0.0)
s: str = deadzone.control.controller('main').dt
"""


@pytest.fixture(scope="module")
def mypy_output(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mypy")
    shutil.copy(HERE / "usage.py", tmp / "usage.py")
    (tmp / "bad.py").write_text(BAD)
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir",
         str(tmp / "cache"), "usage.py", "bad.py"],
        capture_output=True, text=True, cwd=tmp,
    )
    return r.stdout + r.stderr


def test_a_typed_use_of_the_public_api_passes_mypy_strict(mypy_output):
    assert "bad.py:3:" in mypy_output, "mypy did not check the files: " + mypy_output
    assert "usage.py" not in mypy_output, mypy_output


def test_a_wrong_use_is_a_type_error(mypy_output):
    # A str verdict into an int, a str for runs, a step without ts, the controller's float
    # sample time into a str (it would pass if controller() returned Any).
    for line in (3, 4, 5, 6):
        assert f"bad.py:{line}:" in mypy_output, mypy_output
