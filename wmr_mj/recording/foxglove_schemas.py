"""Foxglove's message schemas in their JSON Schema form, for the MCAP channels Foxglove draws natively.

Foxglove recognises a channel by its schema *name* (``foxglove.FrameTransform``, ...) and its
encoding (``jsonschema`` schema, ``json`` messages); the schema text tells other readers what the
fields are. The dictionaries below transcribe the JSON schemas Foxglove publishes for these
messages (``schemas/jsonschema/*.json`` of the Foxglove SDK): same titles, properties, types,
enumerations and required fields; the descriptions are shortened. The optional provenance fields
that some releases add to a few messages are left out: this project never writes them.

No Python package on PyPI ships these JSON schemas (the ``foxglove-sdk`` package carries compiled
message types and their protobuf descriptors), hence this module. ``tests/recording/test_recording_foxglove.py``
checks every schema here, field by field, against the protobuf descriptors of the installed
``foxglove-sdk`` (``foxglove.messages.<Name>.get_schema()``), so a transcription error cannot pass.
"""

from __future__ import annotations

import json

__all__ = ["TIME", "DURATION", "VECTOR3", "QUATERNION", "POSE", "COLOR", "FRAME_TRANSFORM", "POSE_IN_FRAME",
           "SCENE_UPDATE", "SCENE_ENTITY", "FOXGLOVE_SCHEMAS", "schema_bytes"]

#: ``time``: seconds and nanoseconds (the nanoseconds below one second).
TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}

