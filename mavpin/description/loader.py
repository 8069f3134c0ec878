"""``load_vehicle``: vehicle file → validated, immutable :class:`~.vehicle.Vehicle`.

Pipeline (each step in its own module; nothing is half-loaded — every check runs before
the Vehicle is built, and the first problem is raised as a ``VehicleFormatError``):

1. :mod:`.registry` finds the file (bundled name, ``erd:`` path, or path);
2. :mod:`.sidecar` reads a TOML sidecar, if any, and the URDF it names;
3. :mod:`.xml_extension` parses the URDF securely and extracts the mavpin elements;
4. :mod:`.urdf_tree` and :mod:`.validate` check the URDF part;
5. :mod:`.extension` checks the mavpin part against the URDF;
6. :mod:`.resolve` builds the Pinocchio model (rotor mode of thesis Table 3.1) and binds
   rotors, wings and drag to joint ids, placements and added frames.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import VehicleFileNotFoundError, VehicleFormatError
from .extension import read_extension
from .limits import MAX_URDF_BYTES, read_bounded
from .registry import find_vehicle_file
from .resolve import (ROTOR_MODES, build_model, joint_infos, resolve_body_drag, resolve_rotors,
                      resolve_wings)
from .sidecar import read_sidecar
from .types import frozen_array
from .urdf_tree import read_urdf_tree
from .validate import validate_urdf
from .vehicle import Vehicle
from .xml_extension import decode_xml, extract_extension, parse_xml


def load_vehicle(name_or_path, *, rotors: str = "bodies", drag: bool = True,
                 sidecar: str | os.PathLike | None = None) -> Vehicle:
    """Load a vehicle.

    Parameters
    ----------
    name_or_path : a bundled vehicle name (see :func:`list_vehicles`), a path to a ``.urdf``
        file with mavpin elements or to a sidecar ``.toml`` file, or ``"erd:<path>"`` (a file in
        example-robot-data's ``robots/`` folder).
    rotors : rotor bodies per thesis Table 3.1: ``"bodies"`` (rotor joints are joints of the
        model), ``"lumped"`` (locked at angle 0, inertia merged into the parent) or
        ``"ignored"`` (locked, mass and inertia removed). Massless rotors are unaffected.
    drag : whether body drag and wing aerodynamics are to be applied (stored as
        :attr:`Vehicle.drag`; the drag and wing data are loaded and validated either way).
    sidecar : a sidecar TOML to apply to the URDF ``name_or_path`` (which must then have no
        mavpin elements); its ``urdf`` key, if present, must name the same file.

    Raises
    ------
    VehicleFormatError : anything wrong with the files (message names file, element, value).
    ValueError : an invalid ``rotors`` option.
    """
    if rotors not in ROTOR_MODES:
        raise ValueError(f"rotors={rotors!r} must be one of {', '.join(map(repr, ROTOR_MODES))} "
                         "(thesis Table 3.1)")
    if not isinstance(drag, (bool, np.bool_)):
        raise ValueError(f"drag={drag!r} must be True or False (apply body drag and wing aerodynamics)")
    source, name = find_vehicle_file(name_or_path)
    sc = None
    if source.suffix == ".toml":
        if sidecar is not None:
            raise ValueError(f"{source.name} is already a sidecar; do not pass sidecar= as well")
        sc = read_sidecar(source)
        if sc.urdf is None:
            raise VehicleFormatError(source, "key urdf", None,
                                     'a sidecar needs urdf = "erd:<path>" or a path relative to it')
        urdf_path, name = sc.urdf, sc.name
    else:
        urdf_path = source
        if sidecar is not None:
            if not Path(sidecar).is_file():
                raise VehicleFileNotFoundError(None, "load_vehicle(sidecar=...)", str(sidecar),
                                               f'sidecar file "{sidecar}" does not exist; give the '
                                               "path of a .toml file")
            sc = read_sidecar(Path(sidecar))
            if sc.urdf is not None and sc.urdf.resolve() != urdf_path.resolve():
                raise VehicleFormatError(sc.file, "key urdf", str(sc.urdf),
                                         f"the sidecar names {sc.urdf}, but it is applied to "
                                         f"{urdf_path}; remove the urdf key or make them agree")
    text = decode_xml(read_bounded(urdf_path, MAX_URDF_BYTES, "URDF file"), urdf_path)
    root = parse_xml(text, urdf_path)
    tree = read_urdf_tree(root, urdf_path)
    validate_urdf(tree)
    elements = extract_extension(root, urdf_path)
    if sc is not None:
        if elements:
            raise VehicleFormatError(
                urdf_path, elements[0].label, None,
                f"this URDF already has mavpin elements; a sidecar ({sc.file.name}) is not merged "
                "with them: put everything in one place", elements[0].line)
        elements = sc.elements
    ext = read_extension(elements, tree)
    model = build_model(text, tree, ext, rotors)
    rotor_objs = resolve_rotors(model, tree, ext, rotors)
    wings = resolve_wings(model, tree, ext)
    body_drag = resolve_body_drag(model, tree, ext)
    joints = joint_infos(model, tree, ext)
    return Vehicle(name=name, source=source, urdf_path=urdf_path, model=model, rotors=rotor_objs,
                   wings=wings, body_drag=body_drag, joints=joints, rotor_mode=rotors,
                   drag=bool(drag), air_density=ext.air_density,
                   gravity_world=frozen_array(np.array([0.0, 0.0, -ext.gravity])))


__all__ = ["load_vehicle"]
