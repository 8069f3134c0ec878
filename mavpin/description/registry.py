"""Where vehicle files are: bundled vehicles, example-robot-data, user paths.

* Bundled vehicles are the files of the data package ``mavpin_vehicles`` (the repository's
  top-level ``urdf/`` folder, installed under that name), found with :mod:`importlib.resources`;
  in a source checkout that is not installed, the ``urdf/`` folder next to the ``mavpin``
  package is used. A bundled vehicle ``NAME`` is ``NAME.toml`` (a sidecar) if present, else
  ``NAME.urdf``.
* ``erd:<path>`` names a file inside example-robot-data's ``robots/`` folder (sidecars use
  this for URDFs they cannot edit).
* Anything ending in ``.urdf``/``.toml``/``.xml`` or containing a path separator is a path.
"""
from __future__ import annotations

import importlib.resources
import os
import sys
from pathlib import Path

from .errors import VehicleFileNotFoundError

VEHICLE_SUFFIXES = (".urdf", ".toml")
ERD_PREFIX = "erd:"


def bundled_dir() -> Path | None:
    """The folder of bundled vehicle files, or ``None`` if it cannot be found."""
    try:
        root = importlib.resources.files("mavpin_vehicles")
        path = Path(str(root))
        if path.is_dir():
            return path
    except (ModuleNotFoundError, TypeError):
        pass
    path = Path(__file__).resolve().parents[2] / "urdf"
    return path if path.is_dir() else None


def list_vehicles() -> list[str]:
    """Names of the bundled vehicles (sorted), usable as ``load_vehicle(name)``."""
    d = bundled_dir()
    if d is None:
        return []
    return sorted({p.stem for p in d.iterdir() if p.suffix in VEHICLE_SUFFIXES and p.is_file()})


def bundled_file(name: str) -> Path:
    """The file of bundled vehicle ``name`` (``NAME.toml`` preferred over ``NAME.urdf``)."""
    d = bundled_dir()
    if d is not None:
        for suffix in (".toml", ".urdf"):
            p = d / f"{name}{suffix}"
            if p.is_file():
                return p
    known = list_vehicles()
    raise VehicleFileNotFoundError(
        None, None, name,
        f'"{name}" is neither a bundled vehicle nor an existing file; bundled vehicles: '
        f'{", ".join(known) or "none"} (or give a path to a .urdf or .toml file)')


def example_robot_data_dir() -> Path | None:
    """example-robot-data's ``robots/`` folder, or ``None`` if it is not installed."""
    candidates = []
    if os.environ.get("EXAMPLE_ROBOT_DATA_MODEL_DIR"):
        candidates.append(Path(os.environ["EXAMPLE_ROBOT_DATA_MODEL_DIR"]))
    try:  # the Python module exists in some distributions
        import example_robot_data  # type: ignore[import-not-found]

        candidates.append(Path(example_robot_data.getModelPath("iris_description/robots/iris.urdf"))
                          / "..")
    except Exception:  # noqa: BLE001 - optional module with varying API
        pass
    for entry in sys.path:
        candidates.append(Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots")
    for var in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "CONDA_PREFIX"):
        for entry in os.environ.get(var, "").split(os.pathsep):
            if entry:
                candidates.append(Path(entry) / "share" / "example-robot-data" / "robots")
    candidates.append(Path("/opt/openrobots/share/example-robot-data/robots"))
    for c in candidates:
        if c.is_dir() and (c / "iris_description").is_dir():
            return c.resolve()
    for c in candidates:
        if c.is_dir():
            return c.resolve()
    return None


def resolve_reference(ref: str, base: Path | None, referrer: Path | None, element: str | None) -> Path:
    """A file named in a vehicle file: ``erd:<path>`` or a path relative to ``base``."""
    if ref.startswith(ERD_PREFIX):
        erd = example_robot_data_dir()
        if erd is None:
            raise VehicleFileNotFoundError(referrer, element, ref,
                                           "example-robot-data is not installed (pip install "
                                           "example-robot-data), so 'erd:' paths cannot be resolved")
        path = erd / ref[len(ERD_PREFIX):]
    else:
        path = Path(ref).expanduser()
        if not path.is_absolute() and base is not None:
            path = base / path
    if not path.is_file():
        raise VehicleFileNotFoundError(referrer, element, ref,
                                       f'file "{path}" does not exist (relative paths are relative '
                                       "to the referring file; 'erd:' paths are inside "
                                       "example-robot-data's robots/ folder)")
    return path


def find_vehicle_file(name_or_path) -> tuple[Path, str]:
    """``(file, vehicle name)`` for a bundled name, an ``erd:`` path or a file path."""
    text = os.fspath(name_or_path)
    if text.startswith(ERD_PREFIX):
        path = resolve_reference(text, None, None, None)
        return path, path.stem
    looks_like_path = (isinstance(name_or_path, os.PathLike) or os.sep in text or "/" in text
                       or Path(text).suffix in (*VEHICLE_SUFFIXES, ".xml"))
    if looks_like_path:
        path = Path(text).expanduser()
        if not path.is_file():
            raise VehicleFileNotFoundError(path, None, text,
                                           f'vehicle file "{text}" does not exist; give a path to '
                                           "a .urdf or .toml file, or a bundled vehicle name: "
                                           f'{", ".join(list_vehicles()) or "none"}')
        return path, path.stem
    return bundled_file(text), text


__all__ = ["bundled_dir", "list_vehicles", "bundled_file", "example_robot_data_dir",
           "resolve_reference", "find_vehicle_file", "ERD_PREFIX"]
