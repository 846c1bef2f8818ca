"""Project folders ``NAME.sheetanim/`` (serialisation only).

Layout::

    NAME.sheetanim/
        project.json          schema_version, created_by, name, views, joints, registration,
                              layers
        sources/front.png     copies of the source images (one file when both views share a
                              sheet), so the project is self-contained
        masks/front.png       each view's mask, box-sized, white on black
        contours/front.json   each view's contour, [[x, y], ...] source-image pixels
        registration/mesh.npz the registered template mesh (rest pose), once registered
        paint/VIEW.png        the paint over each source image, RGBA, keyed by the first view
                              drawn on it

``project.json`` names every other file by its path relative to the folder. Joints are
``{view: {joint: [x, y] or null}}`` in source-image pixels.

``layers`` is :class:`~sheetanim.project.ProjectLayers` as the records of
:mod:`sheetanim.io.project_records`, its ``paint`` naming the PNG files. Schema 1 (before typed
layers) read too: its ``extras`` object and its ``image_layers`` (``{colours_VIEW:
"layers/colours_VIEW.png"}``) become the same layers.

Saving switches by a single atomic rename of ``project.json``: the new files are written beside
the old ones (a file whose name the current ``project.json`` uses goes under its other name,
``masks/front.b.png`` beside ``masks/front.png``), each fsynced, then ``project.json`` is
replaced. A reader therefore always finds a complete project, the old or the new, and an
interrupted save leaves the old one. The files of the project before are kept until the next
save (a reader that read the old ``project.json`` still finds them); older ones, and anything
else in the folder, are removed. A new project is written into a temporary sibling
``.NAME.sheetanim.new-*`` that is renamed into place. Modes follow the umask. Projects saved by
versions that swapped whole folders could leave ``.NAME.sheetanim.old-*`` after a crash, and
:func:`load_project` says so.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np

from sheetanim import __version__
from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, read_text
from sheetanim.io.atomic import atomic_path, current_umask, fsync_path, write_atomically
from sheetanim.io.images import write_png
from sheetanim.io.joints_file import MAX_COORDINATE_PX, joint_coordinate
from sheetanim.io.project_records import layers_from_extras, layers_from_record, layers_record
from sheetanim.io.rigged_mesh_npz import read_rigged_mesh_npz, write_rigged_mesh_npz
from sheetanim.project import Project, ProjectLayers
from sheetanim.sheet import SheetView, ViewJoints

#: The project.json schema this version writes and the newest it reads (1: layers in
#: ``extras``, 2: typed ``layers``).
SCHEMA_VERSION = 2
PROJECT_SUFFIX = ".sheetanim"
PROJECT_JSON = "project.json"
MESH_FILE = "registration/mesh.npz"


def save_project(project: Project, folder: str | os.PathLike) -> Path:
    """Write ``project`` as the folder ``folder``, replacing it atomically if it exists.

    Parameters
    ----------
    project : Project
    folder : str or PathLike
        Target folder, conventionally ``NAME.sheetanim``. An existing folder must be a
        sheetanim project (hold ``project.json``) or be empty; it is replaced as a whole.

    Returns
    -------
    Path
        The folder.
    """
    folder = Path(folder)
    if folder.exists():
        if not folder.is_dir():
            raise InputError("exists and is not a folder: expected a project folder to write",
                             path=folder)
        if any(folder.iterdir()) and not (folder / PROJECT_JSON).is_file():
            raise InputError(f"is a folder that is not a sheetanim project (no {PROJECT_JSON}):"
                             f" refusing to replace it", path=folder)
    _check_json("registration", project.registration, folder)
    _check_json("layers", layers_record(project.layers), folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    if folder.is_dir() and any(folder.iterdir()):
        _save_over(project, folder)
        return folder
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.new-", dir=folder.parent))
    try:
        os.chmod(staging, 0o777 & ~current_umask())  # mkdtemp makes 0o700
        _write_folder(project, staging, set(), set())
        os.replace(staging, folder)  # onto an empty folder too (POSIX)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    fsync_path(folder.parent)
    return folder


def _save_over(project: Project, folder: Path) -> None:
    """Write beside the files the current project.json names, switch, then tidy up."""
    current = _referenced_files(folder)
    written: set[str] = set()
    try:
        _write_folder(project, folder, current, written)
    except BaseException:
        for rel in written:
            (folder / rel).unlink(missing_ok=True)
        raise
    keep = current | written | {PROJECT_JSON}
    for path in sorted(folder.rglob("*"), reverse=True):  # files before their folders
        rel = path.relative_to(folder).as_posix()
        if path.is_symlink() or path.is_file():
            if rel not in keep:
                path.unlink()
        elif path.is_dir() and not any(path.iterdir()):
            path.rmdir()


def _referenced_files(folder: Path) -> set[str]:
    """The files inside ``folder`` that its project.json names (none if it is unreadable)."""
    try:
        data = parse_json(read_text(folder / PROJECT_JSON, PROJECT_JSON), folder / PROJECT_JSON,
                          PROJECT_JSON)
    except (InputError, OSError):
        return set()
    found, stack = set(), [data]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif (isinstance(item, str) and item and not Path(item).is_absolute()
              and ".." not in Path(item).parts and (folder / item).is_file()):
            found.add(Path(item).as_posix())
    return found


def _free_name(rel: str, taken: set[str]) -> str:
    """``rel``, or its other name (``a.b.png`` for ``a.png``) where the current project uses it."""
    path = Path(rel)
    for tag in ("", ".b", ".c"):
        candidate = path.with_name(f"{path.stem}{tag}{path.suffix}").as_posix()
        if candidate not in taken:
            return candidate
    raise InputError("names every spare file name: expected a project written by sheetanim",
                     path=rel)


def load_project(folder: str | os.PathLike) -> Project:
    """Read a project folder written by :func:`save_project`; never modifies anything.

    Raises
    ------
    InputError
        Missing folder or files, broken JSON or not UTF-8 (with the line), a schema newer than this
        sheetanim reads, or contents that are not what the schema says.
    """
    folder = Path(folder)
    path = folder / PROJECT_JSON
    _refuse_links(folder, path)
    if not path.is_file():
        hint = ""
        leftovers = sorted(folder.parent.glob(f".{folder.name}.old-*")) if folder.name else []
        if leftovers:
            hint = (f" ({leftovers[-1].name} beside it is the project from before an "
                    f"interrupted save: rename it to {folder.name})")
        raise InputError(f"no {PROJECT_JSON}: expected a sheetanim project folder{hint}",
                         path=folder)
    data = parse_json(read_text(path, PROJECT_JSON), path, PROJECT_JSON)
    if not isinstance(data, dict):
        raise InputError("expected a JSON object", path=path)
    version = data.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise InputError(f"expected an integer schema_version >= 1, got {version!r}", path=path)
    if version > SCHEMA_VERSION:
        raise InputError(f"written by a newer sheetanim ({data.get('created_by', 'unknown')}, "
                         f"schema_version {version}): this sheetanim {__version__} reads "
                         f"schema_version {SCHEMA_VERSION} at most; upgrade sheetanim",
                         path=path)
    name = _field(data, "name", str, path)
    view_data = _field(data, "views", dict, path)
    views, sources = {}, {}
    for key, entry in view_data.items():
        views[key], source = _read_view(key, entry, folder, path)
        if source is not None:
            sources[key] = source
    joints = {key: _read_joints(key, entry, path)
              for key, entry in _field(data, "joints", dict, path).items()}
    registration = data.get("registration")
    if registration is not None and not isinstance(registration, dict):
        raise InputError("expected registration to be an object or null", path=path)
    mesh = None
    if registration is not None and "mesh" in registration:
        mesh = read_rigged_mesh_npz(_inside(folder, registration["mesh"], "registered mesh",
                                            path))
    try:
        layers = (_read_layers(data, folder, path) if version >= 2 else
                  layers_from_extras(data.get("extras", {}),
                                     _read_images(data, "image_layers", folder, path)))
    except InputError as exc:
        raise InputError(exc.message, argument=exc.argument, path=path) from exc
    try:
        return Project(name=name, views=views, joints=joints, source_images=sources,
                       registration=registration, layers=layers, registered_mesh=mesh)
    except InputError as exc:
        raise InputError(exc.message, argument=exc.argument, path=path) from exc


def _read_layers(data: dict, folder: Path, path: Path) -> ProjectLayers:
    record = data.get("layers", {})
    if not isinstance(record, dict):
        raise InputError("expected layers to be an object", path=path)
    return layers_from_record(record, _read_images(record, "paint", folder, path))


def _read_images(data: dict, key: str, folder: Path, path: Path) -> dict[str, np.ndarray]:
    """The PNG files ``data[key]`` names (``{KEY: path}``), read."""
    entries = data.get(key, {})
    if not isinstance(entries, dict):
        raise InputError(f"expected {key} to be an object {{key: path}}", path=path)
    images = {}
    for name, rel in entries.items():
        image_path = _inside(folder, rel, f"image {name!r}", path)
        try:
            images[name] = iio.imread(image_path)
        except Exception as exc:  # imageio raises plugin-specific types for broken files
            raise InputError(f"cannot read image {name!r} ({exc}): expected a PNG",
                             path=image_path) from exc
    return images


def _check_json(name: str, value: Any, folder: Path) -> None:
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected JSON-serialisable data without NaN ({exc})",
                         argument=name, path=folder) from exc


def _write_folder(project: Project, staging: Path, taken: set[str], written: set[str]) -> None:
    """Write ``project`` into ``staging``, avoiding the names in ``taken``; ``written`` fills.

    Every file goes through :mod:`sheetanim.io.atomic` (fsynced), ``project.json`` last.
    """

    def name(rel: str) -> str:
        rel = _free_name(rel, taken)
        written.add(rel)
        return rel

    copied: dict[Path, str] = {}
    views, joints = {}, {}
    for key, view in project.views.items():
        source = project.source_images.get(key) or view.source
        rel_source = None
        if source is not None:
            origin = Path(source).resolve()
            if origin not in copied:
                if not origin.is_file():
                    raise InputError(f"source image of the {key} view is missing: expected "
                                     f"the file it was traced from", path=source)
                shared = [k for k, v in project.views.items()
                          if Path(project.source_images.get(k) or v.source or "").resolve()
                          == origin]
                stem = "sheet" if len(shared) > 1 else key
                rel = name(f"sources/{stem}{origin.suffix.lower()}")
                with atomic_path(staging / rel) as tmp:
                    shutil.copyfile(origin, tmp)
                copied[origin] = rel
            rel_source = copied[origin]
        mask_rel, contour_rel = name(f"masks/{key}.png"), name(f"contours/{key}.json")
        write_png(staging / mask_rel, np.where(view.mask, 255, 0).astype(np.uint8))
        contour = [[round(float(x), 3), round(float(y), 3)] for x, y in view.contour]
        write_atomically(staging / contour_rel,
                         lambda f, c=contour: f.write(json.dumps(c).encode()))
        views[key] = {"source": rel_source, "image_size": [int(v) for v in view.image_size],
                      "box": [int(v) for v in view.box], "mask": mask_rel,
                      "contour": contour_rel}
    for key, view_joints in project.joints.items():
        joints[key] = {n: None if np.any(np.isnan(p)) else [float(p[0]), float(p[1])]
                       for n, p in zip(view_joints.names, view_joints.positions, strict=True)}
    layers = layers_record(project.layers)
    layers["paint"] = {key: name(f"paint/{key}.png") for key in project.layers.paint}
    for key, image in project.layers.paint.items():
        write_png(staging / layers["paint"][key], image)
    registration = project.registration
    if project.registered_mesh is not None:
        mesh_rel = name(MESH_FILE)
        write_rigged_mesh_npz(staging / mesh_rel, project.registered_mesh)
        registration = {**(registration or {}), "mesh": mesh_rel}
    data = {"schema_version": SCHEMA_VERSION, "created_by": f"sheetanim {__version__}",
            "name": project.name, "views": views, "joints": joints,
            "registration": registration, "layers": layers}
    # Lists of numbers on one line keep the file readable where indent=2 alone spreads a point
    # [x, y] over four lines.
    text = re.sub(r"\[\s+((?:-?[\d.eE+-]+,\s+)*-?[\d.eE+-]+)\s+\]",
                  lambda m: "[" + ", ".join(m.group(1).replace(",", " ").split()) + "]",
                  json.dumps(data, indent=2, allow_nan=False)) + "\n"
    write_atomically(staging / PROJECT_JSON, lambda f: f.write(text.encode()))


def _field(data: dict, key: str, kind: type, path: Path) -> Any:
    value = data.get(key)
    if not isinstance(value, kind):
        raise InputError(f"expected {key!r} to be a JSON {kind.__name__}, got {value!r:.60}",
                         path=path)
    return value


def _inside(folder: Path, rel: Any, what: str, path: Path) -> Path:
    if not isinstance(rel, str) or Path(rel).is_absolute() or ".." in Path(rel).parts:
        raise InputError(f"expected {what} as a path inside the project folder, got {rel!r}",
                         path=path)
    target = folder / rel
    _refuse_links(folder, target)
    if not target.is_file():
        raise InputError(f"{what} file {rel} is missing: expected it beside {PROJECT_JSON}",
                         path=path)
    return target


def _refuse_links(folder: Path, target: Path) -> None:
    """Refuse ``target`` when it, or a folder between ``folder`` and it, is a symbolic link.

    A project is sealed: a link would let the folder read (and its next save copy in) any
    file the user can read. The project folder itself may be reached through links.
    """
    here = target
    while here != folder and folder in here.parents:
        if here.is_symlink():
            raise InputError(f"{here.relative_to(folder)} is a symbolic link; a project "
                             f"folder holds only its own files: replace the link by the "
                             f"file itself", path=here)
        here = here.parent


def _read_view(key: str, entry: Any, folder: Path, path: Path) -> tuple[SheetView, str | None]:
    if not isinstance(entry, dict):
        raise InputError(f"expected view {key!r} to be an object", path=path)
    source = entry.get("source")
    source_path = None if source is None else str(
        _inside(folder, source, f"view {key!r} source image", path))
    mask_path = _inside(folder, entry.get("mask"), f"view {key!r} mask", path)
    contour_path = _inside(folder, entry.get("contour"), f"view {key!r} contour", path)
    try:
        mask = iio.imread(mask_path)
    except Exception as exc:  # imageio raises plugin-specific types for broken files
        raise InputError(f"cannot read the mask ({exc}): expected a PNG", path=mask_path) from exc
    if mask.ndim == 3:
        mask = mask[..., 0]
    contour = parse_json(read_text(contour_path, "contour"), contour_path, "contour")
    try:
        contour = np.asarray(contour, dtype=np.float64)
        view = SheetView(name=key, image_size=entry.get("image_size"), box=entry.get("box"),
                         mask=mask > 127, contour=contour, source=source_path)
    except (TypeError, ValueError, OverflowError) as exc:  # Overflow: 400 digits, 1e309
        if isinstance(exc, InputError):
            raise InputError(exc.message, argument=f"views.{key}.{exc.argument}",
                             path=path) from exc
        raise InputError(f"view {key!r}: expected image_size [w, h], box [x0, y0, x1, y1] and "
                         f"a contour [[x, y], ...] ({exc})", path=path) from exc
    return view, source_path


def _read_joints(key: str, entry: Any, path: Path) -> ViewJoints:
    if not isinstance(entry, dict):
        raise InputError(f"expected joints of view {key!r} as {{name: [x, y] or null}}",
                         path=path)
    positions = []
    for name, value in entry.items():
        xy = [joint_coordinate(v) for v in value] if isinstance(value, list) else []
        if value is None:
            positions.append([math.nan, math.nan])
        elif len(xy) == 2 and None not in xy:  # None also for NaN, inf, out of range
            positions.append(xy)
        else:
            raise InputError(f"joint {key}.{name}: expected [x, y] within "
                             f"{MAX_COORDINATE_PX:g} px or null, got {str(value)[:80]}",
                             path=path)
    return ViewJoints(view=key, names=tuple(entry), positions=np.reshape(positions, (-1, 2)))
