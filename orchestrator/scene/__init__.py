"""Scene files: schema, loading and the one-line error messages."""

from .load import SCENE_FILE_NAME, load_scene, resolve_scene_path, scene_from_dict
from .model import Scene

__all__ = ["SCENE_FILE_NAME", "Scene", "load_scene", "resolve_scene_path", "scene_from_dict"]
