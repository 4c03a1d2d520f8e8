"""A seeded generator of slightly damaged STEP and IGES files — what a truncated download, a
bad exporter or a hand edit produces: digits changed, a span of bytes deleted or repeated, an
entity reference pointing elsewhere. Used by the containment tests (test_cad_damage.py and
blender_tests/test_cad_containment.py); the same seed gives the same files."""

import random
import re

KINDS = ("digits", "delete", "repeat", "reference")


def damage(data: bytes, seed: int) -> bytes:
    """One damaged variant of `data` (the file's bytes); the kind of damage follows from the seed."""
    rng = random.Random(seed)
    kind = KINDS[seed % len(KINDS)]
    b = bytearray(data)
    n = len(b)
    if kind == "digits":
        digits = [i for i in range(n) if 48 <= b[i] <= 57]
        for i in rng.sample(digits, min(len(digits), rng.randint(1, 6))):
            b[i] = ord(str(rng.randint(0, 9)))
    elif kind == "delete":
        start = rng.randrange(n)
        del b[start:start + rng.randint(1, 200)]
    elif kind == "repeat":
        start = rng.randrange(n)
        span = bytes(b[start:start + rng.randint(1, 400)])
        b[start:start] = span
    else:  # a reference redirected: STEP "#123" to another entity, IGES pointers are integers
        text = b.decode("latin-1")
        refs = [m for m in re.finditer(r"#(\d+)", text)] or [m for m in re.finditer(r"(?<=,)(\d+)(?=[,;])", text)]
        if refs:
            numbers = [int(m.group(1)) for m in refs]
            for m in sorted(rng.sample(refs, min(len(refs), rng.randint(1, 3))), key=lambda m: -m.start(1)):
                text = text[:m.start(1)] + str(rng.choice(numbers)) + text[m.end(1):]
        b = bytearray(text.encode("latin-1"))
    return bytes(b)
