"""Importers: vehicles described in other tools' formats → mavpin vehicle files.

One module per source format, one common module for the mapping report and the writers:

* :mod:`.pybullet_drones` — gym-pybullet-drones URDFs (``<properties kf= km= ...>``);
* :mod:`.gazebo` — Gazebo motor-model plugins in PX4 SDF models and in RotorS URDFs;
* :mod:`.xacro` — a small xacro expander for RotorS-style ``.xacro`` files (then :mod:`.gazebo`);
* :mod:`.eagle_mpc` — eagle_mpc platform YAML files (with the vehicle's URDF);
* :mod:`.report` — :class:`~.report.ImportReport` (mapped / missing / not mapped) and writers.

:func:`import_vehicle` reads a source and writes a sidecar TOML (``.toml``: beside the source
URDF, or beside a generated URDF of the same stem) or a URDF with mavpin elements (``.urdf``).
Unit and sign conventions per format: ``docs/importers.md``.
"""
from __future__ import annotations

import os
from pathlib import Path

from ..description.errors import VehicleFormatError
from .report import ImportReport, Imported, sidecar_text, urdf_text

FORMATS = ("pybullet-drones", "sdf", "gazebo-urdf", "xacro", "eagle-mpc")
"""Source formats, as named by ``mavpin import --format``."""


def detect_format(path: Path) -> str:
    """The format of ``path`` from its name and, for XML, its root element and content."""
    from . import gazebo, pybullet_drones
    from .report import parse_xml_any

    path = Path(path)
    name = path.name.lower()
    if name.endswith((".yaml", ".yml")):
        return "eagle-mpc"
    if name.endswith(".xacro"):
        return "xacro"
    if name.endswith((".sdf", ".sdf.jinja")):
        return "sdf"
    root = parse_xml_any(path, ("robot", "sdf"), "URDF or SDF file")
    if root.tag == "sdf":
        return "sdf"
    if pybullet_drones.looks_like(root):
        return "pybullet-drones"
    from .xacro import _is_xacro
    if any(_is_xacro(el) for el in root.iter()):
        return "xacro"
    if gazebo.looks_like_urdf(root):
        return "gazebo-urdf"
    raise VehicleFormatError(path, "<robot>", None,
                             "no format to import found: neither a gym-pybullet-drones <properties> element "
                             "nor a Gazebo motor-model plugin nor xacro elements; formats: "
                             + ", ".join(FORMATS))


def read_source(path, fmt: str | None = None, *, drone_model: str | None = None, urdf=None,
                xacro_args: dict | None = None) -> Imported:
    """Import ``path`` (format ``fmt``, default :func:`detect_format`) without writing anything."""
    from . import eagle_mpc, gazebo, pybullet_drones, xacro

    path = Path(path)
    if not path.is_file():
        from ..description.errors import VehicleFileNotFoundError
        raise VehicleFileNotFoundError(path, None, str(path),
                                       f'file "{path}" does not exist; give the file to import')
    fmt = fmt or detect_format(path)
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; one of {', '.join(FORMATS)}")
    if fmt != "eagle-mpc" and urdf is not None:
        raise VehicleFormatError(path, "--urdf", str(urdf), f"--urdf is for eagle_mpc platform files; a "
                                 f"{fmt} file has its own geometry")
    if fmt == "pybullet-drones":
        return pybullet_drones.import_file(path, drone_model=drone_model)
    if drone_model is not None:
        raise VehicleFormatError(path, "--drone-model", drone_model,
                                 "--drone-model is for gym-pybullet-drones URDFs only")
    if fmt == "sdf":
        return gazebo.import_sdf(path)
    if fmt == "gazebo-urdf":
        return gazebo.import_urdf(path)
    if fmt == "xacro":
        root, notes = xacro.expand(path, xacro_args)
        imp = gazebo.import_urdf_root(path, root, "xacro with Gazebo motor-model plugins (expanded by mavpin)",
                                      path.parent, None)
        imp.report.notes[:0] = notes
        return imp
    return eagle_mpc.import_file(path, urdf=urdf)


def write(imp: Imported, out) -> list[Path]:
    """Write ``imp`` to ``out`` (``.toml``: sidecar, plus ``<stem>.urdf`` beside it when the URDF
    is generated; ``.urdf``: URDF with mavpin elements). Returns the written files."""
    out = Path(out)
    source = imp.report.source.resolve()
    if out.suffix not in (".toml", ".urdf"):
        raise VehicleFormatError(None, "-o", str(out), f"the output must end in .toml (sidecar) or .urdf "
                                 f"(URDF with mavpin elements), not {out.suffix or '(none)'!r}")
    written = []
    if out.suffix == ".urdf":
        targets = [out]
    elif imp.urdf_path is None:
        targets = [out.with_suffix(".urdf"), out]
    else:
        targets = [out]
    for t in targets:
        if t.resolve() == source or (imp.urdf_path is not None and t.resolve() == Path(imp.urdf_path).resolve()):
            raise VehicleFormatError(None, "-o", str(out), f"writing {t.name} would overwrite the source "
                                     "file; choose another output name")
    if out.suffix == ".urdf":
        out.write_text(urdf_text(imp, out), encoding="utf-8")
        return [out]
    if imp.urdf_path is None:
        generated = out.with_suffix(".urdf")
        generated.write_text(urdf_text(imp, generated, extension=False), encoding="utf-8")
        written.append(generated)
        ref = generated.name
    else:
        ref = imp.urdf_ref or os.path.relpath(Path(imp.urdf_path).resolve(), out.parent.resolve())
    out.write_text(sidecar_text(imp, ref.replace(os.sep, "/")), encoding="utf-8")
    return written + [out]


def import_vehicle(path, out, fmt: str | None = None, **options) -> tuple[Imported, list[Path]]:
    """Import ``path`` and write ``out`` (see :func:`write`); ``options``: ``drone_model``
    (gym-pybullet-drones), ``urdf`` (eagle_mpc), ``xacro_args`` (xacro). The written vehicle is
    loaded with :func:`mavpin.load_vehicle` before returning; if it does not load, the written
    files are removed and the loader's error is raised."""
    from ..description.loader import load_vehicle

    imp = read_source(path, fmt, **options)
    files = write(imp, out)
    try:
        load_vehicle(files[-1])
    except VehicleFormatError:
        for f in files:
            Path(f).unlink(missing_ok=True)
        raise
    return imp, files


__all__ = ["FORMATS", "detect_format", "read_source", "write", "import_vehicle", "ImportReport", "Imported"]
