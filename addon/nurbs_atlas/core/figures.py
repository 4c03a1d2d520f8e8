"""What the add-on tells a painter about a finished atlas (plain Python, no bpy)."""

# A patch stretched more than this (L2, 1 = isometric) is named after Generate.
STRETCH_LIMIT = 2.0


def stretch_warnings(l2_per_patch, labels, strictness, limit=STRETCH_LIMIT, most=3):
    """One message per patch whose L2 stretch exceeds `limit`, the worst `most` of them (worst
    first, ties by patch), naming it (`labels[p]`) and saying what may avoid it; then how many
    more there are."""
    over = sorted(((s, p) for p, s in enumerate(l2_per_patch) if s > limit), key=lambda x: (-x[0], x[1]))
    if strictness != "NONE":
        advice = ("the alignment holds its rotation: strictness None lets its chart turn freely"
                  if strictness == "STRONG" else
                  "the alignment bounds its rotation: strictness None lets its chart turn freely")
    else:
        advice = ("its own flattening stretches it this much (a strongly curved or nearly collapsed face): "
                  "more grid cells may help")
    out = [f"{labels[p]}: L2 stretch {s:.2f}, over {limit:g}; {advice}" for s, p in over[:most]]
    if len(over) > most:
        out.append(f"{len(over) - most} more patches stretch over {limit:g}")
    return out
