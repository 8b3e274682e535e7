"""The EGL devices of this machine, and which one a worker renders on.

EGL enumerates devices itself (``eglQueryDevicesEXT``), ignoring ``CUDA_VISIBLE_DEVICES``, so a
worker meant for one GPU of several must name its EGL device: glcontext's EGL backend takes
the index into that list from ``GLCONTEXT_DEVICE_INDEX``. On NVIDIA's driver a device that has
``EGL_NV_device_cuda`` tells its CUDA device number (``EGL_CUDA_DEVICE_NV``), which is how a
Ray actor given a GPU (``ray.get_gpu_ids()``) finds the EGL device of that GPU. Mesa lists
its software rasterizer (llvmpipe) as a device with ``EGL_MESA_device_software``.

Read through ctypes from libEGL; nothing here makes a context.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from dataclasses import dataclass

__all__ = ["EglDevice", "egl_devices", "hardware_devices", "device_for_cuda", "format_devices"]

EGL_VENDOR = 0x3053
EGL_EXTENSIONS = 0x3055
EGL_DRM_DEVICE_FILE_EXT = 0x3233
EGL_CUDA_DEVICE_NV = 0x323A
EGL_RENDERER_EXT = 0x335F
_MAX_DEVICES = 32


@dataclass(frozen=True)
class EglDevice:
    """One EGL device.

    Attributes
    ----------
    index : int
        Its place in ``eglQueryDevicesEXT``'s list (``GLCONTEXT_DEVICE_INDEX``).
    extensions : tuple of str
        Its device extensions.
    vendor, renderer : str
        From ``EGL_EXT_device_query_name`` where the driver has it, else "".
    drm_file : str
        Its DRM device file (``EGL_EXT_device_drm``), else "".
    cuda_device : int or None
        Its CUDA device number (``EGL_NV_device_cuda``).
    """

    index: int
    extensions: tuple[str, ...]
    vendor: str = ""
    renderer: str = ""
    drm_file: str = ""
    cuda_device: int | None = None

    @property
    def software(self) -> bool:
        """A software rasterizer (Mesa's llvmpipe), not a GPU."""
        return "EGL_MESA_device_software" in self.extensions


class _Egl:
    def __init__(self, library: str | None = None):
        name = library or ctypes.util.find_library("EGL") or "libEGL.so.1"
        self.lib = ctypes.CDLL(name)
        get = self.lib.eglGetProcAddress
        get.restype = ctypes.c_void_p
        get.argtypes = [ctypes.c_char_p]

        def proc(symbol: str, restype, *argtypes):
            address = get(symbol.encode())
            return ctypes.CFUNCTYPE(restype, *argtypes)(address) if address else None

        vp = ctypes.c_void_p
        self.query_devices = proc(
            "eglQueryDevicesEXT", ctypes.c_uint, ctypes.c_int, ctypes.POINTER(vp), ctypes.c_void_p
        )
        self.query_string = proc("eglQueryDeviceStringEXT", ctypes.c_char_p, vp, ctypes.c_int)
        self.query_attrib = proc(
            "eglQueryDeviceAttribEXT",
            ctypes.c_uint,
            vp,
            ctypes.c_int,
            ctypes.POINTER(ctypes.c_ssize_t),
        )

    def string(self, device, name: int) -> str:
        value = self.query_string(device, name)
        return value.decode(errors="replace") if value else ""


def egl_devices(library: str | None = None) -> list[EglDevice]:
    """The EGL devices in enumeration order; [] where EGL or ``EGL_EXT_device_enumeration``
    is missing."""
    try:
        egl = _Egl(library)
    except OSError:
        return []
    if egl.query_devices is None or egl.query_string is None:
        return []
    handles = (ctypes.c_void_p * _MAX_DEVICES)()
    count = ctypes.c_int(0)
    if not egl.query_devices(_MAX_DEVICES, handles, ctypes.byref(count)):
        return []
    devices = []
    for index in range(count.value):
        handle = handles[index]
        extensions = tuple(egl.string(handle, EGL_EXTENSIONS).split())
        vendor = renderer = drm = ""
        if "EGL_EXT_device_query_name" in extensions:
            vendor = egl.string(handle, EGL_VENDOR)
            renderer = egl.string(handle, EGL_RENDERER_EXT)
        if "EGL_EXT_device_drm" in extensions:
            drm = egl.string(handle, EGL_DRM_DEVICE_FILE_EXT)
        cuda = None
        if "EGL_NV_device_cuda" in extensions and egl.query_attrib is not None:
            value = ctypes.c_ssize_t(-1)
            if egl.query_attrib(handle, EGL_CUDA_DEVICE_NV, ctypes.byref(value)):
                cuda = int(value.value)
        devices.append(EglDevice(index, extensions, vendor, renderer, drm, cuda))
    return devices


def hardware_devices(devices: list[EglDevice] | None = None) -> list[EglDevice]:
    """The devices that are GPUs (not software rasterizers)."""
    return [d for d in (egl_devices() if devices is None else devices) if not d.software]


def device_for_cuda(cuda_device: int, devices: list[EglDevice] | None = None) -> int | None:
    """The EGL index of the device whose ``EGL_CUDA_DEVICE_NV`` is ``cuda_device``; None
    where no device says so."""
    for d in egl_devices() if devices is None else devices:
        if d.cuda_device == cuda_device:
            return d.index
    return None


def format_devices(devices: list[EglDevice]) -> list[str]:
    """Lines for ``terrell info --devices``."""
    if not devices:
        return ["EGL devices: none found (no libEGL, or no EGL_EXT_device_enumeration)"]
    lines = [f"EGL devices: {len(devices)} (GLCONTEXT_DEVICE_INDEX picks one)"]
    for d in devices:
        kind = "software" if d.software else "GPU"
        parts = [f"  [{d.index}] {kind}"]
        if d.vendor or d.renderer:
            parts.append(f"{d.vendor} {d.renderer}".strip())
        if d.drm_file:
            parts.append(d.drm_file)
        if d.cuda_device is not None:
            parts.append(f"CUDA device {d.cuda_device}")
        lines.append(", ".join(parts))
        lines.append(f"      extensions: {' '.join(d.extensions) or '(none)'}")
    return lines