#: ``duration``: signed seconds and the nanoseconds below one second.
DURATION = {
    "type": "object",
    "title": "duration",
    "properties": {
        "sec": {"type": "integer"},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}


def _with(schema: dict, description: str) -> dict:
    return {**schema, "description": description}


def _object(title: str, description: str, props: dict) -> dict:
    """A Foxglove message type: every field required, as in Foxglove's JSON schemas."""
    return {"title": title, "description": description, "type": "object", "properties": props,
            "required": list(props)}


def _numbers(title: str, description: str, names: str, what: str) -> dict:
    return _object(title, description, {c: {"type": "number", "description": f"{c} {what}"} for c in names})


def _array(items: dict, description: str) -> dict:
    return {"type": "array", "items": items, "description": description}


def _enum(title: str, description: str, values: list[tuple[str, int, str]]) -> dict:
    return {"title": title, "description": description,
            "oneOf": [{"title": n, "const": v, "description": d} for n, v, d in values]}


#: ``foxglove.Vector3``.
VECTOR3 = _numbers("foxglove.Vector3", "A vector in 3D space that represents a direction only", "xyz", "component")
#: ``foxglove.Quaternion``.
QUATERNION = _numbers("foxglove.Quaternion", "A quaternion representing a rotation in 3D space", "xyzw", "value")
#: ``foxglove.Point3``.
POINT3 = _numbers("foxglove.Point3", "A point representing a position in 3D space", "xyz", "coordinate position")
#: ``foxglove.Color``: RGBA, each 0..1.
COLOR = _object("foxglove.Color", "A color in RGBA format", {
    c: {"type": "number", "description": f"{n} value between 0 and 1"}
    for c, n in (("r", "Red"), ("g", "Green"), ("b", "Blue"), ("a", "Alpha"))})

#: ``foxglove.Pose``.
POSE = _object("foxglove.Pose", "A position and orientation for an object or reference frame in 3D space", {
    "position": _with(VECTOR3, "Point denoting position in 3D space"),
    "orientation": _with(QUATERNION, "Quaternion denoting orientation in 3D space"),
})

#: ``foxglove.FrameTransform``: the pose of a child frame in its parent frame.
FRAME_TRANSFORM = _object("foxglove.FrameTransform", (
    "A transform between two reference frames in 3D space. The transform defines the position and orientation of a "
    "child frame within a parent frame."), {
    "timestamp": _with(TIME, "Timestamp of transform"),
    "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
    "child_frame_id": {"type": "string", "description": "Name of the child frame"},
    "translation": _with(VECTOR3, "Translation component of the transform, representing the position of the child "
                                  "frame's origin in the parent frame."),
    "rotation": _with(QUATERNION, "Rotation component of the transform, representing the orientation of the child "
                                  "frame in the parent frame"),
})

#: ``foxglove.PoseInFrame``: a timestamped pose in a named frame.
POSE_IN_FRAME = _object("foxglove.PoseInFrame", "A timestamped pose for an object or reference frame in 3D space", {
    "timestamp": _with(TIME, "Timestamp of pose"),
    "frame_id": {"type": "string", "description": "Frame of reference for pose position and orientation"},
    "pose": _with(POSE, "Pose in 3D space"),
})

_POSE = _with(POSE, "Position of the center of the primitive and its orientation")
_COLOR = _with(COLOR, "Color of the primitive")
_INDICES = _array({"type": "integer", "minimum": 0}, "Indices into the `points` and `colors` arrays")

_ARROW = _object("foxglove.ArrowPrimitive", "A primitive representing an arrow", {
    "pose": _with(POSE, "Position of the arrow's tail and orientation of the arrow. Identity orientation means the "
                        "arrow points in the +x direction."),
    "shaft_length": {"type": "number", "description": "Length of the arrow shaft"},
    "shaft_diameter": {"type": "number", "description": "Diameter of the arrow shaft"},
    "head_length": {"type": "number", "description": "Length of the arrow head"},
    "head_diameter": {"type": "number", "description": "Diameter of the arrow head"},
    "color": _with(COLOR, "Color of the arrow"),
})
_CUBE = _object("foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism", {
    "pose": _POSE, "size": _with(VECTOR3, "Size of the cube along each axis"), "color": _COLOR})
_SPHERE = _object("foxglove.SpherePrimitive", "A primitive representing a sphere or ellipsoid", {
    "pose": _POSE, "size": _with(VECTOR3, "Size (diameter) of the sphere along each axis"), "color": _COLOR})
_CYLINDER = _object("foxglove.CylinderPrimitive", "A primitive representing a cylinder, elliptic cylinder, or "
                    "truncated cone", {
    "pose": _with(POSE, "Position of the center of the cylinder and orientation of the cylinder. The flat face(s) are "
                        "perpendicular to the z-axis."),
    "size": _with(VECTOR3, "Size of the cylinder's bounding box"),
    "bottom_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's bottom face"},
    "top_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's top face"},
    "color": _COLOR,
})
_LINE = _object("foxglove.LinePrimitive", "A primitive representing a series of points connected by lines", {
    "type": _enum("foxglove.LineType", "Drawing primitive to use for lines", [
        ("LINE_STRIP", 0, "Connected line segments: 0-1, 1-2, ..., (n-1)-n"),
        ("LINE_LOOP", 1, "Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"),
        ("LINE_LIST", 2, "Individual line segments: 0-1, 2-3, 4-5, ...")]),
    "pose": _with(POSE, "Origin of lines relative to reference frame"),
    "thickness": {"type": "number", "description": "Line thickness"},
    "scale_invariant": {"type": "boolean", "description": "Whether `thickness` is in screen pixels (true) or in "
                                                          "world coordinates (false)"},
    "points": _array(POINT3, "Points along the line"),
    "color": _with(COLOR, "Solid color to use for the whole line. Ignored if `colors` is non-empty."),
    "colors": _array(COLOR, "Per-point colors (if non-empty, must have the same length as `points`)."),
    "indices": _INDICES,
})
_TRIANGLES = _object("foxglove.TriangleListPrimitive", "A primitive representing a set of triangles or a surface "
                     "tiled by triangles", {
    "pose": _with(POSE, "Origin of triangles relative to reference frame"),
    "points": _array(POINT3, "Vertices to use for triangles, interpreted as a list of triples (0-1-2, 3-4-5, ...)"),
    "color": _with(COLOR, "Solid color to use for the whole shape. Ignored if `colors` is non-empty."),
    "colors": _array(COLOR, "Per-vertex colors (if specified, must have the same length as `points`)."),
    "indices": _INDICES,
})
_TEXT = _object("foxglove.TextPrimitive", "A primitive representing a text label", {
    "pose": _with(POSE, "Position of the center of the text box and orientation of the text"),
    "billboard": {"type": "boolean", "description": "Whether the text should respect `pose.orientation` (false) or "
                                                    "always face the camera (true)"},
    "font_size": {"type": "number", "description": "Font size (height of one line of text)"},
    "scale_invariant": {"type": "boolean", "description": "Whether `font_size` is in screen pixels (true) or in "
                                                          "world coordinates (false)"},
    "color": _with(COLOR, "Color of the text"),
    "text": {"type": "string", "description": "Text"},
})
_MODEL = _object("foxglove.ModelPrimitive", "A primitive representing a 3D model file loaded from an external URL "
                 "or embedded data", {
    "pose": _with(POSE, "Origin of model relative to reference frame"),
    "scale": _with(VECTOR3, "Scale factor to apply to the model along each axis"),
    "color": _with(COLOR, "Solid color to use for the whole model if `override_color` is true."),
    "override_color": {"type": "boolean", "description": "Whether to use the color specified in `color` instead of "
                                                         "any materials embedded in the original model."},
    "url": {"type": "string", "description": "URL pointing to model file. One of `url` or `data` should be provided."},
    "media_type": {"type": "string", "description": "[Media type](https://developer.mozilla.org/en-US/docs/Web/HTTP/"
                                                    "Basics_of_HTTP/MIME_types) of embedded model"},
    "data": {"type": "string", "contentEncoding": "base64", "description": "Embedded model. One of `url` or `data` "
                                                                          "should be provided."},
})
_KEY_VALUE = _object("foxglove.KeyValuePair", "A key with its associated value", {
    "key": {"type": "string", "description": "Key"}, "value": {"type": "string", "description": "Value"}})

