"""Bundled vehicles are found by name after a regular (non-editable) install too.

Builds a wheel of the project, unpacks it into a scratch folder that comes first on
``sys.path``, and loads a bundled vehicle from there in a fresh interpreter whose working
directory is outside the repository.
"""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_contains_and_finds_the_bundled_vehicles(tmp_path):
    wheel_dir = tmp_path / "wheel"
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                        "-w", str(wheel_dir), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    (wheel,) = wheel_dir.glob("mavpin-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    bundled = sorted(Path(n).name for n in names if n.startswith("mavpin_vehicles/"))
    assert "phantom2.urdf" in bundled and "iris.toml" in bundled, bundled
    assert "mavpin/aero/data/example_wing.csv" in names
    assert {f"optimal_control/scenes/{n}.toml" for n in ("window", "slalom", "room", "gates")} <= set(names)
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("import mavpin, mavpin_vehicles, sys;"
            "assert mavpin.__file__.startswith(sys.argv[1]), mavpin.__file__;"
            "v = mavpin.load_vehicle('phantom2');"
            "assert str(v.urdf_path).startswith(sys.argv[1]), v.urdf_path;"
            "print(len(mavpin.list_vehicles()), v.urdf_path)")
    env = dict(os.environ, PYTHONPATH=str(site))
    r = subprocess.run([sys.executable, "-c", code, str(site)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    n, path = r.stdout.split(maxsplit=1)
    assert int(n) >= 11
