"""A sheetanim project: the model sheet's views, their joints, and what later steps add.

Plain data; :mod:`sheetanim.io.project_file` saves and loads it as a ``NAME.sheetanim/``
folder.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from sheetanim.errors import InputError
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import VIEW_NAMES, SheetView, ViewJoints


@dataclass(frozen=True, eq=False)
class Project:
    """Everything a project holds.

    Parameters
    ----------
    name : str
        The project's name (the folder is ``NAME.sheetanim``).
    views : dict of str to SheetView
        Traced views keyed by their name (``'front'``, optionally ``'side'``).
    joints : dict of str to ViewJoints
        Joints per view, keyed by view name; a subset of ``views``.
    source_images : dict of str to str
        Image file each view was traced from, keyed by view name. A loaded project points at
        the copies inside its folder (``sources/...``); saving copies them there.
    registration : dict or None
        Result of registering the template to the sheet (JSON-serialisable); None until then.
    extras : dict
        Later layers (strokes, colours, details, edits), JSON-serialisable, keyed by layer.
    registered_mesh : RiggedMesh, optional
        The template registered to the sheet, in its rest pose; set together with
        ``registration``.
    """

    name: str
    views: dict[str, SheetView]
    joints: dict[str, ViewJoints] = field(default_factory=dict)
    source_images: dict[str, str] = field(default_factory=dict)
    registration: dict[str, Any] | None = None
    extras: dict[str, Any] = field(default_factory=dict)
    registered_mesh: RiggedMesh | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or any(
                c in self.name for c in "/\\\0"):
            raise InputError(f"expected a non-empty name without slashes, got {self.name!r}",
                             argument="name")
        if not self.views or "front" not in self.views:
            raise InputError(f"expected at least a front view, got {sorted(self.views)}",
                             argument="views")
        for key, view in self.views.items():
            if key not in VIEW_NAMES or not isinstance(view, SheetView) or view.name != key:
                raise InputError(f"expected views keyed by their own name in {VIEW_NAMES}, "
                                 f"got {key!r}", argument="views")
        for key, joints in self.joints.items():
            if key not in self.views or not isinstance(joints, ViewJoints) or (
                    joints.view != key):
                raise InputError(f"expected joints for the views {sorted(self.views)}, keyed "
                                 f"by view, got {key!r}", argument="joints")
        for key, path in self.source_images.items():
            if key not in self.views or not isinstance(path, str):
                raise InputError(f"expected source image paths for the views "
                                 f"{sorted(self.views)}, got {key!r}: {path!r}",
                                 argument="source_images")
        if self.registration is not None and not isinstance(self.registration, dict):
            raise InputError("expected a dict or None", argument="registration")
        if self.registered_mesh is not None and not isinstance(self.registered_mesh, RiggedMesh):
            raise InputError("expected a RiggedMesh or None", argument="registered_mesh")
        if not isinstance(self.extras, dict):
            raise InputError("expected a dict", argument="extras")
        # Frozen in spirit: the mappings are read-only views of copies.
        for attr in ("views", "joints", "source_images"):
            object.__setattr__(self, attr, MappingProxyType(dict(getattr(self, attr))))

    def with_joints(self, joints: dict[str, ViewJoints]) -> Project:
        """A copy with the joints of the given views replaced."""
        return replace(self, joints={**self.joints, **joints})

    def with_registration(self, registration: dict[str, Any] | None,
                          mesh: RiggedMesh | None = None) -> Project:
        """A copy with ``registration`` (and the registered mesh) replaced."""
        return replace(self, registration=registration, registered_mesh=mesh)

    def with_extras(self, **layers: Any) -> Project:
        """A copy with the given extras layers added or replaced."""
        return replace(self, extras={**self.extras, **layers})
