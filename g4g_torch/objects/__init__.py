"""Rigid objects to grasp: :class:`ObjectModel` (meshes, decompositions, clouds) and the built-ins."""
from .builtin import BUILTIN_OBJECTS, builtin_names
from .model import (DEFAULT_DENSITY, DEFAULT_NUM_SURFACE_SAMPLES, MAX_OBJECT_EXTENT, MIN_OBJECT_EXTENT, PIECES_FILENAME,
                    SUPPORTED_EXTENSIONS, ObjectError, ObjectModel, ObjectWarning, load_object)

__all__ = ["ObjectError", "ObjectWarning", "ObjectModel", "BUILTIN_OBJECTS", "SUPPORTED_EXTENSIONS",
           "DEFAULT_NUM_SURFACE_SAMPLES", "DEFAULT_DENSITY", "PIECES_FILENAME", "MAX_OBJECT_EXTENT", "MIN_OBJECT_EXTENT",
           "builtin_names", "load_object"]
