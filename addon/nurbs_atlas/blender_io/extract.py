"""Selected SURFACE objects → a native Model, one patch per visible valid spline,
world transform applied. Reads control points with foreach_get, never per point."""

from dataclasses import dataclass, field

import numpy as np

from ..core.native import native


@dataclass
class Skipped:
    object_name: str
    spline_index: int
    kind: str  # "hidden" | "invalid" | "unsupported"
    reason: str

    def message(self):
        return f"{self.object_name!r} spline {self.spline_index}: skipped ({self.kind}): {self.reason}"


@dataclass(frozen=True)
class Source:
    """Where a patch came from: its object and its spline ("spline"), or its face of a CAD
    model ("cad") or base face of a mesh ("subd"). An atlas stores it as a list, [object,
    index] for a spline and [object, index, kind] otherwise."""

    object: str
    index: int
    kind: str = "spline"

    def to_list(self):
        return [self.object, self.index] if self.kind == "spline" else [self.object, self.index, self.kind]

    @classmethod
    def from_list(cls, s):
        return cls(str(s[0]), int(s[1]), str(s[2]) if len(s) > 2 else "spline")


@dataclass
class Extraction:
    model: object  # _native.Model
    sources: list = field(default_factory=list)  # per patch: its Source
    skipped: list = field(default_factory=list)  # [Skipped]


def spline_points_world(spline, matrix_world):
    """(n, 4) float64: world-space Euclidean xyz and the weight, u fastest."""
    n = len(spline.points)
    co = np.empty(n * 4, dtype=np.float32)
    spline.points.foreach_get("co", co)
    co = co.astype(np.float64).reshape(n, 4)
    m = np.array(matrix_world, dtype=np.float64)
    co[:, :3] = co[:, :3] @ m[:3, :3].T + m[:3, 3]
    return co


def spline_surface(spline, matrix_world, name):
    """The native Surface of one Blender NURBS spline (raises ValueError naming `name`)."""
    return native().Surface.from_blender(
        spline_points_world(spline, matrix_world),
        spline.point_count_u, spline.point_count_v, spline.order_u, spline.order_v,
        cyclic_u=spline.use_cyclic_u, cyclic_v=spline.use_cyclic_v,
        endpoint_u=spline.use_endpoint_u, endpoint_v=spline.use_endpoint_v,
        bezier_u=spline.use_bezier_u, bezier_v=spline.use_bezier_v, name=name)


def blender_front_is_reversed(matrix_world):
    """Whether the side Blender shades as the front of a NURBS surface is -(S_u x S_v) in
    world space. Blender's tessellation winds its faces clockwise in (u,v), so its normal is
    S_v x S_u in the object's space; a mirroring transform turns it over."""
    return bool(np.linalg.det(np.array(matrix_world, dtype=np.float64)[:3, :3]) > 0.0)


def _blender_problem(spline):
    """Blender's own reason for drawing nothing, or None."""
    for direction in (0, 1):
        msg = spline.valid_message(direction)
        if msg:
            return f"{'uv'[direction]}: {msg}"
    return None


def extract_surfaces(objects):
    """One Model from the SURFACE objects among `objects`, in the order given.

    Hidden splines, splines Blender itself rejects and splines with bad numbers
    (weight <= 0, NaN) are skipped and listed in `skipped`, each naming the
    object and the spline; they never raise."""
    nat = native()
    model = nat.Model()
    result = Extraction(model=model)
    for ob in objects:
        if ob.type != 'SURFACE':
            continue
        for index, spline in enumerate(ob.data.splines):
            name = f"{ob.name} spline {index}"
            if spline.type != 'NURBS':
                result.skipped.append(Skipped(ob.name, index, "unsupported", f"spline type {spline.type}"))
                continue
            if spline.hide:
                result.skipped.append(Skipped(ob.name, index, "hidden", "hidden in edit mode"))
                continue
            if min(spline.point_count_u, spline.point_count_v) < 2:
                result.skipped.append(Skipped(
                    ob.name, index, "unsupported",
                    f"a single row of {max(spline.point_count_u, spline.point_count_v)} control points is a curve "
                    "(Blender draws it as a wire), not a surface with area"))
                continue
            why = _blender_problem(spline)
            if why:
                result.skipped.append(Skipped(ob.name, index, "invalid", why))
                continue
            try:
                surface = spline_surface(spline, ob.matrix_world, name)
            except ValueError as exc:
                result.skipped.append(Skipped(ob.name, index, "invalid", str(exc)))
                continue
            model.add_patch(surface, name=name, source_id=len(result.sources),
                            reversed=blender_front_is_reversed(ob.matrix_world))
            result.sources.append(Source(ob.name, index))
    return result
