"""Finding and loading a robot file: TOML, URDF or MJCF told apart by content, or a shipped robot by name."""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any

from ..errors import ArgumentTypeError, ConfigError
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from .toml_read import robot_from_toml

__all__ = ["ROBOTS_DIR", "REFERENCE_ROBOT", "shipped_robots", "load_robot", "robot_file_kind"]

#: Folder of the robot files shipped with peintre.
ROBOTS_DIR = Path(__file__).parent / "robots"

#: The reference arm of the study as a robot file: ``load_robot(REFERENCE_ROBOT) == PlanarArm.default()``.
REFERENCE_ROBOT = ROBOTS_DIR / "reference.toml"


def shipped_robots() -> dict[str, Path]:
    """The robot files shipped with peintre, by name (the file stem).

    Examples
    --------
    >>> "reference" in shipped_robots()
    True
    """
    return {p.stem: p for p in sorted(ROBOTS_DIR.glob("*.toml"))}


# Alike on purpose: the numpydoc Returns/Raises sections of robot_from_toml (text and files, one contract).
def load_robot(path: str | os.PathLike[str], **kwargs: Any) -> PlanarArm | SpatialArm:
    """Load a robot file (TOML, URDF or MJCF, told apart by content), or a shipped robot by name.

    Parameters
    ----------
    path : str or path-like
        A TOML robot file, a URDF (``<robot>``) or MJCF (``<mujoco>``) file whatever its suffix, or
        the name of a shipped robot (``"reference"``, see :func:`shipped_robots`) when no such file
        exists.
    **kwargs
        Options of :func:`peintre.description.urdf.from_urdf` / :func:`peintre.description.mjcf.from_mjcf` (``tip=``,
        ``gravity=``) for an XML file.

    Returns
    -------
    PlanarArm or SpatialArm
        A planar chain (revolute joints with parallel axes) is a :class:`PlanarArm`; any other serial
        chain of a URDF or MJCF a :class:`~peintre.model_spatial.SpatialArm`
        (:func:`~peintre.description.urdf.spatial.spatial_from_urdf`,
        :func:`~peintre.description.mjcf_spatial.spatial_from_mjcf`: the chain from the base to ``tip=``,
        the joints off it locked at zero, named in a warning).

    Raises
    ------
    ConfigError
        The file does not exist or cannot be read, or is not a valid robot file; the message names
        the file, the key path and line, the bad value and what was expected.

    Notes
    -----
    Defaults follow :meth:`PlanarArm.from_bars`: ``com = l / 2``, ``I = m (l^2 + w^2) / 12``.

    Examples
    --------
    >>> load_robot(REFERENCE_ROBOT) == PlanarArm.default()
    True
    >>> load_robot("reference").name
    'peintre-4r'
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(f"expected a robot file path or a shipped robot name, got {type(path).__name__}",
                                key="path", value=path)
    p = Path(path)
    if not p.is_file():
        shipped = shipped_robots()
        if isinstance(path, str) and path in shipped:
            p = shipped[path]
        else:
            what = "is a directory" if p.is_dir() else "no such file"
            raise ConfigError(
                f"{what}; expected a TOML robot file or a shipped robot name ({', '.join(shipped)})",
                source=str(path),
            )
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text: {exc}", source=str(p)) from exc
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror or exc}", source=str(p)) from exc
    kind = robot_file_kind(text)
    if kind in ("urdf", "mjcf"):
        spatial = _spatial_chain(p, kind, kwargs)
        if spatial is not None:
            return spatial
    if kind == "urdf":
        from .urdf import from_urdf

        return from_urdf(p, **kwargs)
    if kind == "mjcf":
        from .mjcf import from_mjcf

        return from_mjcf(p, **kwargs)
    if kind == "xml":
        root = _XML_ROOT.match(text[text.find("<", text.find("?>") + 1 if "?>" in text else 0):])
        raise ConfigError(
            f"XML with root <{root.group(1) if root else '?'}>: expected <robot> (URDF) or <mujoco> (MJCF)",
            source=str(p),
        )
    if kwargs:
        raise ConfigError(
            f"options {', '.join(sorted(kwargs))} apply to URDF/MJCF imports only, not to a TOML robot file",
            source=str(p),
        )
    return robot_from_toml(text, source=str(p), name=p.stem)


def _spatial_chain(p: Path, kind: str, kwargs: dict[str, Any]) -> SpatialArm | None:
    """The file's chain as a :class:`SpatialArm` if its axes are not all parallel (else None: a planar arm).

    The notes of the import (the joints locked, the tip chosen) are warned, as the planar readers do.
    """
    from .mjcf import MjcfWarning
    from .mjcf_spatial import mjcf_tree, spatial_from_mjcf
    from .spatial_tree import is_planar_tree
    from .urdf import UrdfWarning
    from .urdf.spatial import spatial_from_urdf, urdf_tree

    tree = urdf_tree(p)[0] if kind == "urdf" else mjcf_tree(p)[0]
    if is_planar_tree(tree, kwargs.get("tip")):
        return None
    arm = (spatial_from_urdf if kind == "urdf" else spatial_from_mjcf)(p, **kwargs)
    for note in arm.notes:
        warnings.warn(f"{p}: {note}", UrdfWarning if kind == "urdf" else MjcfWarning, stacklevel=3)
    return arm


_XML_ROOT = re.compile(r"<\s*([A-Za-z_][\w.-]*)")


def robot_file_kind(text: str) -> str:
    """``"urdf"``, ``"mjcf"`` or ``"toml"``: what a robot file's text is, from its content.

    XML (after an optional BOM, ``<?xml ...?>`` declaration and comments) with a ``<robot>`` root is
    URDF, with a ``<mujoco>`` root MJCF; anything else is read as a TOML robot file.

    Examples
    --------
    >>> robot_file_kind('<?xml version="1.0"?>\\n<!-- x -->\\n<robot name="a"/>')
    'urdf'
    >>> robot_file_kind("<mujoco model='m'/>"), robot_file_kind("name = 'a'")
    ('mjcf', 'toml')
    """
    body = text.lstrip("\ufeff \t\r\n")
    while True:
        if body.startswith("<?"):
            end = body.find("?>")
        elif body.startswith("<!--"):
            end = body.find("-->")
        elif body.startswith("<!DOCTYPE"):
            end = body.find(">")
        else:
            break
        if end < 0:
            break
        body = body[end + 2 :].lstrip(">").lstrip()
    m = _XML_ROOT.match(body)
    if m is None:
        return "toml"
    return {"robot": "urdf", "mujoco": "mjcf"}.get(m.group(1), "xml")