#: ``foxglove.SceneEntity``: a visual element in a 3D scene, made of primitives in one frame.
SCENE_ENTITY = _object("foxglove.SceneEntity", "A visual element in a 3D scene. An entity may be composed of multiple "
                       "primitives which all share the same frame of reference.", {
    "timestamp": _with(TIME, "Timestamp of the entity"),
    "frame_id": {"type": "string", "description": "Frame of reference"},
    "id": {"type": "string", "description": "Identifier for the entity. A entity will replace any prior entity on the "
                                            "same topic with the same `id`."},
    "lifetime": _with(DURATION, "Length of time (relative to `timestamp`) after which the entity should be "
                                "automatically removed. Zero value indicates the entity should remain visible until "
                                "it is replaced or deleted."),
    "frame_locked": {"type": "boolean", "description": "Whether the entity should move with its frame (true) or keep "
                                                       "its location in the fixed frame (false)"},
    "metadata": _array(_KEY_VALUE, "Additional user-provided metadata associated with the entity. Keys must be "
                                   "unique."),
    "arrows": _array(_ARROW, "Arrow primitives"),
    "cubes": _array(_CUBE, "Cube primitives"),
    "spheres": _array(_SPHERE, "Sphere primitives"),
    "cylinders": _array(_CYLINDER, "Cylinder primitives"),
    "lines": _array(_LINE, "Line primitives"),
    "triangles": _array(_TRIANGLES, "Triangle list primitives"),
    "texts": _array(_TEXT, "Text primitives"),
    "models": _array(_MODEL, "Model primitives"),
})

_DELETION = _object("foxglove.SceneEntityDeletion", "Command to remove previously published entities", {
    "timestamp": _with(TIME, "Timestamp of the deletion. Only matching entities earlier than this timestamp will be "
                             "deleted."),
    "type": _enum("foxglove.SceneEntityDeletionType", "Type of deletion action to perform", [
        ("MATCHING_ID", 0, "Delete the existing entity on the same topic that has the provided `id`"),
        ("ALL", 1, "Delete all existing entities on the same topic")]),
    "id": {"type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`."},
})

#: ``foxglove.SceneUpdate``: entities to add or replace, and deletions, on one topic.
SCENE_UPDATE = _object("foxglove.SceneUpdate", "An update to the entities displayed in a 3D scene", {
    "deletions": _array(_DELETION, "Scene entities to delete"),
    "entities": _array(SCENE_ENTITY, "Scene entities to add or replace"),
})

#: Schema name -> JSON schema.
FOXGLOVE_SCHEMAS = {
    "foxglove.FrameTransform": FRAME_TRANSFORM,
    "foxglove.PoseInFrame": POSE_IN_FRAME,
    "foxglove.SceneUpdate": SCENE_UPDATE,
}


def schema_bytes(schema: dict) -> bytes:
    """The UTF-8 JSON text of ``schema`` as it is stored in an MCAP Schema record."""
    return json.dumps(schema, separators=(",", ":")).encode("utf-8")
