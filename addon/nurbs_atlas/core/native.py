"""Loads the native extension built into the add-on package, with a clear error when it is missing."""

_module = None


class NativeUnavailable(RuntimeError):
    pass


def native():
    """The `_native` extension module; raises NativeUnavailable with a hint when it is not built."""
    global _module
    if _module is None:
        try:
            from .. import _native  # type: ignore[attr-defined]
        except ImportError as exc:  # not built, or built for another Python
            raise NativeUnavailable(
                "NURBS Atlas: the native library is not built for this Python "
                f"({exc}). Run scripts/test.sh or build with CMake "
                "(-DPython_EXECUTABLE=/usr/bin/python3)."
            ) from exc
        _module = _native
    return _module
