"""A model and its atlas's texture NURBS as plain data (lists and numbers), so that
they can be kept in a .blend (as a JSON string on the atlas object) and turned
back into native objects for a re-tessellation without a new atlas."""

import json

import numpy as np

from .native import native

FORMAT = "nurbs-atlas-store/1"


def model_to_data(model):
    return json.loads(model.to_json())


def model_from_data(data):
    """A native Model from model_to_data's output (ValueError naming the patch when broken)."""
    nat = native()
    model = nat.Model()
    model.metres_per_unit = float(data.get("metres_per_unit", 1.0))
    for index, p in enumerate(data["patches"]):
        try:
            points = np.asarray(p["points"], dtype=np.float64).reshape(p["count_v"], p["count_u"], 3)
            weights = (np.asarray(p["weights"], dtype=np.float64).reshape(p["count_v"], p["count_u"])
                       if p["weights"] else None)
            surface = nat.Surface(p["order_u"], p["order_v"], np.asarray(p["knots_u"], dtype=np.float64),
                                  np.asarray(p["knots_v"], dtype=np.float64), points, weights)
            trims = []
            for loop in p["trims"]:
                curves = [nat.Curve2(c["order"], np.asarray(c["knots"], dtype=np.float64),
                                     np.asarray(c["points"], dtype=np.float64),
                                     np.asarray(c["weights"], dtype=np.float64) if c["weights"] else None)
                          for c in loop["curves"]]
                trims.append((loop["outer"], curves))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"stored patch {index} ({p.get('name', '?')!r}): {exc}") from exc
        model.add_patch(surface, name=p["name"], source_id=p["source_id"], trims=trims, reversed=p["reversed"],
                        free_edges=bool(p.get("free_edges", False)), colour=p.get("colour"),
                        shape_face=int(p.get("shape_face", -1)))
    if "adjacency" in data:
        model.set_adjacency([tuple(pair) for pair in data["adjacency"]])
    return model


def textures_to_data(texture_set):
    out = []
    for t in texture_set.to_list():
        out.append({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in t.items()})
    return out


def textures_from_data(data):
    nat = native()
    items = []
    for t in data:
        item = dict(t)
        for k in ("knots_u", "knots_v", "points", "weights"):
            item[k] = np.asarray(t[k], dtype=np.float64)
        items.append(item)
    return nat.TextureSet(items)


def patch_charts(data):
    """The chart of every patch of a stored atlas (int32), from its "charts" lists."""
    chart = np.zeros(len(data["textures"]), dtype=np.int32)
    for k, members in enumerate(data["charts"]):
        chart[members] = k
    return chart


def store(model, texture_set, **extra):
    """One JSON string holding the model, its texture NURBS and any extra fields."""
    return json.dumps({"format": FORMAT, "model": model_to_data(model), "textures": textures_to_data(texture_set),
                       **extra})


def load(text):
    """(model, texture_set, data) from store()'s output; ValueError when it is not ours or broken."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"stored atlas data: not JSON ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"stored atlas data: expected format {FORMAT!r}, found {data.get('format') if isinstance(data, dict) else type(data).__name__!r}")
    return model_from_data(data["model"]), textures_from_data(data["textures"]), data
